"""A live viewer on the graph, as a load to measure: the foxglove_bridge node plus a Foxglove WebSocket
client (pbd_grasp.viz.foxglove_client, its own process) subscribed to every topic the bridge serves,
the way the Foxglove app with a full layout loads the cell. `pbd-grasp bench loop --bridge` runs its
loop with one and reports the two processes' CPU time."""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

from pbd_grasp.graph.processes import Launcher, NodeProcess
from pbd_grasp.infra import procfs, safefile

POLL_S = 0.2  # between two looks at the bridge's port and the client's log [s]


def free_port() -> int:
    """A TCP port free on localhost now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cpu_s(pid: int) -> float:
    """CPU time (user + system) a process has used so far [s] (0 when it is gone)."""
    try:
        return procfs.cpu_s(pid)
    except OSError:
        return 0.0


class LiveViewer:
    """foxglove_bridge (started by `launcher`, with its environment) and a client on every topic.

    Args:
        launcher: starts the bridge (its domain and log folder).
        max_rate_hz: the bridge's per-topic forwarding limit (config/foxglove_bridge.yaml's by default).
        name: the bridge's label (its log: <log_dir>/<name>.log).
    """

    def __init__(self, launcher: Launcher, max_rate_hz: float | None = None, name: str = "foxglove_bridge") -> None:
        self.port = free_port()
        params = {"port": self.port} | ({} if max_rate_hz is None else {"max_rate_hz": float(max_rate_hz)})
        self.bridge: NodeProcess = launcher.start("foxglove_bridge", params, name=name)
        self._env = dict(launcher.env if launcher.env is not None else os.environ)
        # The client writes to its own append-mode descriptor; this process reads the file by path (a
        # shared file offset, seeked here while the client writes, garbled the log).
        self._log_path = launcher.log_dir / "foxglove_client.log"
        self._log = safefile.create(self._log_path, root=launcher.root, append=True)
        self.client = subprocess.Popen(
            [sys.executable, "-m", "pbd_grasp.viz.foxglove_client", "--url", f"ws://127.0.0.1:{self.port}",
             "--seconds", "86400"], stdout=self._log, stderr=subprocess.STDOUT, env=self._env)
        self.subscribed = 0

    def wait_subscribed(self, topics: int, timeout_s: float = 30.0) -> int:
        """Wait until the client subscribed to at least `topics` channels (retrying its connection
        until the bridge listens); returns how many."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.client.poll() is not None:  # the bridge did not listen yet: connect again once it does
                while not procfs.listening(self.port) and time.monotonic() < deadline:
                    time.sleep(POLL_S)
                self.client = subprocess.Popen(self.client.args, stdout=self._log, stderr=subprocess.STDOUT,
                                               env=self._env)
            counts = [int(line.split()[1]) for line in self._log_path.read_text().splitlines()
                      if line.startswith("SUBSCRIBED")]
            self.subscribed = max(counts, default=0)
            if self.subscribed >= topics:
                return self.subscribed
            time.sleep(POLL_S)
        raise TimeoutError(f"the Foxglove client subscribed to {self.subscribed} of {topics} topics "
                           f"within {timeout_s} s")

    def cpu_s(self) -> dict[str, float]:
        """CPU time used so far [s] by the bridge and by the client."""
        return {"bridge": cpu_s(self.bridge.popen.pid), "client": cpu_s(self.client.pid)}

    def stop(self) -> dict:
        """Stop the client (its summary: what arrived per topic) and leave the bridge to the launcher;
        a second call returns {}."""
        if self._log.closed:
            return {}
        if self.client.poll() is None:
            self.client.send_signal(signal.SIGTERM)
            try:
                self.client.wait(10.0)
            except subprocess.TimeoutExpired:
                self.client.kill()
        self._log.close()
        lines = [line for line in self._log_path.read_text().splitlines() if line.startswith("{")]
        return json.loads(lines[-1]) if lines else {}
