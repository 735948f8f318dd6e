"""hand_sim's logic without rclpy: the scene requests, one grasp episode at a time under the lockstep
protocol (pbd_grasp.lane.lockstep.Pacer), the effort commands checked, the result of each episode.

`SimEpisodes` owns the HandSimulator, the scene it was last given and the Pacer; the node converts
messages and hands over the I/O as callables: `send_state(state)` publishes a HandState (then the
pacer is told it went out), `resend()` re-sends the last one, `rejected(count, reason)` reports a dropped
command, `stepped()` runs after every step that did not end the episode by divergence (markers),
`finished(result)` publishes an EpisodeResult, `snapshot(plan_id)` saves an image of an evaluated
grasp before its result is built.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pbd_grasp.lane import lockstep
from pbd_grasp.lane.lockstep import Pacer, PacerSettings
from pbd_grasp.learning.execution import approach_object
from pbd_grasp.planning.mapping import PlannedGrasp
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import (
    CANCELED,
    CONTROLLER_LOST,
    FAILED,
    HAND_DOF_NAMES,
    IDLE,
    PLACED,
    TICK_S,
    GraspOutcome,
    HandState,
    ObjectPlacement,
)


def command_order(names) -> tuple[int, ...] | None:
    """Indices that put a HandCommand's efforts in HAND_DOF_NAMES order: () for the standard order or
    no names (by position), a permutation for the same names in another order, None otherwise."""
    names = tuple(names)
    if not names or names == HAND_DOF_NAMES:
        return ()
    if sorted(names) != sorted(HAND_DOF_NAMES):
        return None
    return tuple(names.index(n) for n in HAND_DOF_NAMES)


def save_snapshot(sim, folder: str, plan_id: str) -> None:
    """Write the simulator's side view of the grasp (HandSimulator.snapshot) to folder/<plan_id>.png."""
    sim.snapshot_png(Path(folder) / f"{limits.file_stem(plan_id, 'grasp')}.png")


@dataclass
class EpisodeResult:
    """The end of one episode: evaluation None when it ended before (discarded approach, timeout,
    abort); state the simulator's state at the end; wall_time_s since the episode was accepted [s]."""

    plan_id: str
    plan: PlannedGrasp
    outcome: str
    message: str
    evaluation: GraspOutcome | None
    state: HandState
    wall_time_s: float
    timeouts: int


