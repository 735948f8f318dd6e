"""Node `hybrid_controller`: the hybrid force/position law (pbd_grasp.control) at 1 kHz in lockstep.

Subscribes /hand/joint_states + /hand/tactile (one pair per simulated 1 ms tick, paired by stamp with
pbd_grasp.lane.lockstep.StatePairing), answers each pair with /hand/effort_command for that tick; resets to
each plan on /hand/episode; publishes /controller/status and /diagnostics at status_rate_hz; a
wall-clock watchdog sends the safe command when states stop arriving during an episode. Nothing is
logged per tick; per tick the node converts the two messages, steps the law and fills one reused
HandCommand. During an episode the two state topics are served by a FastLane
(pbd_grasp.ros.lockstep_io), the rest (plans, results, timers) by the executor.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from pbd_grasp_msgs.msg import ControllerStatus, GraspPlan, GraspResult, HandCommand, TactileArray
from sensor_msgs.msg import JointState

from pbd_grasp.control import ControllerParams, HybridController
from pbd_grasp.infra import cdr
from pbd_grasp.lane import lockstep
from pbd_grasp.lane.lockstep import SLOW_PERIOD_S, StatePairing
from pbd_grasp.learning.execution import EpisodeLog, controller_setup
from pbd_grasp.nodes.cell_node import CellNode, enable_realtime, run_node
from pbd_grasp.parameters.hybrid_controller import SCHEMA
from pbd_grasp.robot import limits
from pbd_grasp.ros.lockstep_io import FastLane, ViewerMirror, decode
from pbd_grasp.ros.messages import plan_from_msg
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import EVENTS, LATCHED, LOCKSTEP, STATUS
from pbd_grasp.vocabulary import (
    ACTUATED_JOINTS,
    FAILED,
    HAND_DOF_NAMES,
    JOINT_NAMES,
    NS_PER_S,
    PAD_NAMES,
    SETTLED,
    TICK_S,
    WATCHDOG,
    set_stamp,
)

TIMING_WINDOW = 2048  # update-time samples kept for p50/p99
_PAD_NAMES = list(PAD_NAMES)


class HybridControllerNode(CellNode):
    """Thin wrapper: messages -> arrays -> HybridController.update -> HandCommand."""

    def __init__(self) -> None:
        super().__init__("hybrid_controller")
        self.p = declare(self, SCHEMA, self._apply)
        self.params = ControllerParams.from_dict(self.p)
        self.law = HybridController(self.params)
        self.pairing = StatePairing()
        self.plan_id = ""
        self.episode_active = False
        self._log: EpisodeLog | None = None
        self._log_rows = 0
        self._q = np.zeros(4)
        self._tactile = np.zeros(3)
        self._js_names: list[str] = []
        self._js_index = [0, 0, 0, 0]
        self._update_s = np.zeros(TIMING_WINDOW)
        self._n_updates = 0
        self._reported_phase = ""
        self._reported_rejections = 0

        self._commands = cdr.CommandCodec(HAND_DOF_NAMES)
        self._cmd_layout = self._commands.template("")
        self._cmd_bytes = b""  # the last command sent (re-sent to a repeated state)
        self._js_layout = cdr.joint_state(JOINT_NAMES)
        self._js_of_layout = [JOINT_NAMES.index(j) for j in ACTUATED_JOINTS]
        self._tac_layout = cdr.tactile(PAD_NAMES)
        self.cmd_pub = self.create_publisher(HandCommand, "/hand/effort_command", LOCKSTEP)
        self.cmd_mirror = ViewerMirror(self, HandCommand, "/hand/effort_command")
        self.status_pub = self.create_publisher(ControllerStatus, "/controller/status", STATUS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", STATUS)
        self.state_subs = (
            self.create_subscription(JointState, "/hand/joint_states", self._on_joint_state_bytes, LOCKSTEP,
                                     raw=True),
            self.create_subscription(TactileArray, "/hand/tactile", self._on_tactile_bytes, LOCKSTEP, raw=True))
        self.plan_sub = self.create_subscription(GraspPlan, "/hand/episode", self._on_plan, LATCHED)
        self.create_subscription(GraspResult, "/grasp/result", self._on_result, EVENTS)
        self._status_timer = self.create_timer(1.0 / self.p["status_rate_hz"], self._publish_status)
        self.create_timer(min(0.01, self.params.watchdog_s / 4), self._check_watchdog)
        self.get_logger().info("hybrid_controller ready (waiting for a plan on /hand/episode)")

    def _apply(self, name: str, value) -> None:
        """A dynamic parameter changed: the law's take effect at the next plan, the rate at once."""
        if name == "status_rate_hz":
            self.destroy_timer(self._status_timer)
            self._status_timer = self.create_timer(1.0 / value, self._publish_status)
        else:
            self.params = ControllerParams.from_dict(self.p)

    # ------------------------------------------------------------------ episode
    def _on_plan(self, plan: GraspPlan) -> None:
        try:
            params, setpoints = controller_setup(plan_from_msg(plan), self.params, self.p["default_force_setpoint_n"])
        except ValueError as exc:
            self.get_logger().error(f"plan '{plan.plan_id}' refused: {exc}")
            return
        self.law.configure(params)
        self.law.reset(setpoints)
        self.plan_id = plan.plan_id
        self._cmd_layout = self._commands.template(plan.plan_id)
        self.episode_active = True
        n_ticks = int(round(plan.duration / TICK_S)) if plan.duration > 0 else 0
        self.pairing.reset(n_ticks)
        if self.p["episode_log_dir"]:
            log_max = int(self.p["episode_log_max_s"] / TICK_S)
            self._log = EpisodeLog.empty(min(n_ticks or log_max, log_max))
            self._log_rows = 0
        self._n_updates = 0
        self._reported_rejections = 0
        self.get_logger().info(
            f"episode '{plan.plan_id}': {plan.barrett_grasp} on {plan.object_name}, "
            f"force set-point {setpoints.force_n:.2f} N, gains {params.gains.tolist()}")

    def _on_result(self, result: GraspResult) -> None:
        if result.plan_id == self.plan_id and self.episode_active:
            self._end_episode()

    def _end_episode(self) -> None:
        """No more states expected: the watchdog rests; the episode log (if any) is written."""
        self.episode_active = False
        self._publish_status()
        if self._log is not None:
            self._log.truncate(self._log_rows)
            self._log.contact_time_s = self.law.contact_time_s
            path = Path(self.p["episode_log_dir"]) / f"{limits.file_stem(self.plan_id, 'episode')}.npz"
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                self._log.save(path)
                self.get_logger().info(f"episode log: {path} ({self._log_rows} ticks)")
            except OSError as exc:
                self.get_logger().error(f"cannot write the episode log {path}: {exc}")
            self._log = None

    # ------------------------------------------------------------------ 1 kHz path
    def _fields(self, data: bytes, layout, msg_type, topic: str, on_message):
        """hand_sim's layout (pbd_grasp.infra.cdr) read directly: its fields; any other layout is decoded by
        rclpy and given to on_message (None returned), bytes that are no msg_type rejected."""
        fields = layout.unpack(data)
        if fields is None:
            msg = decode(data, msg_type)
            if msg is None:
                self.law.reject(f"{topic}: {len(data)} bytes that are no {msg_type.__name__}")
            else:
                on_message(msg)
        return fields

    def _on_joint_state_bytes(self, data: bytes) -> None:
        fields = self._fields(data, self._js_layout, JointState, "/hand/joint_states", self._on_joint_state)
        if fields is not None:
            (sec, nanosec), pos = fields
            idx = self._js_of_layout
            self._joints(sec, nanosec, (pos[idx[0]], pos[idx[1]], pos[idx[2]], pos[idx[3]]))

    def _on_tactile_bytes(self, data: bytes) -> None:
        fields = self._fields(data, self._tac_layout, TactileArray, "/hand/tactile", self._on_tactile)
        if fields is not None:
            (sec, nanosec), (tick,), force = fields
            self._tactile_half(sec, nanosec, tick, force)

    def _on_joint_state(self, msg: JointState) -> None:
        names = msg.name
        if names != self._js_names and not self._index_joints(names):
            return
        pos = msg.position
        if len(pos) != len(names):
            self.law.reject("/hand/joint_states: position and name differ in length")
            return
        idx = self._js_index
        self._joints(msg.header.stamp.sec, msg.header.stamp.nanosec,
                     (pos[idx[0]], pos[idx[1]], pos[idx[2]], pos[idx[3]]))

    def _joints(self, sec: int, nanosec: int, q) -> None:
        """A joint-state half stamped sec s + nanosec ns: q = (spread, f1, f2, f3) [rad]."""
        if nanosec >= NS_PER_S:  # malformed: it would read as another tick
            self.law.reject(f"/hand/joint_states: {limits.stamp_parts(sec, nanosec)}")
            return
        self._act(self.pairing.joints(sec * NS_PER_S + nanosec, q))

    def _index_joints(self, names) -> bool:
        try:
            self._js_index = [list(names).index(j) for j in ACTUATED_JOINTS]
        except ValueError:
            self.law.reject(f"/hand/joint_states lacks one of {ACTUATED_JOINTS}")
            return False
        self._js_names = list(names)
        return True

    def _on_tactile(self, msg: TactileArray) -> None:
        force = msg.normal_force
        if len(force) != 3:
            self.law.reject(f"/hand/tactile: expected 3 pad forces, got {len(force)}")
            return
        pads = msg.pad_names
        if pads != _PAD_NAMES and pads:  # named: in PAD_NAMES order; unnamed: by position
            self.law.reject(f"/hand/tactile: pad_names {list(pads)[:4]} are not {_PAD_NAMES}")
            return
        self._tactile_half(msg.header.stamp.sec, msg.header.stamp.nanosec, msg.tick, (force[0], force[1], force[2]))

    def _tactile_half(self, sec: int, nanosec: int, tick: int, forces) -> None:
        """A tactile half stamped sec s + nanosec ns, of tick `tick`: the 3 pad forces [N]."""
        if nanosec >= NS_PER_S:
            self.law.reject(f"/hand/tactile: {limits.stamp_parts(sec, nanosec)}")
            return
        self._act(self.pairing.tactile_half(sec * NS_PER_S + nanosec, tick, forces))

    def _act(self, action: str) -> None:
        if action == lockstep.STEP:
            self._step()
        elif action == lockstep.REANSWER:  # a re-sent state: its command may have been lost
            self.cmd_pub.publish(self._cmd_bytes)

    def _step(self) -> None:
        """A new pair is complete: step the law on it and answer its tick."""
        pairing = self.pairing
        self._q[:] = pairing.q
        self._tactile[:] = pairing.tactile
        tick = pairing.tick
        time_s = pairing.stamp_ns * 1e-9
        start = time.perf_counter()
        cmd = self.law.update(self._q, self._tactile, time_s, start)
        self._update_s[self._n_updates % TIMING_WINDOW] = time.perf_counter() - start
        self._n_updates += 1
        self._publish_command(cmd, tick)
        if self._log is not None and tick < len(self._log.time_s):
            self._log.record(tick, time_s, self._q, self._tactile, self.law, cmd)
            self._log_rows = max(self._log_rows, tick + 1)
        if self.episode_active and pairing.n_ticks and tick >= pairing.n_ticks - 1:
            self._end_episode()  # hand_sim steps this last command, then evaluates

    def _publish_command(self, cmd: np.ndarray, tick: int) -> None:
        """HandCommand of the episode's plan for `tick`: efforts cmd (4,) [N m], stamp = the last pair's."""
        self._cmd_bytes = self._cmd_layout.pack(divmod(max(self.pairing.done_ns, 0), NS_PER_S), (tick,), cmd)
        self.cmd_pub.publish(self._cmd_bytes)
        self.cmd_mirror.offer(tick, self._cmd_bytes)

    # ------------------------------------------------------------------ low rate
    def _check_watchdog(self) -> None:
        if not self.episode_active:
            return
        tripped = not self.law.watchdog_active
        safe = self.law.check_watchdog(time.perf_counter())
        if safe is not None and tripped:
            self._publish_command(safe, self.pairing.tick + 1)
            self.get_logger().warning(
                f"watchdog: no state for {self.params.watchdog_s} s, safe command "
                f"'{self.params.watchdog_action}' {np.round(safe, 3).tolist()}")

    def _publish_status(self) -> None:
        law = self.law
        status = ControllerStatus()
        # stamp = simulated time of the last state the law saw (the controller runs on sim time)
        set_stamp(status.header.stamp, max(self.pairing.done_ns, 0))
        status.plan_id = self.plan_id
        status.phase = law.phase
        status.error = law.error.tolist()
        status.effort = law.command.tolist()
        status.grasp_force = law.grasp_force_n
        status.force_setpoint = law.force_setpoint_n
        status.settled = law.settled
        status.failed = law.failed
        status.ticks = law.ticks
        status.rejected_inputs = law.rejected_inputs + self.pairing.rejected
        status.watchdog_trips = law.watchdog_trips
        n = min(self._n_updates, TIMING_WINDOW)
        if n:
            p50, p99 = np.percentile(self._update_s[:n], [50, 99])
            status.update_p50, status.update_p99 = float(p50), float(p99)
        self.status_pub.publish(status)
        self._publish_diagnostics(status)
        self._log_transitions(status)

    def _last_rejection(self) -> str:
        return self.pairing.last_rejection or self.law.last_rejection

    def _publish_diagnostics(self, status: ControllerStatus) -> None:
        diag = DiagnosticStatus(name="hybrid_controller", hardware_id="barrett_hand_sim")
        warn = status.failed or status.phase == WATCHDOG or status.rejected_inputs
        diag.level = DiagnosticStatus.WARN if warn else DiagnosticStatus.OK
        diag.message = status.phase + (f": {self.law.failure}" if status.failed else "")
        diag.values = [
            KeyValue(key=k, value=str(v))
            for k, v in (
                ("plan_id", status.plan_id), ("grasp_force_n", round(status.grasp_force, 4)),
                ("force_setpoint_n", round(status.force_setpoint, 4)), ("ticks", status.ticks),
                ("rejected_inputs", status.rejected_inputs), ("last_rejection", self._last_rejection()),
                ("watchdog_trips", status.watchdog_trips), ("saturated_ticks", self.law.saturated_ticks),
                ("update_p50_s", f"{status.update_p50:.2e}"), ("update_p99_s", f"{status.update_p99:.2e}"),
            )
        ]
        self.diag_pub.publish(DiagnosticArray(header=status.header, status=[diag]))

    def _log_transitions(self, status: ControllerStatus) -> None:
        if status.phase != self._reported_phase:
            if status.phase in (SETTLED, FAILED):
                detail = self.law.failure if status.failed else f"{status.grasp_force:.2f} N"
                self.get_logger().info(f"episode '{self.plan_id}' {status.phase}: {detail}")
            self._reported_phase = status.phase
        if status.rejected_inputs > self._reported_rejections:
            self.get_logger().warning(f"{status.rejected_inputs - self._reported_rejections} input(s) rejected: "
                                      f"{self._last_rejection()}")
            self._reported_rejections = status.rejected_inputs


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
        if node.episode_active:
            lane.spin_once(SLOW_PERIOD_S)
        else:
            lane.spin_s = node.p["spin_s"]
            if not idle_lane.drain():
                executor.spin_once(timeout_sec=0.05)

    return spin


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(HybridControllerNode, "hybrid_controller", args, _fast_lane_spin)
