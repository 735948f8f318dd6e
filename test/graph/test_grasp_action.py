"""The ExecuteGrasp action of hand_sim, driven through pbd_grasp.graph.commander against the real robot
side (hand_sim + hybrid_controller processes): feedback, result, cancel, rejections, a client that
disappears."""
from __future__ import annotations

import math
import signal
import subprocess
import sys
import textwrap

import pytest
from action_msgs.srv import CancelGoal
from pbd_grasp_msgs.msg import GraspResult
from unique_identifier_msgs.msg import UUID

from pbd_grasp.graph.client import private_client
from pbd_grasp.graph.commander import Commander, Refused
from pbd_grasp.ros.grasp_action import Result
from pbd_grasp.ros.qos import EVENTS
from pbd_grasp.vocabulary import CANCELED, FORCE_CLOSURE, TablePose

OBJECT, GRASP = "rice_box", "wrap"
SIM = {"camera_rate_hz": 0.0, "object_names": [OBJECT], "object_poses": [0.0, 0.0, 0.0]}
CANCEL_AT_S = 1.0  # episode time of the cancel [s]


@pytest.fixture
def graph(ros_env, launcher):
    """A GraphClient on a ROS domain of this test's own (pbd_grasp.graph.client.private_client): a
    hand_sim of an earlier test that is still on the session's domain's graph (its participant not yet
    timed out) once left a new hand_sim's services unanswered for 60 s."""
    client, launcher.env = private_client("test_action", launcher, ("hand_sim", "hybrid_controller"))
    with client:
        yield client


@pytest.fixture
def cell(launcher, graph):
    """A Commander on the real robot side, its scene the rice box alone."""
    launcher.start("hand_sim", SIM)
    launcher.start("hybrid_controller")
    commander = Commander(client=graph)
    commander.wait_until_ready(60.0, teacher=False)
    graph.wait_for_subscribers({"/hand/episode": 1, "/hand/joint_states": 1}, 30.0)
    # services are announced before the node spins (its constructor goes on): under load the first
    # answer can take a while
    commander.reset_scene({OBJECT: TablePose(0.0, 0.0, 0.0)}, target=OBJECT, timeout_s=60.0)
    yield commander
    commander.close()


def plan(cell, plan_id: str, **fields):
    msg = cell.plan_grasp(OBJECT, GRASP, plan_id=plan_id)
    for key, value in fields.items():
        setattr(msg, key, value)
    return msg


def wait_feedback(task, until_s: float) -> None:
    while not task.is_complete() and (task.feedback() is None or task.feedback().episode_time < until_s):
        pass


def test_a_grasp_goal_streams_feedback_and_ends_in_the_result_on_grasp_result(cell, graph):
    published = graph.collect(GraspResult, "/grasp/result", EVENTS)
    task = cell.start_grasp(plan(cell, "g1"))
    result = task.result(300.0)
    graph.spin_until(lambda: any(r.plan_id == "g1" for r in published), 10.0, "/grasp/result of g1")
    on_topic = next(r for r in published if r.plan_id == "g1")
    assert task.status == "succeeded" and result.error_code == Result.NONE and result.error_msg == ""
    assert result.result.outcome == on_topic.outcome == FORCE_CLOSURE
    assert result.result.epsilon_l1 == on_topic.epsilon_l1 > 0.0
    ticks = [f.tick for f in task.feedbacks]
    sim_s, wall_s = result.result.sim_time, result.result.wall_time
    # every 40 ticks (25 Hz of simulated time) and at most 25 per second of wall time: each gap is the
    # longer of the two, so at least 25 x sim x wall / (sim + wall) (a few may be lost on a busy machine)
    assert 0.8 * 25 * sim_s * wall_s / (sim_s + wall_s) <= len(ticks) <= 25 * min(sim_s, wall_s) + 2, len(ticks)
    assert ticks == sorted(set(ticks)) and all(b - a >= 40 for a, b in zip(ticks, ticks[1:]))
    last = task.feedbacks[-1]
    assert math.isclose(last.episode_time, last.tick * 1e-3)
    assert {f.phase for f in task.feedbacks} >= {"closing", "holding"} or "settled" in {f.phase for f in task.feedbacks}
    assert math.isclose(last.pad_force_sum, sum(last.pad_forces)) and last.pad_force_sum > 0.5 * last.force_setpoint
    assert last.contacts >= 2 and last.force_setpoint > 0.0


