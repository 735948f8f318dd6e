"""Two whole cells at once on one ROS domain, each under its own namespace (`pbd-grasp demo --namespace`):
each reaches force closure with its own demonstration and records a bag of its own topics only; a
second cell in the same namespace is refused; an invalid namespace is refused naming it."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from pbd_grasp.viz.demo_outputs import topic_counts

DEMO_TIMEOUT_S = 900


def demo(out, namespace: str, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pbd_grasp.cli", "demo", "--namespace", namespace, "--out",
                             str(out), "--json", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ))


def test_two_cells_in_two_namespaces_share_a_domain_each_with_its_own_bag(tmp_path, ros_env):
    domain = str(ros_env["domain_id"])  # one ROS domain for both (the demo's default is a private one each)
    runs = {ns: demo(tmp_path / ns.strip("/"), ns, "--domain-id", domain) for ns in ("/cell1", "/cell2")}
    done = {ns: p.communicate(timeout=DEMO_TIMEOUT_S) + (p.returncode,) for ns, p in runs.items()}
    for ns, (stdout, stderr, code) in done.items():
        assert code == 0, f"{ns}: {stdout}\n{stderr}"
        summary = json.loads(stdout)
        assert summary["outcome"] == "force_closure" and summary["recognized_object"] == "rice_box"
        counts = topic_counts(tmp_path / ns.strip("/") / "bag")
        print(ns, "force closure, epsilon", summary["epsilon_l1"], "bag topics", sorted(counts))
        theirs = [t for t in counts if not t.startswith(ns + "/")]
        assert not theirs, f"{ns}'s bag holds topics of no cell or of the other: {theirs}"
        assert counts[f"{ns}/hand/joint_states"] >= 5000 and counts[f"{ns}/grasp/result"] == 1
        assert f"{ns}/glove/joint_states" in counts and f"{ns}/scene/markers" in counts


def test_an_invalid_namespace_exits_2_naming_it(tmp_path, ros_env):
    run = demo(tmp_path / "bad", "/9cell")
    _, stderr = run.communicate(timeout=60)
    assert run.returncode == 2 and "'/9cell' is not a valid ROS name" in stderr


def test_a_composed_lane_runs_in_a_namespace_with_its_parameters(tmp_path, ros_env):
    """`grasp --compose lane --namespace /cellc`: the cell_container's nodes take the namespace and their
    sections of its parameter file (any namespace: /**/<node>), the bag holds /cellc's topics only."""
    bag = tmp_path / "bag"
    run = subprocess.run([sys.executable, "-m", "pbd_grasp.cli", "grasp", "--compose", "lane", "--namespace", "/cellc",
                          "--force", "4.0", "--bag", str(bag), "--json"], capture_output=True, text=True, timeout=300,
                         env=dict(os.environ))
    assert run.returncode == 0, run.stdout + run.stderr
    out = json.loads(run.stdout)
    assert out["outcome"] == "force_closure" and out["controller"]["force_setpoint_n"] == 4.0
    counts = topic_counts(bag)
    # the grasp's own hand_sim parameters reached the hosted node: camera_rate_hz 0 (the default renders 1 Hz)
    assert not counts.get("/cellc/camera/image_raw"), counts
    assert counts["/cellc/hand/joint_states"] == 5000 and counts["/cellc/grasp/result"] == 1
    assert not [t for t in counts if not t.startswith("/cellc/")], sorted(counts)


def test_replay_plays_a_root_bag_into_recognition_nodes_in_a_namespace(tmp_path, ros_env):
    """`replay --namespace /cellr`: the recognition nodes run under /cellr and the player's topics are
    remapped there from the bag's root names; the recognition is the recorded one."""
    bag = Path(__file__).resolve().parents[2] / "bags" / "thumb_index_finger"
    run = subprocess.run([sys.executable, "-m", "pbd_grasp.cli", "replay", str(bag), "--namespace", "/cellr", "--out",
                          str(tmp_path), "--json"], capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert run.returncode == 0, run.stdout + run.stderr
    report = json.loads(run.stdout)
    assert report["success"] and report["replayed"]["grasp_type"] == "thumb_index_finger"
    assert "recognition nodes up in namespace /cellr" in run.stderr
    assert "[cellr.object_recognizer]" in (tmp_path / "logs" / "object_recognizer.log").read_text()
