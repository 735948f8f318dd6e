"""Shared pytest fixtures, and the tiers: a test's folder (unit, graph, e2e, fuzz) is its marker.

Every test session gets its own random ROS_DOMAIN_ID, localhost-only discovery and a ROS_LOG_DIR
under the session's temp dir, so runs never cross-talk. `launch_node` starts real node executables
as OS processes and always stops them, also when the test fails; `graph` is the test's GraphClient
(pbd_grasp.graph.client) watching those processes, `rclpy_node` its node. `small_disk` is a real
2 MiB file system (tmpfs) for full-disk tests.
"""
from __future__ import annotations

import os
import random
import subprocess
from pathlib import Path

import pytest

# Offscreen rendering through EGL, whatever imports mujoco first (GLFW needs a display).
os.environ.setdefault("MUJOCO_GL", "egl")
# The cell's Fast DDS profile for the test process and every process it starts (see the file).
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE",
                      str(Path(__file__).resolve().parent.parent / "config" / "fastdds.xml"))

from pbd_grasp.graph.client import GraphClient
from pbd_grasp.graph.processes import Launcher, ProcessWatch, clean_shared_memory

# PBD_GRASP_TEST_DOMAIN_ID pins the domain (sessions that run side by side each take their own).
_DOMAIN_ID = int(os.environ.get("PBD_GRASP_TEST_DOMAIN_ID") or random.Random().randint(30, 200))


TIERS = ("unit", "graph", "e2e", "fuzz")  # the folders of test/, each its pytest marker (pytest.ini)


def pytest_collection_modifyitems(config, items):
    """Mark every test with its tier, the folder it stands in; a test outside the tiers is an error."""
    for item in items:
        tier = Path(item.fspath).parent.name
        if tier not in TIERS:
            raise pytest.UsageError(f"{item.nodeid}: tests live in one of test/{{{','.join(TIERS)}}}/")
        item.add_marker(getattr(pytest.mark, tier))


@pytest.fixture(scope="session", autouse=True)
def ros_env(tmp_path_factory):
    """Isolate ROS 2 for the whole session (set before any rclpy.init)."""
    log_dir = tmp_path_factory.mktemp("ros_log")
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOG_DIR")}
    os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN_ID)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["ROS_LOG_DIR"] = str(log_dir)
    yield {"domain_id": _DOMAIN_ID, "log_dir": log_dir}
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
    # Shared-memory files of processes that were killed hard: only those whose owner is gone (Fast DDS's
    # own check by their locks). Removing every file new since the session began took those of the
    # live processes of another session running beside this one: their messages stopped arriving.
    clean_shared_memory()


@pytest.fixture
def launcher(tmp_path):
    """A Launcher whose processes are all stopped when the test ends."""
    with Launcher(tmp_path / "node_logs") as launch:
        yield launch


@pytest.fixture
def graph(ros_env, launcher):
    """The test's GraphClient: its own rclpy context and node; waits fail fast when a node dies."""
    with GraphClient("test_probe", watch=ProcessWatch(launcher)) as client:
        yield client


@pytest.fixture
def rclpy_node(graph):
    """The graph client's rclpy node (for publishing, subscribing, calling from the test)."""
    return graph.node


@pytest.fixture
def launch_node(launcher, graph):
    """start(node, params=None, topics=(), services=(), timeout_s=30) -> NodeProcess, waiting for the graph."""

    def start(node, params=None, topics=(), services=(), timeout_s=30.0, **kwargs):
        process = launcher.start(node, params, **kwargs)
        graph.wait_for_topics(topics, timeout_s)
        graph.wait_for_services(services, timeout_s)
        return process

    return start


@pytest.fixture
def small_disk(tmp_path):
    """A real 2 MiB file system (tmpfs, mounted for the test: needs root) that fills up quickly."""
    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(disk)], capture_output=True,
                             text=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {mounted.stderr.strip()}")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)
