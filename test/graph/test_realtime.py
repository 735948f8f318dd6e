"""Real-time scheduling of the 1 kHz nodes (pbd_grasp.lane.realtime, parameter rt_priority): SCHED_FIFO for
every thread when permitted, and without the privilege a node that says once why and runs on."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time

import pytest

from pbd_grasp.graph.processes import find_executable, ros_arguments
from pbd_grasp.lane.realtime import policy_of

# No CAP_SYS_NICE (dropped from the bounding set, so not even root has it) and RLIMIT_RTPRIO 0: the
# position of a user on a desktop.
UNPRIVILEGED = ["setpriv", "--bounding-set=-sys_nice", "--inh-caps=-sys_nice", "prlimit", "--rtprio=0"]
REFUSED = "running without real-time scheduling: SCHED_FIFO 40 refused: Operation not permitted " \
          "(no CAP_SYS_NICE, RLIMIT_RTPRIO 0)"

PROBE = """
import threading, time
from pbd_grasp.lane import realtime
worker = threading.Thread(target=time.sleep, args=(5,), daemon=True)
worker.start()
print(realtime.enable(40, lock=False))
print(realtime.policy_of(), realtime.policy_of(worker.native_id))
realtime.set_normal()
print(realtime.policy_of(), realtime.policy_of(worker.native_id))
"""


def _tools_or_skip() -> None:
    if not (shutil.which("setpriv") and shutil.which("prlimit")):
        pytest.skip("setpriv/prlimit (util-linux) are not installed")


def _permitted() -> bool:
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except OSError:
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True


def _probe(prefix: list[str]) -> list[str]:
    done = subprocess.run([*prefix, sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()


def test_every_thread_goes_to_sched_fifo_the_middleware_one_above_and_back():
    if not _permitted():
        pytest.skip("this process may not use SCHED_FIFO")
    refused, under, back = _probe([])
    assert refused == "[]"
    assert under == "('SCHED_FIFO', 40) ('SCHED_FIFO', 41)"
    assert back == "('SCHED_OTHER', 0) ('SCHED_OTHER', 0)"


def test_without_the_privilege_nothing_changes_and_the_reason_is_given():
    _tools_or_skip()
    refused, under, back = _probe(UNPRIVILEGED)
    assert refused == "['SCHED_FIFO 40 refused: Operation not permitted (no CAP_SYS_NICE, RLIMIT_RTPRIO 0)']"
    assert under == back == "('SCHED_OTHER', 0) ('SCHED_OTHER', 0)"


def _threads(pid: int) -> dict[int, tuple[str, int]]:
    return {int(t): policy_of(int(t)) for t in os.listdir(f"/proc/{pid}/task")}


def test_a_node_asked_for_rt_without_the_privilege_says_so_once_and_runs_on(launcher, graph):
    _tools_or_skip()
    node = launcher.run("hybrid_controller", [*UNPRIVILEGED, find_executable("hybrid_controller"),
                                              *ros_arguments("hybrid_controller", {"rt_priority": 40})])
    graph.wait_for_topics(["/controller/status"], 30.0)
    graph.spin_for(1.0)
    assert node.alive
    assert node.tail(50).count(REFUSED) == 1, node.tail(50)
    assert {p for p in _threads(node.popen.pid).values()} == {("SCHED_OTHER", 0)}


def test_a_permitted_node_runs_every_thread_under_sched_fifo(launch_node):
    if not _permitted():
        pytest.skip("this process may not use SCHED_FIFO")
    node = launch_node("hybrid_controller", {"rt_priority": 40}, topics=["/controller/status"])
    deadline = time.monotonic() + 10.0
    while "real-time: SCHED_FIFO 40" not in node.tail(50) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert "real-time: SCHED_FIFO 40 (middleware threads 41), memory locked" in node.tail(50)
    policies = _threads(node.popen.pid)
    assert policies[node.popen.pid] == ("SCHED_FIFO", 40)  # the main thread: the lane
    assert set(policies.values()) <= {("SCHED_FIFO", 40), ("SCHED_FIFO", 41)}
    assert sum(p == ("SCHED_FIFO", 41) for p in policies.values()) >= 2  # Fast DDS's threads


def test_the_competing_load_of_bench_loop_runs_at_normal_priority_even_from_a_real_time_process():
    """Otherwise `bench loop --rt on --loads loaded` starves every other process (found: its node never
    started within 30 s)."""
    if not _permitted():
        pytest.skip("this process may not use SCHED_FIFO")
    from pbd_grasp.bench.loop import competing_load

    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
    try:
        load = competing_load(5.0)
    finally:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    try:
        time.sleep(0.3)  # chrt has exec'd the busy loop by now
        assert [policy_of(p.pid) for p in load] == [("SCHED_OTHER", 0)] * len(load)
        assert all(p.poll() is None for p in load)
    finally:
        for p in load:
            p.kill()
            p.wait()
