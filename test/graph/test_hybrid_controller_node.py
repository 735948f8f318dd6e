"""The hybrid_controller node as a real process: lockstep answers, NaN rejection, watchdog, bad config."""
import math

import numpy as np
import pytest

from pbd_grasp.graph.loop_peer import LockstepPeer
from pbd_grasp.graph.processes import NodeDied

Q = (0.1, 0.4, 0.6, 0.5)  # spread, f1, f2, f3 proximal [rad]
NO_TOUCH = (0.0, 0.0, 0.0)
PARAMS = {"gains": [2.0, 0.05, 0.5, 0.5], "close_force_n": 3.0, "torque_limit_nm": [10.0] * 4,
          "watchdog_s": 0.2, "watchdog_action": "hold"}


def positions(q):
    """JointState positions (vocabulary.JOINT_NAMES order) of q = (spread, f1, f2, f3) proximal [rad]."""
    return [q[0], q[1], q[1] / 3, q[2], q[2] / 3, q[3], q[3] / 3]


@pytest.fixture
def peer(graph):
    peer = LockstepPeer(graph)
    peer.keep_commands = True
    return peer


def test_answers_every_tick_rejects_nan_and_trips_the_watchdog(launch_node, launcher, peer):
    controller = launch_node("hybrid_controller", PARAMS, topics=["/hand/effort_command"])
    peer.wait_for_controller()
    peer.start_episode("p1", [0.3, 0.0, 0.0, 0.0], force_n=5.0)

    for tick in range(20):
        peer.send_state(tick, positions(Q), NO_TOUCH)
        cmd = peer.command_for(tick)
        assert cmd.plan_id == "p1" and list(cmd.joint_names) == ["spread", "f1", "f2", "f3"]
        # hand-computed: e = (0.2, 3, 0, 0.2), f = D e, F = T^T f
        np.testing.assert_allclose(cmd.effort, [0.4, 0.175, -0.025, 0.15], atol=1e-12)

    peer.send_state(20, positions((math.nan, 0.4, 0.6, 0.5)), NO_TOUCH)
    cmd = peer.command_for(20, resend_s=10.0)
    np.testing.assert_allclose(cmd.effort, [0.4, 0.175, -0.025, 0.15])  # last safe command

    # The NaN state is not fresh: the watchdog counts from the last valid state (tick 19) and sends
    # the safe command for the next tick.
    safe = peer.command_for(21, resend_s=10.0)
    received = {m.tick: t for t, m in peer.commands}
    delay = received[21] - received[19]
    assert 0.2 - 0.01 <= delay < 0.2 + 0.15, f"watchdog after {delay:.3f} s"
    np.testing.assert_allclose(safe.effort, [0.4, 0.175, -0.025, 0.15])  # hold = last command
    peer.client.spin_until(lambda: peer.status[-1].phase == "watchdog" and peer.status[-1].watchdog_trips == 1
                           and peer.status[-1].rejected_inputs == 1, 10.0, "the watchdog's status")
    assert controller.alive
    assert launcher.stop(controller) == 0  # Ctrl-C is a normal exit


@pytest.mark.parametrize("params, message", [
    ({"gains": [1.0, -0.1, 0.5, 0.5]}, "parameter 'gains' must be >= 0, got -0.1"),
    ({"spin_s": 0.5}, "parameter 'spin_s' must be <= 0.01, got 0.5"),
    ({"spin_s": 1}, "parameter 'spin_s' is a double: write 1.0, got the integer 1"),
    ({"watchdog_action": "panic"}, "parameter 'watchdog_action' must be one of ['hold', 'open'], got 'panic'"),
    ({"transform": [1.0] * 16}, "transform is singular"),
])
def test_invalid_parameters_are_refused_at_start_naming_the_parameter(launch_node, params, message):
    with pytest.raises(NodeDied) as died:
        launch_node("hybrid_controller", params, topics=["/hand/effort_command"], timeout_s=20)
    assert died.value.returncode == 2
    assert message in died.value.last_lines


