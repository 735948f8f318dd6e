"""hand_sim's side of the lockstep protocol on a GraphClient, for the loop benchmark and the tests.

The same StatePublisher (/clock, /hand/joint_states, /hand/tactile) and FastLane as the hand_sim
node, without the simulator: the caller steps its own HandSimulator (or nothing) with the commands.
"""
from __future__ import annotations

import math
import time

from pbd_grasp_msgs.msg import ControllerStatus, GraspPlan

from pbd_grasp.control.law import PAPER_FORCE_N
from pbd_grasp.graph.client import GraphClient, GraphTimeout
from pbd_grasp.lane.lockstep import COMPOSED_ROUNDS, SPIN_S
from pbd_grasp.planning.mapping import GraspScheme, PlannedGrasp
from pbd_grasp.ros.lockstep_io import FastLane, StatePublisher, command_subscription
from pbd_grasp.ros.messages import plan_message
from pbd_grasp.ros.qos import EVENTS, LATCHED
from pbd_grasp.vocabulary import POWER, Approach, TablePose

EPISODE_S = 600.0  # the benchmark's one long episode [s of simulated time]


class LockstepPeer:
    """Publishes states and takes the controller's commands through a FastLane.

    Args:
        client: the GraphClient whose node publishes and subscribes.
        spin_s: busy-poll window of the lane [s].
        hosted: lane subscriptions of a node of this process (the controller as cell_container hosts it:
            the composed lane), served by the same FastLane before the command.
    """

    def __init__(self, client: GraphClient, spin_s: float = SPIN_S, hosted: tuple = ()):
        self.client = client
        node = client.node
        self.plan_id = ""  # the episode whose commands are taken ('' = the ping-pong's, which names none)
        self.command = None  # last HandCommand
        self.command_time = 0.0  # perf_counter at its arrival [s]
        self.keep_commands = False  # keep every (arrival perf_counter [s], HandCommand) in `commands`
        self.commands: list[tuple[float, object]] = []
        self.resends = 0
        self.status = client.collect(ControllerStatus, "/controller/status", EVENTS)
        self.state_out = StatePublisher(node)
        self.plan_pub = node.create_publisher(GraspPlan, "/hand/episode", LATCHED)
        self._cmd_sub = command_subscription(node, self._on_command)
        self.lane = FastLane([*hosted, self._cmd_sub], client.executor, spin_s=spin_s,
                             max_rounds=COMPOSED_ROUNDS if hosted else 0)

    def close(self) -> None:
        """Remove the peer's publishers and subscription from the client's node."""
        node = self.client.node
        for pub in (self.state_out.js_pub, self.state_out.tac_pub, self.state_out.clock_pub, self.plan_pub):
            node.destroy_publisher(pub)
        node.destroy_subscription(self._cmd_sub)

    def _on_command(self, msg) -> None:
        if msg is None or msg.plan_id != self.plan_id:
            return  # undecodable, or an answer to an earlier episode
        self.command, self.command_time = msg, time.perf_counter()
        if self.keep_commands:
            self.commands.append((self.command_time, msg))

    def wait_for_controller(self, timeout_s: float = 30.0) -> None:
        """Until the controller's subscriptions and command publisher are matched."""
        self.client.wait_for_topics(["/hand/effort_command"], timeout_s)
        self.client.wait_for_subscribers({"/hand/joint_states": 1, "/hand/tactile": 1, "/hand/episode": 1},
                                         timeout_s)

    def start_episode(self, plan_id: str, preshape_rad, force_n: float = PAPER_FORCE_N,
                      duration_s: float = EPISODE_S) -> None:
        """Publish a rice-box wrap plan on /hand/episode and wait until the controller reports it."""
        self.plan_id, self.command = plan_id, None
        scheme = GraspScheme("wrap", POWER, tuple(preshape_rad), force_setpoint_n=force_n, duration_s=duration_s)
        plan = plan_message(PlannedGrasp(scheme, "rice_box", Approach(math.pi / 2, 0.0, 0.0), TablePose(0.0, 0.0)),
                            plan_id, "primitive")
        deadline = time.monotonic() + 10.0
        while True:  # published again while unreported: a sample sent before the reader matched is lost
            self.plan_pub.publish(plan)
            try:
                self.client.spin_until(lambda: any(s.plan_id == plan_id for s in self.status),
                                       min(1.0, max(deadline - time.monotonic(), 0.0)), "report")
                return
            except GraphTimeout:
                if time.monotonic() >= deadline:
                    raise GraphTimeout(f"hybrid_controller reporting plan {plan_id}: nothing within 10 s") from None

    def send_state(self, tick: int, positions, tactile) -> None:
        """Publish one tick's state (stamp tick ms): positions in JOINT_NAMES order [rad], tactile (3,) [N]."""
        self.state_out.publish(tick, positions, tactile)

    def wait_until(self, wall_s: float) -> None:
        """Serve messages until perf_counter() >= wall_s [s] (pacing without sleeping deaf)."""
        while (left := wall_s - time.perf_counter()) > 0.0:
            self.lane.spin_once(left, paced=True)

    def command_for(self, tick: int, timeout_s: float = 5.0, resend_s: float = 0.02):
        """Spin until the command of `tick` arrived; returns it. Re-sends the state every resend_s
        meanwhile (counted in `resends`; the controller answers a repeat again)."""
        start = time.perf_counter()
        while self.command is None or self.command.tick < tick:
            now = time.perf_counter()
            if now - start > timeout_s:
                raise TimeoutError(f"no command for tick {tick} within {timeout_s} s")
            next_send = self.state_out.published_wall_s + resend_s
            if now > next_send:
                self.state_out.republish()
                self.resends += 1
                next_send = now + resend_s
            self.lane.spin_once(min(next_send - now, 0.01))
        return self.command
