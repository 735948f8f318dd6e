"""The whole cell end to end, as a user runs it: `pbd-grasp demo`, `pbd-grasp replay`.

Real node processes, real MuJoCo, a real MCAP bag read back with rosbags (an independent reader).
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from process_tree import alive, children

from pbd_grasp.demo_outputs import topic_counts
from pbd_grasp.nodes.cell_node import parse_published
from pbd_grasp.resources import share_path

DEMO_TIMEOUT_S = 600


def pbd_grasp(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pbd_grasp.cli", *args], capture_output=True, text=True,
                          timeout=DEMO_TIMEOUT_S, env=dict(os.environ), **kwargs)


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory, ros_env):
    """One full lockstep demo: the teacher moves the rice box with a large-diameter wrap."""
    out = tmp_path_factory.mktemp("demo") / "run"
    done = pbd_grasp("demo", "--object", "rice_box", "--grasp", "large_diameter", "--lockstep",
                     "--out", str(out), "--json")
    return out, done


def test_demo_reaches_force_closure_and_recognizes_what_the_teacher_did(demo_run):
    out, done = demo_run
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert summary["outcome"] == "force_closure"
    assert summary["recognized_object"] == "rice_box"
    assert summary["recognized_grasp"] == "large_diameter"
    assert summary["barrett_grasp"] == "wrap"
    assert summary["epsilon_l1"] > 0.0
    # the recognized new pose is where the teacher put the box (config/demo.yaml move_to)
    assert abs(summary["to_pose"][0] - summary["true_to_pose"][0]) < 0.01
    assert abs(summary["to_pose"][1] - summary["true_to_pose"][1]) < 0.01
    for name in ("grasp_log", "final_grasp"):  # the Fig.-7 plot and the snapshot of the final grasp
        assert Path(summary["outputs"][name]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    counts = json.loads(Path(summary["outputs"]["topic_counts"]).read_text())
    assert counts["/hand/joint_states"] >= 5000  # 5 s at 1 kHz (plus any state hand_sim re-sent)


def test_bag_holds_every_message_every_node_published(demo_run):
    out, done = demo_run
    assert done.returncode in (0, 1), done.stderr  # 1: the run completed, the grasp did not close
    published: dict[str, int] = {}
    for log in (out / "logs").glob("*.log"):
        for topic, count in parse_published(log.read_text()).items():
            published[topic] = published.get(topic, 0) + count
    in_bag = topic_counts(out / "bag")
    for topic in ("/hand/joint_states", "/hand/tactile", "/hand/effort_command", "/glove/joint_states",
                  "/camera/image_raw", "/grasp/human", "/demo/event", "/grasp/plan", "/grasp/result"):
        assert published.get(topic, 0) > 0, f"no node reported publishing {topic}"
    assert {t: in_bag.get(t, 0) for t in published} == published


def test_a_node_killed_mid_run_stops_the_demo_naming_it(tmp_path, ros_env):
    out = tmp_path / "run"
    demo = subprocess.Popen([sys.executable, "-m", "pbd_grasp.cli", "demo", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        for line in demo.stdout:
            if line.startswith("[3/6]"):  # the teacher is demonstrating: the classifier is needed now
                break
        nodes = children(demo.pid)
        victims = [pid for pid, cmd in nodes.items() if "grasp_classifier" in cmd]
        assert victims, "grasp_classifier process not found"
        os.kill(victims[0], signal.SIGKILL)
        killed_at = time.monotonic()
        _, stderr = demo.communicate(timeout=120)
    finally:
        if demo.poll() is None:
            demo.kill()
    assert demo.returncode == 3
    assert "grasp_classifier" in stderr and "exited" in stderr
    assert time.monotonic() - killed_at < 60
    assert len(nodes) == 7
    assert not [pid for pid in nodes if alive(pid)], "node processes left running"
    assert topic_counts(out / "bag")["/glove/joint_states"] > 0  # the bag was finalized and is readable


SAMPLE_BAGS = share_path("bags")
GRASP_TYPES = ("large_diameter", "small_diameter", "medium_wrap", "adducted_thumb", "thumb_4_finger",
               "thumb_index_finger", "power_sphere", "precision_disk", "precision_sphere", "tripod")


def test_there_is_a_small_sample_bag_for_every_human_grasp_type():
    total = 0
    for grasp in GRASP_TYPES:
        bag = SAMPLE_BAGS / grasp
        assert (bag / "metadata.yaml").is_file(), f"no sample bag {bag} (make bags)"
        total += sum(f.stat().st_size for f in bag.iterdir())
    assert total <= 20e6


def test_replaying_a_sample_bag_recognizes_the_recorded_object_and_grasp(tmp_path, ros_env):
    bag = SAMPLE_BAGS / "thumb_index_finger"
    done = pbd_grasp("replay", str(bag), "--out", str(tmp_path), "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)
    assert report["replayed"]["object_name"] == report["live"]["object_name"] == "zip_disc_box"
    assert report["replayed"]["grasp_type"] == report["live"]["grasp_type"] == "thumb_index_finger"
    assert report["barrett_grasp"] == "two_finger_thumb"


def test_replay_refuses_a_damaged_bag_at_once_naming_file_and_offset_before_starting_nodes(tmp_path, ros_env):
    bag = tmp_path / "damaged"
    shutil.copytree(SAMPLE_BAGS / "tripod", bag)
    data = bytearray((bag / "bag_0.mcap").read_bytes())
    data[len(data) // 2] ^= 0x10
    (bag / "bag_0.mcap").write_bytes(bytes(data))
    start = time.monotonic()
    done = pbd_grasp("replay", str(bag), "--out", str(tmp_path / "out"))
    assert done.returncode == 2 and time.monotonic() - start < 20, done.stderr
    assert re.search(r"bag_0\.mcap: .* \(at byte \d+\)", done.stderr) and "Traceback" not in done.stderr, done.stderr
    assert not list((tmp_path / "out").glob("logs/*.log")), "no node was started"