def test_cancel_stops_and_opens_the_hand_ends_canceled_and_frees_the_lane(cell, graph):
    task = cell.start_grasp(plan(cell, "c1"))
    wait_feedback(task, CANCEL_AT_S)
    asked_tick = task.feedback().tick
    assert task.cancel()
    result = task.result(30.0)
    assert task.status == "canceled" and result.error_code == Result.CANCELED
    assert result.result.outcome == CANCELED
    took = round(result.result.sim_time * 1000) - asked_tick
    ticks = [f.tick for f in task.feedbacks]
    spacing = max(b - a for a, b in zip(ticks, ticks[1:]))  # <= 25 feedbacks a second of wall time
    assert 0 <= took <= spacing + 50, (took, spacing)  # within a few ticks of the next feedback due
    assert max(result.result.final_joint_angles[1:]) < 0.05  # fingers open
    assert not task.cancel()  # a finished goal: answered, nothing canceled
    again = cell.start_grasp(plan(cell, "c2"))  # the lane is free at once
    assert again.result(300.0).result.outcome == FORCE_CLOSURE


def test_bad_goals_and_a_second_goal_are_rejected_with_the_reason(cell):
    bad = {
        "NaN force": dict(force_setpoint=math.nan),
        "unknown object": dict(object_name="teapot"),
        "out of reach": dict(object_pose=plan(cell, "x").object_pose.__class__(x=0.0, y=-0.9, phi=0.0)),
    }
    reasons = {}
    for what, fields in bad.items():
        with pytest.raises(Refused) as refused:
            cell.start_grasp(plan(cell, f"bad {what}", **fields))
        reasons[what] = str(refused.value)
    assert "force_setpoint" in reasons["NaN force"]
    assert "teapot" in reasons["unknown object"]
    assert "reach" in reasons["out of reach"] or "table" in reasons["out of reach"], reasons
    running = cell.start_grasp(plan(cell, "r1"))
    with pytest.raises(Refused, match="still running"):
        cell.start_grasp(plan(cell, "r2"))
    assert running.result(300.0).result.plan_id == "r1"


def test_cancel_of_an_unknown_goal_is_answered_and_changes_nothing(cell, graph):
    request = CancelGoal.Request()
    request.goal_info.goal_id = UUID(uuid=list(range(16)))
    answer = graph.call(CancelGoal, "/hand_sim/execute_grasp/_action/cancel_goal", request, 10.0)
    assert answer.return_code == CancelGoal.Response.ERROR_UNKNOWN_GOAL_ID and not answer.goals_canceling
    assert cell.start_grasp(plan(cell, "u1")).result(300.0).result.outcome == FORCE_CLOSURE


CLIENT = textwrap.dedent("""
    import sys, time
    from pbd_grasp.graph.commander import Commander
    with Commander() as cell:
        cell.wait_until_ready(60.0, teacher=False)
        plan = cell.plan_grasp("rice_box", "wrap", plan_id="orphan")
        plan.duration = 2.0
        task = cell.start_grasp(plan)
        print("accepted", flush=True)
        while True:
            task.is_complete()
""")


def test_a_client_that_disappears_mid_goal_does_not_leave_the_hand_busy(cell, graph, launcher):
    published = graph.collect(GraspResult, "/grasp/result", EVENTS)
    orphan = subprocess.Popen([sys.executable, "-c", CLIENT], stdout=subprocess.PIPE, text=True, env=launcher.env)
    try:
        assert orphan.stdout.readline().strip() == "accepted"
        orphan.send_signal(signal.SIGKILL)
    finally:
        orphan.wait(10)
    graph.spin_until(lambda: any(r.plan_id == "orphan" for r in published), 60.0, "the orphan's result")
    task = cell.start_grasp(plan(cell, "after"))
    assert task.result(300.0).result.outcome == FORCE_CLOSURE


def test_rclpy_graph_api_lists_the_action_as_ros2cli_would(cell, graph):
    """What `ros2 action list -t` and `ros2 action info` read (ros2action.api: rclpy.action.graph)."""
    from rclpy.action import get_action_names_and_types, get_action_server_names_and_types_by_node

    graph.spin_until(lambda: get_action_server_names_and_types_by_node(graph.node, "hand_sim", "/"), 30.0,
                     "hand_sim's action server on the graph")
    assert ("/hand_sim/execute_grasp", ["pbd_grasp_msgs/action/ExecuteGrasp"]) in get_action_names_and_types(graph.node)
    assert get_action_server_names_and_types_by_node(graph.node, "hand_sim", "/") == [
        ("/hand_sim/execute_grasp", ["pbd_grasp_msgs/action/ExecuteGrasp"])]
