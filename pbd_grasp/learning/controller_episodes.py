"""hybrid_controller's logic without rclpy: the node's control law by name (pbd_grasp.control, run by
its LawRunner), a plan becomes the law's set-points, each complete state pair
(pbd_grasp.lane.lockstep.StatePairing) one step of the law and one command for its tick (CDR bytes of
pbd_grasp.infra.cdr), the watchdog's safe command, the episode log, the status. New parameter values
of the law take effect at the next plan; a law that breaks answers zero torques for the rest of its
episode, and its failure ('law NAME ... at tick K') is in the report.

`ControllerEpisodes` reads hand_sim's state layouts directly (`joint_fields`, `tactile_fields`) and
any other sender's messages by their fields (`joint_state`, `tactile`); each returns the pairing's
action (lockstep.STEP: call `step`, publish its bytes, then `record`; lockstep.REANSWER: publish
`cmd_bytes` again). Bad inputs are counted by the runner (LawRunner.reject) with the reason.
"""
from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pbd_grasp.control import Watchdog
from pbd_grasp.infra import cdr
from pbd_grasp.lane import lockstep
from pbd_grasp.lane.lockstep import StatePairing
from pbd_grasp.learning.execution import EpisodeLog, controller_setup, make_controller
from pbd_grasp.planning.mapping import PlannedGrasp
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import (
    ACTUATED_JOINTS,
    FAILED,
    HAND_DOF_NAMES,
    JOINT_NAMES,
    NS_PER_S,
    PAD_NAMES,
    S_PER_NS,
    SETTLED,
    TICK_S,
    WATCHDOG,
)

TIMING_WINDOW = 2048  # update-time samples kept for p50/p99
_PAD_NAMES = list(PAD_NAMES)


@dataclass
class ControllerReport:
    """The controller's status at one moment (the fields of /controller/status and /diagnostics):
    stamp_ns the simulated time of the last state the law saw [ns]; forces [N]; update times [s]."""

    stamp_ns: int
    plan_id: str
    phase: str
    error: list
    effort: list
    grasp_force_n: float
    force_setpoint_n: float
    settled: bool
    failed: bool
    ticks: int
    rejected_inputs: int
    watchdog_trips: int
    update_p50_s: float
    update_p99_s: float
    failure: str
    last_rejection: str
    saturated_ticks: int
    law: str


