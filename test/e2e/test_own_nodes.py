"""A user's own node in place of one of the cell's, as docs/tutorials/03_your_own_node.md tells it: the example nodes of
examples/ (plain rclpy) started by hand, `pbd-grasp demo|grasp --external ROLE` starting the rest and
waiting for the role's contract (docs/contracts.md), not for a node name."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pbd_grasp.viz.demo_outputs import grasp_log, open_bag

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TIMEOUT_S = 600


def pbd_grasp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pbd_grasp.cli", *args], capture_output=True, text=True,
                          timeout=TIMEOUT_S, env=dict(os.environ))


def messages(bag: Path, topic: str) -> list:
    with open_bag(bag) as reader:
        wanted = [c for c in reader.connections if c.topic == topic]
        return [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=wanted)]


def start_example(launcher, name: str, *ros_args: str):
    """examples/<name>.py as a watched process on the session's domain."""
    return launcher.run(name, [sys.executable, str(EXAMPLES / f"{name}.py"), *(("--ros-args", *ros_args)
                                                                             if ros_args else ())])


def test_a_demo_with_the_users_grasp_classifier_in_place_of_the_cells(ros_env, launcher, tmp_path):
    start_example(launcher, "my_grasp_classifier", "-p", "grasp_type:=small_diameter")
    out = tmp_path / "demo"
    done = pbd_grasp("demo", "--object", "rice_box", "--grasp", "large_diameter", "--external",
                     "grasp_classifier", "--out", str(out), "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    # the role was found by its contract, filled by a node of another name; the cell's was never started
    assert summary["external"] == {"grasp_classifier": ["my_grasp_classifier"]}
    assert not (out / "logs" / "grasp_classifier.log").exists()
    assert (out / "logs" / "grasp_mapper.log").exists()
    # the teacher showed a large-diameter grasp; the user's classifier answers small_diameter, and the
    # rest of the cell went on with its answer: the bag's /grasp/human is the user's node's message
    human = messages(out / "bag", "/grasp/human")
    assert [(h.grasp_type, h.demonstration_id) for h in human] == [("small_diameter", "my_grasp_classifier-1")]
    assert summary["recognized_grasp"] == "small_diameter" and summary["barrett_grasp"] == "wrap"
    assert summary["outcome"] == "force_closure"
    assert [e.grasp.grasp_type for e in messages(out / "bag", "/demo/event")] == ["small_diameter"]


def test_a_grasp_with_the_users_controller_reaches_force_closure_in_lockstep_and_plots_from_the_bag(
        ros_env, launcher, tmp_path):
    start_example(launcher, "my_controller")
    bag, plot = tmp_path / "bag", tmp_path / "grasp.png"
    done = pbd_grasp("grasp", "--object", "rice_box", "--grasp", "wrap", "--external", "hybrid_controller",
                     "--bag", str(bag), "--plot", str(plot), "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    out = json.loads(done.stdout)
    assert out["external"] == {"hybrid_controller": ["my_controller"]}
    assert out["outcome"] == "force_closure" and out["epsilon_l1"] > 0.0
    assert out["tick_timeouts"] == 0  # every tick answered in lockstep
    assert out["controller"] is None  # the user's node sends no /controller/status (a `may` of its contract)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out["plot"] == str(plot)
    commands = messages(bag, "/hand/effort_command")
    ticks = sorted({c.tick for c in commands})
    # hand_sim stepped all 5,000 ticks on commands (no timeouts above); the bag holds them from tick 0 on
    # without a gap. Its tail may be short under load: the cell's nodes wait at shutdown until the recorder
    # has acknowledged their last messages, a user's node is not stopped by the command (seen: 4,726 of
    # 5,000 at load average 25 on 2 cores).
    assert ticks == list(range(len(ticks))) and len(ticks) >= 4000
    assert {tuple(c.joint_names) for c in commands} == {("spread", "f1", "f2", "f3")}
    assert {c.plan_id for c in commands} == {out["plan_id"]}
    # its law is the example's, not the cell's: a constant 0.5 N m closing torque before contact
    assert all(list(c.effort[1:]) == [0.5, 0.5, 0.5] for c in commands if c.tick < 10)
    log = grasp_log(bag)
    assert log["tactile_n"][-1].min() > 0.2  # all three pads hold the box at the end


def test_a_role_whose_contract_is_not_on_the_graph_times_out_naming_what_is_missing(ros_env, launcher, tmp_path):
    # a node of the right name that speaks none of the contract: the wait is for endpoints, not names
    launcher.run("hybrid_controller", [sys.executable, "-c", "import rclpy, rclpy.node; rclpy.init(); "
                                       "rclpy.spin(rclpy.node.Node('hybrid_controller'))"])
    env = dict(os.environ)
    done = subprocess.run([sys.executable, "-c", "import sys; from pbd_grasp.graph import grasp; "
                           "grasp.START_S = 8.0; from pbd_grasp.cli import main; "
                           "sys.exit(main(['grasp', '--external', 'hybrid_controller', '--json']))"],
                          capture_output=True, text=True, timeout=TIMEOUT_S, env=env)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "role 'hybrid_controller' (--external)" in done.stderr
    assert "publishes /hand/effort_command [pbd_grasp_msgs/msg/HandCommand] (reliable, volatile): no publisher" \
        in done.stderr
    assert "subscribes /hand/episode" in done.stderr and "docs/contracts.md" in done.stderr


@pytest.mark.parametrize("argv, message", [
    (["demo", "--external", "gripper"], "unknown role 'gripper'"),
    (["demo", "--external", "recorder"], "unknown role 'recorder'"),
    (["grasp", "--external", "glove"], "unknown role 'glove': one of hand_sim, hybrid_controller, robot"),
])
def test_an_unknown_role_is_refused_before_anything_starts(argv, message):
    done = pbd_grasp(*argv)
    assert done.returncode == 2 and message in done.stderr, done.stderr


def test_remote_is_the_old_name_of_external_and_says_so():
    done = pbd_grasp("demo", "--remote", "robot", "--realtime")
    assert done.returncode == 2
    assert "--remote is now --external" in done.stderr
    assert "--realtime needs hand_sim here" in done.stderr
