"""Node `hybrid_controller`: a grasp control law (parameter `law`, default the hybrid force/position law;
pbd_grasp.control) at 1 kHz in lockstep.

Subscribes /hand/joint_states + /hand/tactile (one pair per simulated 1 ms tick, paired by stamp with
pbd_grasp.lane.lockstep.StatePairing), answers each pair with /hand/effort_command for that tick; resets to
each plan on /hand/episode; publishes /controller/status and /diagnostics at status_rate_hz; a
wall-clock watchdog sends the safe command when states stop arriving during an episode. Nothing is
logged per tick; per tick the node converts the two messages, steps the law and fills one reused
HandCommand. During an episode the two state topics are served by a FastLane
(pbd_grasp.ros.lockstep_io), the rest (plans, results, timers) by the executor. The episodes' logic
is pbd_grasp.learning.controller_episodes.ControllerEpisodes; this module converts messages.
"""
from __future__ import annotations

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from pbd_grasp_msgs.msg import ControllerStatus, GraspPlan, GraspResult, HandCommand, TactileArray
from sensor_msgs.msg import JointState

from pbd_grasp.control import DEFAULT_LAW, LawNotFound, Watchdog
from pbd_grasp.lane import lockstep
from pbd_grasp.lane.lockstep import SLOW_PERIOD_S
from pbd_grasp.learning.controller_episodes import ControllerEpisodes
from pbd_grasp.parameters import ParameterError
from pbd_grasp.parameters.hybrid_controller import law_values, schema_for
from pbd_grasp.ros import rcl
from pbd_grasp.ros.cell_node import CellNode, enable_realtime, run_node
from pbd_grasp.ros.lockstep_io import FastLane, ViewerMirror, decode
from pbd_grasp.ros.messages import controller_status_msg, diagnostics_msg, plan_from_msg
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import EVENTS, LATCHED, LOCKSTEP, STATUS
from pbd_grasp.vocabulary import TICK_S