def test_two_processes_grasp_the_rice_box_to_force_closure(tmp_path):
    """hand_sim + hybrid_controller as OS processes, driven by `pbd-grasp grasp`."""
    import json
    import shutil
    import subprocess

    command = [shutil.which("pbd-grasp"), "grasp", "--object", "rice_box", "--grasp", "wrap",
               "--approach", "1.5708", "0", "0", "--preshape", "0", "0", "0", "0",
               "--gains", "0", "0", "0", "0", "--plot", str(tmp_path / "fig7.png"), "--json"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        out, err = process.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        process.terminate()  # SIGTERM: the command stops its node processes
        out, err = process.communicate(timeout=30)
        pytest.fail("pbd-grasp grasp did not finish in 240 s: " + err[-2000:])
    assert process.returncode == 0, out[-2000:] + err[-2000:]
    result = json.loads(out.strip().splitlines()[-1])
    assert result["outcome"] == "force_closure" and result["epsilon_l1"] > 0.05
    assert result["sim_time_s"] == pytest.approx(5.0, abs=0.002)
    controller = result["controller"]
    assert controller["ticks"] == 5000 and controller["settled"] and not controller["failed"]
    low, high = controller["pad_force_after_3s_n"]
    assert 4.5 <= low <= high <= 5.5  # within 10 % of the 5 N set-point after 3 s
    assert (tmp_path / "fig7.png").stat().st_size > 10_000


def test_a_state_stamped_in_the_far_future_mid_episode_is_rejected_and_the_episode_finishes(launch_node, graph):
    """One /hand/joint_states + /hand/tactile pair stamped 10^9 ticks ahead, injected while hand_sim and
    the controller run an episode: rejected and counted, never the reference; the episode ends."""
    from pbd_grasp_msgs.msg import ApproachVector, ControllerStatus, GraspPlan, GraspResult, TablePose, TactileArray
    from pbd_grasp_msgs.srv import ExecuteGrasp
    from sensor_msgs.msg import JointState

    from pbd_grasp.ros.qos import EVENTS, LOCKSTEP
    from pbd_grasp.vocabulary import JOINT_NAMES, TICK_NS, set_stamp, stamp_ns

    launch_node("hand_sim", {"camera_rate_hz": 0.0, "object_names": ["rice_box"], "object_poses": [0.0, 0.0, 0.0],
                             "realtime": True}, services=["/hand_sim/execute_grasp"])
    launch_node("hybrid_controller", topics=["/hand/effort_command"])
    results = graph.collect(GraspResult, "/grasp/result", EVENTS)
    status = graph.collect(ControllerStatus, "/controller/status", EVENTS)
    js_pub = graph.node.create_publisher(JointState, "/hand/joint_states", LOCKSTEP)
    tac_pub = graph.node.create_publisher(TactileArray, "/hand/tactile", LOCKSTEP)
    graph.wait_for_subscribers({"/hand/episode": 1, "/hand/joint_states": 1}, 30.0)
    graph.spin_until(lambda: js_pub.get_subscription_count() and tac_pub.get_subscription_count(), 10.0, "match")
    plan = GraspPlan(plan_id="p_future", object_name="rice_box", object_variant="primitive",
                     object_pose=TablePose(), barrett_grasp="wrap", preshape=[0.0] * 4, gains=[0.0] * 4,
                     approach=ApproachVector(theta=math.pi / 2, standoff=0.25), strategy="power", duration=2.0)
    assert graph.call(ExecuteGrasp, "/hand_sim/execute_grasp", ExecuteGrasp.Request(plan=plan), 20.0).accepted
    # Mid-episode (real time: 2 s) for the controller: its plan may come after hand_sim's first states.
    graph.spin_until(lambda: any(s.plan_id == "p_future" and s.ticks > 0 for s in status), 10.0,
                     "the controller in the episode")
    before = [s for s in status if s.plan_id == "p_future"][-1]
    future_tick = 10**9
    js = JointState(name=list(JOINT_NAMES), position=[0.0] * 7)
    set_stamp(js.header.stamp, future_tick * TICK_NS)
    tac = TactileArray(tick=future_tick, pad_names=["f1_pad", "f2_pad", "f3_pad"], normal_force=[9.0] * 3)
    tac.header = js.header
    js_pub.publish(js)
    tac_pub.publish(tac)
    graph.spin_until(lambda: results, 30.0, "the episode's result")
    assert results[-1].plan_id == "p_future" and results[-1].sim_time == pytest.approx(2.0)
    graph.spin_until(lambda: any(s.plan_id == "p_future" and s.rejected_inputs >= 2 for s in status), 5.0,
                     "the rejection in the controller's status")
    # The controller answered the real states after the injection (it would have ignored every one of
    # them had the bogus pair become its reference): up to the episode's last tick, nearly every one.
    def last_tick(s) -> int:
        return stamp_ns(s.header.stamp) // TICK_NS

    graph.spin_until(lambda: any(s.plan_id == "p_future" and last_tick(s) == 1999 for s in status), 5.0,
                     "the controller's status after the episode's last tick (1999)")
    last = [s for s in status if s.plan_id == "p_future"][-1]
    assert last.ticks - before.ticks >= 0.95 * (1999 - last_tick(before))