class ControllerEpisodes:
    """The law, the state pairing and the bookkeeping of hybrid_controller's episodes."""

    def __init__(self, law: str, values: Mapping[str, Any], watchdog: Watchdog) -> None:
        """law: its name (pbd_grasp.control.registry; LawNotFound when not installed); values: its
        parameters by name; watchdog: the safe command's settings."""
        self.law = make_controller(law, values, watchdog)
        self._pending: tuple | None = None
        self.pairing = StatePairing()
        self.plan_id = ""
        self.episode_active = False
        self._log: EpisodeLog | None = None
        self._log_rows = 0
        self._q = np.zeros(4)
        self._tactile = np.zeros(3)
        self._time_s = 0.0
        self._cmd = np.zeros(4)
        self._js_names: list[str] = []
        self._js_index = [0, 0, 0, 0]
        self._update_s = np.zeros(TIMING_WINDOW)
        self._n_updates = 0
        self._reported_phase = ""
        self._reported_rejections = 0
        self._commands = cdr.CommandCodec(HAND_DOF_NAMES)
        self._cmd_layout = self._commands.template("")
        self.cmd_bytes = b""  # the last command sent (re-sent to a repeated state)
        self.js_layout = cdr.joint_state(JOINT_NAMES)
        self._js_of_layout = [JOINT_NAMES.index(j) for j in ACTUATED_JOINTS]
        self.tac_layout = cdr.tactile(PAD_NAMES)

    # ------------------------------------------------------------------ episode
    def begin(self, plan_id: str, plan: PlannedGrasp, duration_s: float, default_force_n: float,
              log_max_ticks: int | None) -> str:
        """Reset the law to a plan (duration_s the message's: 0 = no last tick) and keep a log of at
        most log_max_ticks ticks (None: no log); returns the line to log. ValueError: the plan's gains
        or set-point are bad (nothing changed)."""
        setpoints = controller_setup(plan, default_force_n)
        if self._pending is not None:
            values, self.law.watchdog = self._pending
            self.law.configure(values)
            self._pending = None
        self.law.reset(setpoints)
        self.plan_id = plan_id
        self._cmd_layout = self._commands.template(plan_id)
        self.episode_active = True
        n_ticks = int(round(duration_s / TICK_S)) if duration_s > 0 else 0
        self.pairing.reset(n_ticks)
        if log_max_ticks is not None:
            self._log = EpisodeLog.empty(min(n_ticks or log_max_ticks, log_max_ticks))
            self._log_rows = 0
        self._n_updates = 0
        self._reported_rejections = 0
        gains = f"the plan's gains {list(setpoints.gains)}" if any(setpoints.gains) else "its configured gains"
        return (f"episode '{plan_id}': {plan.scheme.barrett_grasp} on {plan.object_name}, law '{self.law.name}' "
                f"with {gains}, force set-point {setpoints.force_n:.2f} N")

    def configure(self, values: Mapping[str, Any], watchdog: Watchdog) -> None:
        """New values of the law's parameters and the watchdog's: they take effect at the next plan."""
        self._pending = (dict(values), watchdog)

    def save_log(self, folder: str) -> tuple[bool, str] | None:
        """Write the episode log (if one was kept) to folder/<plan_id>.npz: (written, the line to log)."""
        if self._log is None:
            return None
        log, self._log = self._log, None
        log.truncate(self._log_rows)
        log.contact_time_s = self.law.contact_time_s
        path = Path(folder) / f"{limits.file_stem(self.plan_id, 'episode')}.npz"
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            log.save(path)
        except OSError as exc:
            return False, f"cannot write the episode log {path}: {exc}"
        return True, f"episode log: {path} ({self._log_rows} ticks)"

    # ------------------------------------------------------------------ 1 kHz path
    def joint_fields(self, fields) -> str:
        """A joint state in hand_sim's layout (js_layout.unpack)."""
        (sec, nanosec), pos = fields
        idx = self._js_of_layout
        return self.joints(sec, nanosec, (pos[idx[0]], pos[idx[1]], pos[idx[2]], pos[idx[3]]))

    def tactile_fields(self, fields) -> str:
        """A tactile array in hand_sim's layout (tac_layout.unpack)."""
        (sec, nanosec), (tick,), force = fields
        return self.tactile_half(sec, nanosec, tick, force)

    def joint_state(self, sec: int, nanosec: int, names, positions) -> str:
        """A sensor_msgs/JointState's stamp, names and positions [rad] (any joint order)."""
        if names != self._js_names and not self._index_joints(names):
            return lockstep.REJECT
        if len(positions) != len(names):
            self.law.reject("/hand/joint_states: position and name differ in length")
            return lockstep.REJECT
        idx = self._js_index
        return self.joints(sec, nanosec, (positions[idx[0]], positions[idx[1]], positions[idx[2]],
                                          positions[idx[3]]))

    def _index_joints(self, names) -> bool:
        try:
            self._js_index = [list(names).index(j) for j in ACTUATED_JOINTS]
        except ValueError:
            self.law.reject(f"/hand/joint_states lacks one of {ACTUATED_JOINTS}")
            return False
        self._js_names = list(names)
        return True

    def joints(self, sec: int, nanosec: int, q) -> str:
        """A joint-state half stamped sec s + nanosec ns: q = (spread, f1, f2, f3) [rad]."""
        if nanosec >= NS_PER_S:  # malformed: it would read as another tick
            self.law.reject(f"/hand/joint_states: {limits.stamp_parts(sec, nanosec)}")
            return lockstep.REJECT
        return self.pairing.joints(sec * NS_PER_S + nanosec, q)

    def tactile(self, sec: int, nanosec: int, tick: int, pad_names, forces) -> str:
        """A pbd_grasp_msgs/TactileArray's stamp, tick, pad names and 3 normal forces [N]."""
        if len(forces) != 3:
            self.law.reject(f"/hand/tactile: expected 3 pad forces, got {len(forces)}")
            return lockstep.REJECT
        if pad_names != _PAD_NAMES and pad_names:  # named: in PAD_NAMES order; unnamed: by position
            self.law.reject(f"/hand/tactile: pad_names {list(pad_names)[:4]} are not {_PAD_NAMES}")
            return lockstep.REJECT
        return self.tactile_half(sec, nanosec, tick, (forces[0], forces[1], forces[2]))

    def tactile_half(self, sec: int, nanosec: int, tick: int, forces) -> str:
        """A tactile half stamped sec s + nanosec ns, of tick `tick`: the 3 pad forces [N]."""
        if nanosec >= NS_PER_S:
            self.law.reject(f"/hand/tactile: {limits.stamp_parts(sec, nanosec)}")
            return lockstep.REJECT
        return self.pairing.tactile_half(sec * NS_PER_S + nanosec, tick, forces)

    def step(self) -> bytes:
        """A new pair is complete: step the law on it; the command's bytes for its tick."""
        pairing = self.pairing
        self._q[:] = pairing.q
        self._tactile[:] = pairing.tactile
        self._time_s = pairing.stamp_ns * S_PER_NS
        start = time.perf_counter()
        self._cmd = self.law.update(self._q, self._tactile, self._time_s, start, pairing.tick)
        self._update_s[self._n_updates % TIMING_WINDOW] = time.perf_counter() - start
        self._n_updates += 1
        return self.command_bytes(self._cmd, pairing.tick)

    def record(self) -> bool:
        """After the step's command went out: its log row; True when it answered the episode's last
        tick (hand_sim steps it, then evaluates): end the episode."""
        tick, pairing = self.pairing.tick, self.pairing
        if self._log is not None and tick < len(self._log.time_s):
            self._log.record(tick, self._time_s, self._q, self._tactile, self.law, self._cmd)
            self._log_rows = max(self._log_rows, tick + 1)
        return bool(self.episode_active and pairing.n_ticks and tick >= pairing.n_ticks - 1)

    def command_bytes(self, cmd: np.ndarray, tick: int) -> bytes:
        """HandCommand of the episode's plan for `tick`: efforts cmd (4,) [N m], stamp = the last pair's."""
        self.cmd_bytes = self._cmd_layout.pack(divmod(max(self.pairing.done_ns, 0), NS_PER_S), (tick,), cmd)
        return self.cmd_bytes

    # ------------------------------------------------------------------ low rate
    def watchdog(self, now_s: float) -> np.ndarray | None:
        """The safe command (4,) [N m] when the watchdog trips at wall time now_s [s] (once a trip)."""
        if not self.episode_active:
            return None
        tripped = not self.law.watchdog_active
        safe = self.law.check_watchdog(now_s)
        return safe if safe is not None and tripped else None

    def report(self) -> ControllerReport:
        law = self.law
        n = min(self._n_updates, TIMING_WINDOW)
        p50, p99 = (float(v) for v in np.percentile(self._update_s[:n], [50, 99])) if n else (0.0, 0.0)
        error = (law.error + [0.0] * 4)[:4]  # /controller/status has 4 (a law may have another count)
        return ControllerReport(max(self.pairing.done_ns, 0), self.plan_id, law.phase, error,
                                law.command.tolist(), float(law.grasp_force_n), float(law.force_setpoint_n),
                                law.settled, law.failed, law.ticks, law.rejected_inputs + self.pairing.rejected,
                                law.watchdog_trips, p50, p99, law.failure,
                                self.pairing.last_rejection or law.last_rejection, law.saturated_ticks, law.name)

    @staticmethod
    def diagnostics(r: ControllerReport) -> tuple[bool, str, list[tuple[str, object]]]:
        """(warn, message, key-value pairs) of hybrid_controller's /diagnostics."""
        warn = bool(r.failed or r.phase == WATCHDOG or r.rejected_inputs)
        return warn, r.phase + (f": {r.failure}" if r.failed else ""), [
            ("plan_id", r.plan_id), ("law", r.law), ("failure", r.failure),
            ("grasp_force_n", round(r.grasp_force_n, 4)),
            ("force_setpoint_n", round(r.force_setpoint_n, 4)), ("ticks", r.ticks),
            ("rejected_inputs", r.rejected_inputs), ("last_rejection", r.last_rejection),
            ("watchdog_trips", r.watchdog_trips), ("saturated_ticks", r.saturated_ticks),
            ("update_p50_s", f"{r.update_p50_s:.2e}"), ("update_p99_s", f"{r.update_p99_s:.2e}")]

    def transitions(self, r: ControllerReport) -> list[tuple[bool, str]]:
        """What changed since the last report, to be logged: (warning, text) pairs (an episode settled or
        failed; inputs rejected since)."""
        out = []
        if r.phase != self._reported_phase:
            if r.phase in (SETTLED, FAILED):
                detail = r.failure if r.failed else f"{r.grasp_force_n:.2f} N"
                out.append((False, f"episode '{r.plan_id}' {r.phase}: {detail}"))
            self._reported_phase = r.phase
        if r.rejected_inputs > self._reported_rejections:
            out.append((True, f"{r.rejected_inputs - self._reported_rejections} input(s) rejected: "
                              f"{r.last_rejection}"))
            self._reported_rejections = r.rejected_inputs
        return out
