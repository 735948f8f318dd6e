"""A `pbd-grasp` verb as a process for the e2e tests: its output lines with their arrival time, its
node processes, and the check that every one of them is gone."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pbd_grasp.infra.procfs import alive, children

REPO = Path(__file__).resolve().parents[2]


class Command:
    """A `pbd-grasp` verb as a process; its output lines are collected with their arrival time."""

    def __init__(self, *args: str, env: dict[str, str] | None = None):
        self.process = subprocess.Popen([sys.executable, "-m", "pbd_grasp.cli", *args], stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True, env=dict(os.environ if env is None else env),
                                        cwd=REPO)
        self.lines: list[tuple[float, str, str]] = []  # (monotonic time, 'out' | 'err', line)
        self._readers = [threading.Thread(target=self._read, args=(stream, name), daemon=True)
                         for stream, name in ((self.process.stdout, "out"), (self.process.stderr, "err"))]
        for reader in self._readers:
            reader.start()

    def _read(self, stream, name: str) -> None:
        for line in stream:
            self.lines.append((time.monotonic(), name, line.rstrip("\n")))

    def wait_for_line(self, start: str, timeout_s: float = 120.0) -> float:
        """The arrival time of the first output line that starts with `start`."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for t, _, line in list(self.lines):
                if line.startswith(start):
                    return t
            assert self.process.poll() is None, f"ended with {self.process.returncode}: {self.text()}"
            time.sleep(0.02)
        pytest.fail(f"no line {start!r} within {timeout_s} s: {self.text()}")

    def finish(self, timeout_s: float = 90.0) -> int:
        """Its exit code; a command still running after timeout_s is stopped (SIGTERM: it stops its
        nodes; SIGKILL after 30 s, then its nodes too) and the test fails."""
        try:
            return self.process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            nodes = children(self.process.pid)
            self.process.terminate()
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                for pid in nodes:
                    os.killpg(pid, signal.SIGKILL)
            pytest.fail(f"still running after {timeout_s} s: {self.text()[-3000:]}")
        finally:
            for reader in self._readers:
                reader.join(5)

    def text(self, stream: str | None = None) -> str:
        return "\n".join(line for _, name, line in self.lines if stream in (None, name))


def nodes_of(command: Command, expected: int) -> dict[int, str]:
    found = children(command.process.pid)
    assert len(found) == expected, found
    return found


def assert_all_stopped(nodes: dict[int, str], timeout_s: float = 5.0) -> None:
    """Every node process gone within timeout_s [s] (by default: a zombie is reaped by its parent,
    which has just exited)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and any(alive(pid) for pid in nodes):
        time.sleep(0.05)
    assert not [cmd for pid, cmd in nodes.items() if alive(pid)], "node processes left running"
