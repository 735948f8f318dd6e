"""Real-time scheduling for the 1 kHz lane: SCHED_FIFO for every thread of the process and locked memory
(mlockall), as ros2_control's controller manager and the ROS 2 real-time demos do, when permitted.

`enable(priority, lock_memory)` puts the calling process's threads under SCHED_FIFO: the middleware's
threads (Fast DDS receive and event threads) one level above `priority`, so that a message is taken
off the wire as soon as it arrives even while the node's own thread polls for it, and the calling
(main) thread at `priority`. Linux's real-time throttling (kernel.sched_rt_runtime_us, 95 % of each
second by default) keeps the rest of the machine alive. Without permission (no CAP_SYS_NICE and
RLIMIT_RTPRIO 0, the usual on a desktop) nothing changes and the returned text says why.
Plain Python: os, resource and ctypes only.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import errno
import os
import resource
import threading
from pathlib import Path

MCL_CURRENT, MCL_FUTURE = 1, 2
MAX_PRIORITY = 98  # leave 99 to the kernel's watchdogs


def _reason(exc: OSError) -> str:
    soft, _ = resource.getrlimit(resource.RLIMIT_RTPRIO)
    return f"{os.strerror(exc.errno or errno.EPERM)} (no CAP_SYS_NICE, RLIMIT_RTPRIO {soft})"


def _threads() -> list[int]:
    try:
        return sorted(int(t.name) for t in Path("/proc/self/task").iterdir())
    except OSError:
        return [threading.get_native_id()]


def set_fifo(priority: int) -> str:
    """SCHED_FIFO: the calling thread at `priority`, every other thread of the process at priority + 1;
    '' when done, else why not (nothing is changed then)."""
    if not 1 <= priority < MAX_PRIORITY:
        raise ValueError(f"real-time priority must be within [1, {MAX_PRIORITY - 1}], got {priority}")
    me = threading.get_native_id()
    try:
        os.sched_setscheduler(me, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return f"SCHED_FIFO {priority} refused: {_reason(exc)}"
    for tid in _threads():
        if tid != me:
            try:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority + 1))
            except OSError:
                pass  # a thread that ended meanwhile
    return ""


def set_normal() -> None:
    """Every thread of the process back to SCHED_OTHER (and the memory unlocked)."""
    for tid in _threads():
        try:
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        except OSError:
            pass
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    libc.munlockall()


def lock_memory() -> str:
    """mlockall(MCL_CURRENT | MCL_FUTURE): no page faults in the loop; '' when done, else why not."""
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        err = ctypes.get_errno()
        soft, _ = resource.getrlimit(resource.RLIMIT_MEMLOCK)
        return f"mlockall refused: {os.strerror(err)} (RLIMIT_MEMLOCK {soft} bytes)"
    return ""


def enable(priority: int, lock: bool = True) -> list[str]:
    """Real-time scheduling at `priority` (0 = leave the process as it is) and, with `lock`, locked
    memory; the reasons of what could not be done ([] when everything was)."""
    if priority == 0:
        return []
    return [p for p in (set_fifo(priority), lock_memory() if lock else "") if p]


def policy_of(tid: int | None = None) -> tuple[str, int]:
    """(policy name, priority) of a thread of this process (default: the calling one)."""
    tid = threading.get_native_id() if tid is None else tid
    names = {os.SCHED_OTHER: "SCHED_OTHER", os.SCHED_FIFO: "SCHED_FIFO", os.SCHED_RR: "SCHED_RR",
             os.SCHED_BATCH: "SCHED_BATCH", os.SCHED_IDLE: "SCHED_IDLE"}
    return names.get(os.sched_getscheduler(tid), "?"), os.sched_getparam(tid).sched_priority
