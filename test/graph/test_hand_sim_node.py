"""The hand_sim node as a real process, driven by this test acting as a trivial controller process."""
import math
import time

import pytest
from pbd_grasp_msgs.msg import ApproachVector, GraspPlan, GraspResult, HandCommand, TablePose, TactileArray
from pbd_grasp_msgs.srv import ExecuteGrasp, MoveObject, ResetScene
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from pbd_grasp.ros.lockstep_io import FastLane
from pbd_grasp.ros.qos import EVENTS, LATCHED, LOCKSTEP
from pbd_grasp.vocabulary import CONTROLLER_LOST

PARAMS = {"camera_rate_hz": 0.0, "object_names": ["orange"], "object_poses": [0.0, 0.0, 0.0],
          "tick_timeout_s": 5.0, "controller_lost_s": 30.0}  # long: this test answers every tick itself
SERVICES = ["/hand_sim/execute_grasp", "/hand_sim/reset_scene"]
CLOSE = [0.0, 0.2, 0.2, 0.2]  # spread, f1, f2, f3 torques [N m]


class Controller:
    """The hybrid_controller side of the lockstep protocol, trivial: constant torques."""

    def __init__(self, node):
        self.node = node
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)
        self.states, self.tactile, self.results, self.episodes = [], [], [], []
        self.tactile_wall_s = []  # perf_counter at each tactile arrival [s]
        self.auto_answer = False  # answer each new tick's tactile at once, inside its callback
        node.create_subscription(JointState, "/hand/joint_states", self.states.append, LOCKSTEP)
        self.tactile_sub = node.create_subscription(TactileArray, "/hand/tactile", self._on_tactile,
                                                    LOCKSTEP)
        node.create_subscription(GraspResult, "/grasp/result", self.results.append, EVENTS)
        node.create_subscription(GraspPlan, "/hand/episode", self.episodes.append, LATCHED)
        self.cmd_pub = node.create_publisher(HandCommand, "/hand/effort_command", LOCKSTEP)
        self.clients = {}

    def _on_tactile(self, msg):
        if self.auto_answer and (not self.tactile or msg.tick > self.tactile[-1].tick):
            self.command(msg.tick)
        self.tactile.append(msg)
        self.tactile_wall_s.append(time.perf_counter())

    def spin_until(self, done, timeout_s=20.0):
        deadline = time.monotonic() + timeout_s
        while not done():
            assert time.monotonic() < deadline, "timed out waiting for hand_sim"
            self.executor.spin_once(timeout_sec=0.01)

    def spin_for(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def call(self, srv_type, name, request, attempts=3):
        """Call a service; re-send when the response is lost (a Fast DDS discovery race right after
        start-up). Returns None if no attempt was answered."""
        if name not in self.clients:
            self.clients[name] = self.node.create_client(srv_type, name)
            assert self.clients[name].wait_for_service(timeout_sec=20)
            self.spin_for(0.5)
        for _ in range(attempts):
            future = self.clients[name].call_async(request)
            deadline = time.monotonic() + 5.0
            while not future.done() and time.monotonic() < deadline:
                self.executor.spin_once(timeout_sec=0.01)
            if future.done():
                return future.result()
        return None

    def start(self, ticks):
        """Ask hand_sim for an orange episode of `ticks` ticks; wait for its tick-0 state."""
        # One attempt: a re-send would get the same answer (the running episode is this plan's).
        answer = self.call(ExecuteGrasp, "/hand_sim/execute_grasp",
                           ExecuteGrasp.Request(plan=orange_plan(ticks)), attempts=1)
        assert answer is None or answer.accepted, answer.message
        self.spin_until(lambda: self.episodes and self.states)
        assert self.episodes[-1].plan_id == "p1"

    def await_tick(self, tick):
        self.spin_until(lambda: self.tactile and self.tactile[-1].tick >= tick)

    def command(self, tick, plan_id="p1", effort=CLOSE):
        self.cmd_pub.publish(HandCommand(tick=tick, plan_id=plan_id, joint_names=["spread", "f1", "f2", "f3"],
                                         effort=list(effort)))


def tick_of(msg):
    return (msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec) // 1_000_000


@pytest.fixture
def ctl(rclpy_node):
    return Controller(rclpy_node)


def orange_plan(ticks):
    return GraspPlan(plan_id="p1", object_name="orange", object_variant="primitive",
                     object_pose=TablePose(x=0.0, y=0.0, phi=0.0), barrett_grasp="precision_disc",
                     preshape=[math.pi / 3, 0.0, 0.0, 0.0], approach=ApproachVector(standoff=0.25),
                     strategy="power", duration=ticks * 0.001)


def test_lockstep_advances_exactly_one_step_per_command(launch_node, launcher, ctl):
    sim = launch_node("hand_sim", PARAMS, services=SERVICES)
    ticks = 40
    ctl.start(ticks)
    for tick in range(ticks):
        ctl.spin_until(lambda: any(tick_of(s) == tick for s in ctl.states))
        if tick == 5:  # a stale tick and a foreign plan must not step the simulator
            ctl.command(tick - 1)
            ctl.command(tick, plan_id="other")
            ctl.spin_for(0.2)
            assert max(tick_of(s) for s in ctl.states) == tick
        if tick == 7:  # bad input: NaN torque is rejected (last command held), the node goes on
            ctl.command(tick, effort=[0.0, math.nan, 0.1, 0.1])
        else:
            ctl.command(tick)
    ctl.spin_until(lambda: ctl.results)
    result = ctl.results[-1]
    # One state per tick, in order; a tick waiting for its command is re-sent (resend_s), never
    # stepped twice: the 0.2 s at tick 5 re-sent it, then the result.
    seen = [t.tick for t in ctl.tactile]
    assert sorted(set(seen)) == list(range(ticks)) and seen == sorted(seen)
    assert sorted({tick_of(s) for s in ctl.states}) == list(range(ticks))
    assert seen.count(5) >= 3
    assert result.plan_id == "p1" and result.timeouts == 0
    assert result.sim_time == pytest.approx(ticks * 0.001)
    assert result.outcome in ("force_closure", "failed")
    assert list(ctl.states[-1].name) == ["spread", "f1_proximal", "f1_distal", "f2_proximal",
                                         "f2_distal", "f3_proximal", "f3_distal"]
    # The fingers closed under the constant torque: the proximal angles grew.
    assert ctl.states[-1].position[1] > ctl.states[0].position[1] + 0.01
    assert sim.alive


def test_a_lost_command_costs_re_sends_then_one_counted_timeout(launch_node, ctl):
    launch_node("hand_sim", dict(PARAMS, tick_timeout_s=0.4, resend_s=0.02), services=SERVICES)
    ticks = 20
    ctl.start(ticks)
    for tick in range(ticks):
        ctl.await_tick(tick)
        if tick == 10:  # lost: hand_sim re-sends the state of tick 10, then holds the last command
            continue
        ctl.command(tick)
    ctl.spin_until(lambda: ctl.results)
    seen = [t.tick for t in ctl.tactile]
    first_10, first_11 = seen.index(10), seen.index(11)
    assert first_11 - first_10 >= 5  # re-sent every 20 ms for 0.4 s (some may be lost in stalls)
    assert ctl.tactile_wall_s[first_11] - ctl.tactile_wall_s[first_10] >= 0.4
    assert sorted(set(seen)) == list(range(ticks))
    assert ctl.results[-1].timeouts == 1 and ctl.results[-1].sim_time == pytest.approx(ticks * 0.001)


def test_a_controller_that_stops_answering_ends_the_episode_as_controller_lost(launch_node, ctl):
    """Not stepped on its last command until the plan's duration (a dead remote controller made `grasp`
    report force closure 113 s later from its stale status): ended controller_lost_s after its last command."""
    sim = launch_node("hand_sim", dict(PARAMS, tick_timeout_s=0.05, controller_lost_s=0.5), services=SERVICES)
    ctl.start(20_000)  # 20 s of simulated time
    for tick in range(20):
        ctl.await_tick(tick)
        ctl.command(tick)
    stopped = time.monotonic()
    ctl.spin_until(lambda: ctl.results, 10.0)
    result = ctl.results[-1]
    assert result.outcome == CONTROLLER_LOST and "controller lost" in result.message, result.message
    assert time.monotonic() - stopped < 3.0 and result.sim_time < 1.0 and 0 < result.timeouts <= 10
    assert sim.alive


def test_a_re_sent_request_gets_the_first_answer_and_the_scene_cannot_change_under_a_running_episode(
        launch_node, ctl):
    """The graph client re-sends a request after 3 s: a second request to a hand_sim that was only slow
    returned 'still running', and the CLI said 'refused' while the grasp ran to force closure."""
    launch_node("hand_sim", PARAMS, services=SERVICES + ["/hand_sim/move_object"])
    ctl.start(500)
    again = ctl.call(ExecuteGrasp, "/hand_sim/execute_grasp", ExecuteGrasp.Request(plan=orange_plan(500)))
    assert again.accepted and again.message == "episode 'p1' started: 500 ticks", again.message
    other = orange_plan(500)
    other.plan_id = "p2"
    busy = ctl.call(ExecuteGrasp, "/hand_sim/execute_grasp", ExecuteGrasp.Request(plan=other))
    assert not busy.accepted and "'p1' is still running" in busy.message
    moved = ctl.call(MoveObject, "/hand_sim/move_object", MoveObject.Request(object_name="orange",
                                                                             pose=TablePose(x=0.1, y=0.0, phi=0.0)))
    assert not moved.success and "'p1' is running" in moved.message
    assert len(ctl.episodes) == 1 and not ctl.results, "one episode, still running"


def test_realtime_releases_tick_k_no_earlier_than_k_ms_after_the_first_command(launch_node, ctl):
    launch_node("hand_sim", dict(PARAMS, realtime=True), services=SERVICES)
    ticks = 300
    ctl.start(ticks)
    # Answer every state at once, on the fast lane (lockstep alone runs faster than 1 kHz here), so
    # that hand_sim's pacing is what holds the states back.
    lane = FastLane([ctl.tactile_sub], ctl.executor)
    ctl.auto_answer = True
    first_command = time.perf_counter()  # before the send: hand_sim's clock starts when it arrives
    ctl.command(0)
    deadline = time.monotonic() + 30.0
    while not ctl.results:
        assert time.monotonic() < deadline, "timed out waiting for hand_sim"
        lane.spin_once(0.01)
    arrival = {}
    for msg, wall in zip(ctl.tactile, ctl.tactile_wall_s):
        arrival.setdefault(msg.tick, wall)
    assert sorted(arrival) == list(range(ticks))
    early = {k: round((arrival[k] - first_command - k * 0.001) * 1e6) for k in range(1, ticks)
             if arrival[k] - first_command < k * 0.001}
    assert not early, f"{len(early)} states released before their wall-clock time (tick: us): " \
                      f"{dict(list(early.items())[:5])}"
    assert ctl.results[-1].timeouts == 0


def test_bad_scene_requests_are_refused_and_the_node_keeps_running(launch_node, ctl):
    sim = launch_node("hand_sim", PARAMS, services=SERVICES)
    unknown = ctl.call(ResetScene, "/hand_sim/reset_scene", ResetScene.Request(
        object_names=["teapot"], poses=[TablePose()], variant="primitive"))
    assert not unknown.success and "teapot" in unknown.message
    off_table = ctl.call(ResetScene, "/hand_sim/reset_scene", ResetScene.Request(
        object_names=["mug"], poses=[TablePose(x=2.0)], variant="primitive"))
    assert not off_table.success and "off the table" in off_table.message
    bad_plan = orange_plan(10)
    bad_plan.object_name = "bottle"  # not in the scene
    refused = ctl.call(ExecuteGrasp, "/hand_sim/execute_grasp", ExecuteGrasp.Request(plan=bad_plan))
    assert not refused.accepted and "bottle" in refused.message
    ok = ctl.call(ResetScene, "/hand_sim/reset_scene", ResetScene.Request(
        object_names=["mug", "bottle"], poses=[TablePose(x=0.1), TablePose(x=-0.2)], variant="detailed",
        target="bottle"))
    assert ok.success, ok.message
    assert sim.alive


class LawController:
    """A real hybrid controller in this process answering hand_sim's states (pbd_grasp.lane.lockstep
    pairing + pbd_grasp.control law); `drop_tick` ignores the first arrival of that tick's state."""

    def __init__(self, node, drop_tick=None):
        from pbd_grasp.control import Setpoints
        from pbd_grasp.lane.lockstep import StatePairing
        from pbd_grasp.learning.execution import make_controller
        from pbd_grasp.parameters.hybrid_controller import configured_law

        self.law = make_controller("hybrid", configured_law("hybrid"))
        self.law.reset(Setpoints(spread_rad=0.0, force_n=5.0))
        self.pairing = StatePairing()
        self.drop_tick, self.dropped = drop_tick, False
        self.trajectory = {}  # tick -> JointState positions
        self.command = None
        self._q = {}
        self.node = node
        self.cmd_pub = node.create_publisher(HandCommand, "/hand/effort_command", LOCKSTEP)
        self.subs = [node.create_subscription(JointState, "/hand/joint_states", self._on_joints, LOCKSTEP),
                     node.create_subscription(TactileArray, "/hand/tactile", self._on_tactile, LOCKSTEP)]

    def close(self):
        for sub in self.subs:
            self.node.destroy_subscription(sub)
        self.node.destroy_publisher(self.cmd_pub)

    def _lost(self, tick) -> bool:
        """True once: for the first arrival of drop_tick's state."""
        if tick == self.drop_tick and not self.dropped:
            self.dropped = True
            return True
        return False

    def _on_joints(self, msg):
        tick = tick_of(msg)
        self._q[tick] = msg
        self.trajectory.setdefault(tick, list(msg.position))

    def _on_tactile(self, msg):
        import pbd_grasp.lane.lockstep as ls

        joints = self._q.get(msg.tick)
        if joints is None or self._lost(msg.tick):
            return
        stamp = msg.tick * 1_000_000
        p = joints.position
        self.pairing.joints(stamp, (p[0], p[1], p[3], p[5]))
        if self.pairing.tactile_half(stamp, msg.tick, tuple(msg.normal_force)) == ls.STEP:
            cmd = self.law.update(list(self.pairing.q), list(self.pairing.tactile), stamp * 1e-9)
            self.command = HandCommand(tick=msg.tick, plan_id="wrap", joint_names=["spread", "f1", "f2", "f3"],
                                       effort=cmd.tolist())
        if self.command is not None:
            self.cmd_pub.publish(self.command)


def test_a_lost_state_is_resent_and_the_episode_stays_bit_identical(launch_node, graph):
    """One state lost mid-episode is re-sent after the shipped resend_s, no tick times out, and the
    joint trajectory equals an undisturbed run's to the bit. tick_timeout_s is widened from the
    shipped 0.05 s so that a loaded machine's late (not lost) command cannot count as a timeout: the
    wall-clock deadline is not what this test checks (PacerSettings refuses resend_s >= tick_timeout_s)."""
    launch_node("hand_sim", {"camera_rate_hz": 0.0, "object_names": ["rice_box"], "object_poses": [0.0, 0.0, 0.0],
                             "tick_timeout_s": 0.5}, services=SERVICES)
    plan = GraspPlan(plan_id="wrap", object_name="rice_box", object_variant="primitive",
                     object_pose=TablePose(x=0.0, y=0.0, phi=0.0), barrett_grasp="wrap",
                     preshape=[0.0, 0.0, 0.0, 0.0], approach=ApproachVector(theta=math.pi / 2, standoff=0.25),
                     strategy="power", gains=[0.0] * 4, duration=0.4)
    results = graph.collect(GraspResult, "/grasp/result", EVENTS)
    runs = []
    for drop in (None, 150):
        controller = LawController(graph.node, drop)
        graph.wait_for_subscribers({"/hand/effort_command": 1}, 10.0)
        answer = graph.call(ExecuteGrasp, "/hand_sim/execute_grasp", ExecuteGrasp.Request(plan=plan), 20.0)
        assert answer.accepted, answer.message
        graph.spin_until(lambda n=len(runs): len(results) > n, 60.0, "the grasp result")
        runs.append((controller, results[-1]))
        controller.close()
    (undisturbed, first), (disturbed, second) = runs
    assert disturbed.dropped and first.timeouts == 0 and second.timeouts == 0
    assert sorted(undisturbed.trajectory) == sorted(disturbed.trajectory) == list(range(400))
    assert all(undisturbed.trajectory[k] == disturbed.trajectory[k] for k in range(400))
    assert undisturbed.trajectory[399] != undisturbed.trajectory[0]  # the fingers moved
