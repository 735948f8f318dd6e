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

import numpy as np
import pytest

from pbd_grasp.infra.procfs import alive, children
from pbd_grasp.infra.resources import share_path
from pbd_grasp.ros.cell_node import parse_published
from pbd_grasp.viz.demo_outputs import topic_counts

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
    # /scene/markers is best effort (pbd_grasp.ros.qos.MARKERS says why): a frame may be lost
    best_effort = {"/scene/markers"}
    assert {t: in_bag.get(t, 0) for t in published if t not in best_effort} == \
        {t: n for t, n in published.items() if t not in best_effort}
    for topic in best_effort:
        assert in_bag.get(topic, 0) >= 0.9 * published[topic], (topic, in_bag.get(topic), published[topic])


def _decoded(bag: Path):
    """Every message of the bag decoded by the mcap library's ROS 2 decoder (not this project's
    code): (topic, log time [ns], message)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = []
    for path in sorted(bag.glob("*.mcap")):
        with open(path, "rb") as stream:
            for _, channel, message, decoded in make_reader(stream, decoder_factories=[DecoderFactory()]) \
                    .iter_decoded_messages():
                out.append((channel.topic, message.log_time, decoded))
    return out


def _xyz(p):
    return np.array([p.x, p.y, p.z])


def test_the_bag_shows_the_grasp_as_markers_at_the_simulated_poses(demo_run):
    """/scene/markers holds the hand, the target and >= 3 contacts during the hold phase; its poses
    at the episode's start are those of the placed hand in a re-simulation, its last contacts those
    of the GraspResult."""
    from pbd_grasp.graph.demo import load_demo_config
    from pbd_grasp.learning.execution import approach_object
    from pbd_grasp.parameters.hand_sim import SCHEMA
    from pbd_grasp.ros.messages import plan_from_msg
    from pbd_grasp.sim import HandSimulator, SimParams
    from pbd_grasp.vocabulary import HOLDING, ObjectPlacement, TablePose, stamp_ns

    out, done = demo_run
    assert done.returncode == 0, done.stderr
    messages = _decoded(out / "bag")  # every message of every topic decodes
    assert len(messages) == sum(topic_counts(out / "bag").values())
    by_topic: dict[str, list] = {}
    for topic, _, msg in messages:
        by_topic.setdefault(topic, []).append(msg)
    plan, result = by_topic["/hand/episode"][-1], by_topic["/grasp/result"][-1]
    holding = [stamp_ns(s.header.stamp) for s in by_topic["/controller/status"]
               if s.plan_id == plan.plan_id and s.phase == HOLDING]
    assert holding, "the controller never held the grasp"
    target = f"object/{plan.object_name}"
    held = [m for m in by_topic["/scene/markers"] if m.markers and holding[0] <= stamp_ns(m.markers[0].header.stamp)
            <= holding[-1] and any(k.ns == "plan/approach" for k in m.markers)]
    assert held, "no markers during the hold phase"
    for m in held:
        namespaces = [k.ns for k in m.markers if k.action == 0]
        assert any(ns.startswith("hand/") for ns in namespaces) and target in namespaces
        assert namespaces.count("contacts/hand/force") >= 3
        assert {k.header.frame_id for k in m.markers} == {"world"}
    # the Foxglove layout's panels show topics and fields this bag has
    layout = json.loads(share_path("config", "foxglove_layout.json").read_text())
    for panel, config in layout["configById"].items():
        paths = [p["value"] for p in config.get("paths", [])] + list(config.get("topics", {}))
        paths += [config["imageMode"]["imageTopic"]] if "imageMode" in config else []
        for path in paths:
            topic, _, field = path.partition(".")
            assert topic in by_topic, (panel, path)
            if field:
                name, _, index = field.rstrip("]").partition("[")
                value = getattr(by_topic[topic][-1], name)
                assert not index or int(index) < len(value), (panel, path)
    recognized = {k.ns for m in by_topic["/scene/markers"] for k in m.markers}
    assert {"recognized/before", "recognized/after", "plan/approach", "contacts/table/force"} <= recognized

    # the placed hand: the first episode message (tick 0 with the plan) against a re-simulation
    config = load_demo_config()
    poses = {n: TablePose(p["x"], p["y"], p["phi"]) for n, p in config["scene"]["objects"].items()}
    move = config["move_to"].get(plan.object_name, config["move_to"]["default"])
    poses[plan.object_name] = TablePose(move["x"], move["y"], move["phi"])
    params = SCHEMA.load()
    sim = HandSimulator([ObjectPlacement(n, p) for n, p in poses.items()], plan.object_variant, plan.object_name,
                        SimParams(arm_base_m=tuple(params["arm_base_m"]), reach_m=params["reach_m"],
                                  breakaway_force_n=params["breakaway_force_n"]))
    assert approach_object(sim, plan_from_msg(plan)) == "placed"
    start = next(m for m in by_topic["/scene/markers"] if m.markers and stamp_ns(m.markers[0].header.stamp) == 0
                 and any(k.ns == "plan/approach" for k in m.markers))
    import mujoco

    checked = 0
    for name in ("palm", "f1_distal", "f2_distal", "f3_distal", plan.object_name):
        body = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, name)
        ns = target if name == plan.object_name else f"hand/{name}"
        drawn = [_xyz(k.pose.position) for k in start.markers if k.ns == ns]
        for g in np.flatnonzero(sim.model.geom_bodyid == body):
            assert min(np.abs(p - sim.data.geom_xpos[g]).max() for p in drawn) < 1e-6, (name, g)
            checked += 1
        if name == plan.object_name:  # the object's frame is its geom's: the body pose itself
            assert min(np.abs(p - sim.data.xpos[body]).max() for p in drawn) < 1e-6
    assert checked >= 5
    final = [m for m in by_topic["/scene/markers"] if m.markers and stamp_ns(m.markers[0].header.stamp) ==
             stamp_ns(result.header.stamp)][-1]
    heads = sorted(tuple(_xyz(k.points[1]).round(9)) for k in final.markers if k.ns == "contacts/hand/force")
    assert heads == sorted(tuple(_xyz(c.position).round(9)) for c in result.contacts)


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
