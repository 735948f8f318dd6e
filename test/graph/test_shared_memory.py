"""A node killed with SIGKILL leaves its Fast DDS shared-memory files in /dev/shm (it had no chance to
remove them); the Launcher that stops the cell removes them (`fastdds shm clean`), and only them."""
import os
import signal
from pathlib import Path

import pytest

SHM = Path("/dev/shm")


def entries() -> set[str]:
    return set(os.listdir(SHM)) if SHM.is_dir() else set()


def test_a_killed_nodes_shared_memory_files_are_removed_when_the_launcher_stops(launcher, graph):
    before = entries()
    mapper = launcher.start("grasp_mapper")
    graph.wait_for_nodes(["grasp_mapper"], 60.0)
    made = entries() - before
    if not made:
        pytest.skip("the node made no /dev/shm file (not Fast DDS's shared-memory transport here)")
    os.killpg(mapper.popen.pid, signal.SIGKILL)
    assert mapper.popen.wait(10) == -signal.SIGKILL
    left = made & entries()  # (`made` may hold a file of another process that came and went meanwhile)
    assert left, "a SIGKILLed participant leaves its segment and port files"
    codes = launcher.stop_all()
    assert codes == {"grasp_mapper": -signal.SIGKILL}
    assert not left & entries(), f"left in /dev/shm: {sorted(left & entries())}"
