"""A user's own node in place of one of the cell's: what `--external ROLE` refuses (a role whose contract
is not on the graph, an unknown role, the old --remote). The runs with the examples of examples/ in
place of the cell's nodes, and their checks, are docs/tutorials/03_your_own_node.md's blocks
(test_tutorials runs them)."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

TIMEOUT_S = 600


def pbd_grasp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pbd_grasp.cli", *args], capture_output=True, text=True,
                          timeout=TIMEOUT_S, env=dict(os.environ))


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