class SimEpisodes:
    """The scene and the episodes of one HandSimulator (see the module docstring for the callables)."""

    def __init__(self, sim, objects: list[ObjectPlacement], settings: PacerSettings, *,
                 send_state: Callable[[HandState], None], resend: Callable[[], None],
                 rejected: Callable[[int, str], None], stepped: Callable[[], None],
                 finished: Callable[[EpisodeResult], None], snapshot: Callable[[str], None]) -> None:
        self.sim = sim
        self.objects = objects
        self.pacer = Pacer(settings)
        self.plan_id: str | None = None  # the running episode's, None while idle
        self.plan: PlannedGrasp | None = None
        self.rejected = 0  # commands dropped since start (bad efforts or joint names)
        self.last_rejection = ""
        self._torque = np.zeros(4)
        self._wall = 0.0  # time.perf_counter() when the episode was accepted [s]
        self._phase = ""  # the controller's last reported phase of this episode
        self.answer = ""  # the running episode's first answer (a re-sent request gets it again)
        self._send_state, self._resend, self._rejected = send_state, resend, rejected
        self._stepped, self._finished, self._snapshot = stepped, finished, snapshot

    @property
    def running(self) -> bool:
        return self.plan_id is not None

    # ------------------------------------------------------------------ scene
    def reset_scene(self, objects: list[ObjectPlacement], variant: str, target: str | None) -> str:
        """Rebuild the scene (a running episode ends as failed); ValueError naming what is wrong."""
        self.sim.validate(objects, variant, target)
        self.abort("scene reset")
        self.sim.reset(objects, variant, target)
        self.objects = objects
        return f"scene {self.sim.names}, target {self.sim.target}"

    def move_object(self, name: str, pose) -> None:
        """Move one object of the scene; ValueError naming what is wrong (refused while an episode runs: the
        grasp would be evaluated on a scene it was not planned for, and nothing would say so)."""
        if self.running:
            raise ValueError(f"episode '{self.plan_id}' is running: the scene changes after it (ResetScene ends it)")
        moved = [ObjectPlacement(o.name, pose if o.name == name else o.pose) for o in self.objects]
        if name not in self.sim.names:
            raise ValueError(f"object {name!r} is not in the scene {list(self.sim.names)}")
        self.sim.validate(moved, self.sim.variant, self.sim.target)
        self.sim.move_object(name, pose)
        self.objects = moved

    def place_hand(self, approach, preshape, believed) -> tuple[bool, str, str]:
        """Place the hand while idle: (placed, outcome, message); ValueError naming what is wrong."""
        if self.running:
            raise ValueError(f"episode '{self.plan_id}' is running")
        outcome = self.sim.place_hand(approach, preshape, believed)
        placed = outcome == PLACED
        return placed, outcome, "placed just before contact" if placed else self.sim.placement_message

    # ------------------------------------------------------------------ episode
    def check_idle(self) -> None:
        if self.running:
            raise ValueError(f"episode '{self.plan_id}' is still running")

    def first_answer(self, plan_id: str) -> str | None:
        """The answer given to `plan_id` when it is the running episode's: a request re-sent by a client
        whose answer was late or lost is answered as the first one was (accepted), never refused as busy
        while its own grasp runs. None for any other plan (it is checked as a new request)."""
        return self.answer if self.running and plan_id == self.plan_id else None

    def prepare(self, plan_id: str, plan: PlannedGrasp, variant: str) -> str:
        """Reset the scene for `plan` and place the hand on its approach; the episode runs from here.
        Returns PLACED or the discard outcome; ValueError (no episode started; the scene rebuilt at most)
        on a bad scene or plan, or a start beyond the arm's reach."""
        self.check_idle()
        self.sim.validate(self.objects, variant, plan.object_name)
        self.sim.reset(self.objects, variant, plan.object_name)
        reach_m = self.sim.params.reach_m
        distance_m = self.sim.arm_distance_m(plan.approach, plan.object_pose)
        if distance_m > reach_m:  # a start pose outside the arm's workspace: refused, not discarded
            raise ValueError(f"plan '{plan_id}': the arm would need to reach {distance_m:.3f} m from its shoulder "
                             f"to start the approach, beyond its reach of {reach_m} m")
        placed = approach_object(self.sim, plan)
        self.plan_id, self.plan = plan_id, plan
        self._wall = time.perf_counter()
        self._phase = ""
        return placed

    def phase_changed(self, plan_id: str, phase: str) -> bool:
        """The controller reported `phase` for plan_id: True when it is a new phase of this episode."""
        if self.running and plan_id == self.plan_id and phase != self._phase:
            self._phase = phase
            return True
        return False

    def begin(self, settings: PacerSettings) -> int:
        """Start the lockstep protocol of the prepared episode (PLACED); returns its ticks. The node
        then sends the first state with `send_current`."""
        self.pacer.settings = settings
        self._torque[:] = 0.0
        self.pacer.begin(int(round(self.plan.scheme.duration_s / TICK_S)))
        return self.pacer.n_ticks

    def send_current(self) -> None:
        self._send(self.sim.state())

    def _send(self, state: HandState) -> None:
        self._send_state(state)
        self.pacer.sent()

    def reject(self, reason: str) -> None:
        self.rejected += 1
        self.last_rejection = reason
        self._rejected(self.rejected, reason)

    def command(self, plan_id: str, tick: int, joint_names, effort) -> None:
        """An effort command (4,) [N m] for `tick`: checked, then stepped on (or dropped: the last good one
        is held)."""
        if plan_id != self.plan_id or not self.running:
            self.pacer.foreign_command()
            return
        if not self.pacer.command(tick):
            return
        order = command_order(joint_names)
        why = limits.efforts(effort) if order is not None else f"joint_names {list(joint_names)} are not " \
                                                               f"{list(HAND_DOF_NAMES)}"
        if why:
            self.reject(why)
        elif order:
            self._torque[:] = [effort[i] for i in order]
        else:
            self._torque[:] = effort
        self._advance()

    def _advance(self) -> None:
        """Step with the current torque; then publish the next state, hold it (real time) or finish."""
        state = self.sim.step(self._torque)
        if self.sim.diverged:
            self.finish(None, "")
            return
        action = self.pacer.stepped()
        if action == lockstep.FINISHED:
            self.finish(None, "")
        elif action == lockstep.PUBLISH:
            self._send(state)
        self._stepped()  # after the state went out (or while it is held): overlaps the controller

    def poll(self) -> None:
        """The time-driven part of the loop, run after every wake-up (pbd_grasp.lane.lockstep.Pacer.poll)."""
        action = self.pacer.poll()
        if action == lockstep.NOTHING:
            return
        if action == lockstep.PUBLISH:
            self.send_current()
        elif action == lockstep.RESEND:
            self._resend()  # the state or its command was lost (or not yet subscribed)
        elif action == lockstep.TIMEOUT:
            self._advance()  # on the last command
        elif action == lockstep.LOST:
            self.finish(CONTROLLER_LOST, f"controller lost: no effort command for controller_lost_s = "
                                         f"{self.pacer.settings.controller_lost_s} s at tick {self.pacer.tick} "
                                         f"({self.pacer.timeouts} tick timeouts); not evaluated")
        elif action == lockstep.START_TIMEOUT:
            self.finish(FAILED, f"no effort command within start_timeout_s = {self.pacer.settings.start_timeout_s} s")

    def cancel(self, why: str) -> None:
        """End the running episode as CANCELED (a client canceled it): the hand stops and opens first."""
        if self.running:
            self.sim.open_hand()
            self.finish(CANCELED, why)

    def abort(self, why: str) -> None:
        if self.running:
            self.finish(FAILED, f"episode aborted: {why}")

    def finish(self, outcome: str | None, message: str) -> None:
        """Evaluate (unless `outcome` is given), hand the EpisodeResult to `finished`, go idle."""
        plan_id, plan = self.plan_id, self.plan
        self.plan_id = self.plan = None
        self.pacer.end()
        evaluation = None
        if outcome is None:
            evaluation = self.sim.evaluate()
            outcome, message = evaluation.outcome, evaluation.message
            self._snapshot(plan_id)
        self._finished(EpisodeResult(plan_id, plan, outcome, message, evaluation, self.sim.state(),
                                     time.perf_counter() - self._wall, self.pacer.timeouts))

    def summary(self, result: EpisodeResult) -> str:
        """The log line of a finished episode."""
        pacer = self.pacer
        epsilon = result.evaluation.epsilon_l1 if result.evaluation is not None else 0.0
        late = f", {pacer.late_ticks} late ticks (> {lockstep.LATE_S * 1e3} ms)" if pacer.settings.realtime else ""
        return (f"episode '{result.plan_id}': {result.outcome} (epsilon {epsilon:.4f}, {pacer.timeouts} tick "
                f"timeouts, {pacer.resends} state re-sends{late}) {result.message}")

    def diagnostics(self) -> tuple[bool, str, list[tuple[str, object]]]:
        """(warn, message, key-value pairs) of hand_sim's /diagnostics."""
        pacer = self.pacer
        return bool(self.rejected or pacer.future_commands), "episode running" if self.running else IDLE, [
            ("plan_id", self.plan_id or ""), ("tick", pacer.tick),
            ("rejected_commands", self.rejected), ("last_rejection", self.last_rejection),
            ("stale_commands", pacer.stale_commands), ("future_commands", pacer.future_commands),
            ("tick_timeouts", pacer.timeouts), ("state_resends", pacer.resends)]
