"""What Linux's /proc says about a process: state, parent, CPU time, memory, descriptors, children;
whether a TCP port of this network namespace listens; and the machine's CPU model.

Every function raises OSError when the process is gone (except `children` and `alive`, which skip it).
"""
from __future__ import annotations

import os
import platform
from pathlib import Path

_TCP_LISTEN = "0A"  # the `st` column of /proc/net/tcp for a listening socket


def listening(port: int) -> bool:
    """Whether a TCP socket (IPv4 or IPv6, any address) listens on `port` in this network namespace."""
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            local, state = row.split()[1], row.split()[3]
            if state == _TCP_LISTEN and int(local.rsplit(":", 1)[1], 16) == port:
                return True
    return False


def stat_fields(pid: int) -> list[str]:
    """The fields of /proc/<pid>/stat after the command name: [0] state, [1] parent pid, ... (proc(5)
    numbering minus 3: [11] utime, [12] stime in clock ticks)."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def state(pid: int) -> str:
    """One letter: R running, S sleeping, T/t stopped, Z zombie, ..."""
    return stat_fields(pid)[0]


def alive(pid: int) -> bool:
    """True while `pid` exists and is not a zombie."""
    try:
        return state(pid) != "Z"
    except OSError:
        return False


def cpu_s(pid: int) -> float:
    """User + system CPU time of `pid` so far [s]."""
    fields = stat_fields(pid)
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_mb(pid: int) -> float:
    """Resident memory of `pid` [MiB]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return 0.0


def open_fds(pid: int) -> int:
    """Number of open file descriptors of `pid`."""
    return len(os.listdir(f"/proc/{pid}/fd"))


def children(pid: int) -> dict[int, str]:
    """Live (not zombie) direct child processes of `pid` -> their command lines (arguments joined by spaces)."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = stat_fields(int(entry.name))
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found[int(entry.name)] = cmdline
    return found


def program(cmdline: str) -> str:
    """The program a command line runs: its first word that is not an interpreter or an option, without
    its folder ('/venv/bin/python /venv/bin/hand_sim --ros-args ...' -> 'hand_sim')."""
    words = cmdline.split()
    rest = [w for w in words[1:] if not w.startswith("-")] if words and Path(words[0]).name.startswith("python") \
        else words
    return Path(rest[0]).name if rest else ""


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo's first `model name`; platform's guess where there is none)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            return next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")),
                        platform.processor() or platform.machine())
    except OSError:
        return platform.processor() or platform.machine()