class HybridControllerNode(CellNode):
    """Thin wrapper: messages -> ControllerEpisodes (the law's update) -> HandCommand."""

    def __init__(self, **node_options) -> None:
        """node_options: rclpy Node keywords (context, parameter_overrides) for a host process."""
        super().__init__("hybrid_controller", **node_options)
        law = rcl.parameter_override(self, "law")
        self.law = law if isinstance(law, str) else DEFAULT_LAW  # another type: refused by declare
        try:
            schema = schema_for(self.law)
        except LawNotFound as exc:
            raise ParameterError(f"parameter 'law': {exc}") from None
        self.p = declare(self, schema, self._apply)
        self.loop = ControllerEpisodes(self.law, law_values(self.p, self.law), Watchdog.from_dict(self.p))
        self.cmd_pub = self.create_publisher(HandCommand, "hand/effort_command", LOCKSTEP)
        self.cmd_mirror = ViewerMirror(self, HandCommand, "hand/effort_command")
        self.status_pub = self.create_publisher(ControllerStatus, "controller/status", STATUS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", STATUS)
        self.state_subs = (
            self.create_subscription(JointState, "hand/joint_states", self._on_joint_state_bytes, LOCKSTEP,
                                     raw=True),
            self.create_subscription(TactileArray, "hand/tactile", self._on_tactile_bytes, LOCKSTEP, raw=True))
        self.plan_sub = self.create_subscription(GraspPlan, "hand/episode", self._on_plan, LATCHED)
        self.create_subscription(GraspResult, "grasp/result", self._on_result, EVENTS)
        self._status_timer = self.retimer(None, self.p["status_rate_hz"], self._publish_status)
        self.create_timer(min(0.01, self.p["watchdog_s"] / 4), self._check_watchdog)
        self.get_logger().info(f"hybrid_controller ready with law '{self.law}' (waiting for a plan on /hand/episode)")

    def _apply(self, name: str, value) -> None:
        """A dynamic parameter changed: the law's take effect at the next plan, the rate at once."""
        if name == "status_rate_hz":
            self._status_timer = self.retimer(self._status_timer, value, self._publish_status)
        else:
            self.loop.configure(law_values(self.p, self.law), Watchdog.from_dict(self.p))

    # ------------------------------------------------------------------ episode
    def _on_plan(self, plan: GraspPlan) -> None:
        p = self.p
        log_max_ticks = int(p["episode_log_max_s"] / TICK_S) if p["episode_log_dir"] else None
        try:
            text = self.loop.begin(plan.plan_id, plan_from_msg(plan), plan.duration, p["default_force_setpoint_n"],
                                   log_max_ticks)
        except ValueError as exc:
            self.get_logger().error(f"plan '{plan.plan_id[:80]}' refused: {exc}")
            return
        self.get_logger().info(text)

    def _on_result(self, result: GraspResult) -> None:
        if result.plan_id == self.loop.plan_id and self.loop.episode_active:
            self._end_episode()

    def _end_episode(self) -> None:
        """No more states expected: the watchdog rests; the episode log (if any) is written."""
        self.loop.episode_active = False
        self._publish_status()
        saved = self.loop.save_log(self.p["episode_log_dir"])
        if saved is not None:
            (self.get_logger().info if saved[0] else self.get_logger().error)(saved[1])

    # ------------------------------------------------------------------ 1 kHz path
    def _fields(self, data: bytes, layout, msg_type, topic: str, on_message):
        """hand_sim's layout (pbd_grasp.infra.cdr) read directly: its fields; any other layout is decoded by
        rclpy and given to on_message (None returned), bytes that are no msg_type rejected."""
        fields = layout.unpack(data)
        if fields is None:
            msg = decode(data, msg_type)
            if msg is None:
                self.loop.law.reject(f"{topic}: {len(data)} bytes that are no {msg_type.__name__}")
            else:
                on_message(msg)
        return fields

    def _on_joint_state_bytes(self, data: bytes) -> None:
        fields = self._fields(data, self.loop.js_layout, JointState, "/hand/joint_states", self._on_joint_state)
        if fields is not None:
            self._act(self.loop.joint_fields(fields))

    def _on_tactile_bytes(self, data: bytes) -> None:
        fields = self._fields(data, self.loop.tac_layout, TactileArray, "/hand/tactile", self._on_tactile)
        if fields is not None:
            self._act(self.loop.tactile_fields(fields))

    def _on_joint_state(self, msg: JointState) -> None:
        stamp = msg.header.stamp
        self._act(self.loop.joint_state(stamp.sec, stamp.nanosec, msg.name, msg.position))

    def _on_tactile(self, msg: TactileArray) -> None:
        stamp = msg.header.stamp
        self._act(self.loop.tactile(stamp.sec, stamp.nanosec, msg.tick, msg.pad_names, msg.normal_force))

    def _act(self, action: str) -> None:
        if action == lockstep.STEP:  # step the law on the new pair and answer its tick
            self._send(self.loop.step(), self.loop.pairing.tick)
            if self.loop.record():
                self._end_episode()  # hand_sim steps this last command, then evaluates
        elif action == lockstep.REANSWER:  # a re-sent state: its command may have been lost
            self.cmd_pub.publish(self.loop.cmd_bytes)

    def _send(self, data: bytes, tick: int) -> None:
        self.cmd_pub.publish(data)
        self.cmd_mirror.offer(tick, data)

    # ------------------------------------------------------------------ low rate
    def _check_watchdog(self) -> None:
        safe = self.loop.watchdog(time.perf_counter())
        if safe is not None:
            tick = self.loop.pairing.tick + 1
            self._send(self.loop.command_bytes(safe, tick), tick)
            w = self.loop.law.watchdog
            self.get_logger().warning(f"watchdog: no state for {w.watchdog_s} s, safe command "
                                      f"'{w.watchdog_action}' {np.round(safe, 3).tolist()}")

    def _publish_status(self) -> None:
        report = self.loop.report()
        status = controller_status_msg(report)
        self.status_pub.publish(status)
        warn, message, values = self.loop.diagnostics(report)
        self.diag_pub.publish(diagnostics_msg("hybrid_controller", warn, message, values, status.header))
        for warning, text in self.loop.transitions(report):
            (self.get_logger().warning if warning else self.get_logger().info)(text)


def _fast_lane_spin(node: HybridControllerNode, executor):
    """During an episode the 1 kHz states through the fast lane, the rest at its slow period. Idle:
    states and the plan are taken first (states that come before their plan are answered; behind
    them in the executor's queue the plan waited 0.7 s under load), then one executor round for
    results, timers and services. SingleThreaded: the EventsExecutor of rclpy 7.1.6 left ticks
    unanswered for seconds here."""
    enable_realtime(node, node.p["rt_priority"], node.p["lock_memory"])
    lane = FastLane(node.state_subs, executor, spin_s=node.p["spin_s"], logger=node.get_logger())
    idle_lane = FastLane((*node.state_subs, node.plan_sub), executor, spin_s=0.0)

    def spin() -> None:
        if node.loop.episode_active:
            lane.spin_once(SLOW_PERIOD_S)
        else:
            lane.spin_s = node.p["spin_s"]
            if not idle_lane.drain():
                executor.spin_once(timeout_sec=0.05)

    return spin


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(HybridControllerNode, "hybrid_controller", args, _fast_lane_spin)
