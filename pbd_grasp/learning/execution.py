"""Run one grasp episode in process: place the hand from a plan, (precision: retract), close, ramp and
hold under a control law (default the hybrid controller; pbd_grasp.control) for the plan's duration,
evaluate. A law that breaks (pbd_grasp.control.runner) ends the episode at once as failed, its
message naming the law and the tick. Used by the offline sweeps and
tests; the node graph runs the same steps split over hand_sim and hybrid_controller.

Strategies (paper section 4): power: the hand moves along the approach to (just before) contact and
the controller is engaged; precision: after that the hand retracts `retractions` times by
`retraction_distance_m` (the sweep's retraction parameter k * d) before the controller is engaged, so
the fingertips rather than the palm close on the object.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from pbd_grasp.control import DEFAULT_LAW, LawRunner, Setpoints, Watchdog, registry
from pbd_grasp.control.law import PAPER_FORCE_N
from pbd_grasp.infra import safefile
from pbd_grasp.learning.early_stop import EarlyStop
from pbd_grasp.planning.mapping import PlannedGrasp
from pbd_grasp.vocabulary import (
    CONTROLLER_PHASES,
    FAILED,
    PLACED,
    PRECISION,
    SIMULATION_ERROR,
    TICK_S,
    GraspOutcome,
)

WATCH_EVERY_TICKS = 10  # run_episode's watch is called every this many ticks (10 ms)


def controller_setup(plan: PlannedGrasp, default_force_n: float = PAPER_FORCE_N) -> Setpoints:
    """The set-points of a plan's episode: its preshape, its gains (all 0: the law's own) and its
    force set-point unless 0, then `default_force_n` [N].

    Raises ValueError naming a bad set-point.
    """
    scheme = plan.scheme
    force = scheme.force_setpoint_n if scheme.force_setpoint_n > 0 else default_force_n
    return Setpoints(spread_rad=scheme.preshape_rad[0], force_n=float(force),
                     preshape_rad=tuple(scheme.preshape_rad), gains=tuple(scheme.gains))


def make_controller(law: str = DEFAULT_LAW, values: Mapping[str, Any] | None = None,
                    watchdog: Watchdog | None = None) -> LawRunner:
    """Control law `law` (pbd_grasp.control.registry) with `values` over its defaults, in a runner."""
    return LawRunner(registry.make(law, values), law, watchdog)


@dataclass
class EpisodeLog:
    """Signals of one episode, one row per logged tick (for a Fig.-7 plot).

    time_s (N,) [s]; q_rad (N, 4) [rad]; tactile_n (N, 3) raw pad forces [N]; grasp_force_n (N,)
    filtered closure force [N]; force_setpoint_n (N,) [N]; torque_nm (N, 4) [N m];
    phase (N,) index into vocabulary.CONTROLLER_PHASES; contact_time_s: first contact [s] or None.
    """

    time_s: np.ndarray
    q_rad: np.ndarray
    tactile_n: np.ndarray
    grasp_force_n: np.ndarray
    force_setpoint_n: np.ndarray
    torque_nm: np.ndarray
    phase: np.ndarray
    contact_time_s: float | None = None
    phases: tuple[str, ...] = field(default=CONTROLLER_PHASES)

    ARRAYS = ("time_s", "q_rad", "tactile_n", "grasp_force_n", "force_setpoint_n", "torque_nm", "phase")

    @classmethod
    def empty(cls, n: int) -> "EpisodeLog":
        """Preallocated for n ticks (fill with `record`, cut with `truncate`)."""
        return cls(np.zeros(n), np.zeros((n, 4)), np.zeros((n, 3)), np.zeros(n), np.zeros(n),
                   np.zeros((n, 4)), np.zeros(n, dtype=np.int8))

    def record(self, k: int, time_s: float, q_rad, tactile_n, controller: LawRunner,
               torque_nm) -> None:
        """Fill row k (no allocation)."""
        self.time_s[k] = time_s
        self.q_rad[k] = q_rad
        self.tactile_n[k] = tactile_n
        self.grasp_force_n[k] = controller.grasp_force_n
        self.force_setpoint_n[k] = controller.force_setpoint_n
        self.torque_nm[k] = torque_nm
        self.phase[k] = CONTROLLER_PHASES.index(controller.phase)

    def truncate(self, n: int) -> None:
        """Keep the first n rows."""
        for name in self.ARRAYS:
            setattr(self, name, getattr(self, name)[:n])

    def save(self, path) -> None:
        """Write an .npz file (arrays + contact time)."""
        contact = np.nan if self.contact_time_s is None else self.contact_time_s
        safefile.npz(path, {"contact_time_s": contact} | {n: getattr(self, n) for n in self.ARRAYS})

    @classmethod
    def load(cls, path) -> "EpisodeLog":
        """Read a file written by `save`."""
        with np.load(path) as f:
            contact = float(f["contact_time_s"])
            return cls(*(f[n] for n in cls.ARRAYS),
                       contact_time_s=None if math.isnan(contact) else contact)


def approach_object(sim, plan: PlannedGrasp, fixed_hand: bool = False) -> str:
    """Place the hand on the plan's approach (computed for its believed pose) until just before
    contact and, for a precision grasp, retract it `retractions` times by `retraction_distance_m`.
    fixed_hand: the approach stops at the object as believed, not as it is (HandSimulator.place_hand).

    Returns PLACED or the discard outcome of the placement (the node graph and the sweeps share this).
    """
    scheme = plan.scheme
    placed = sim.place_hand(plan.approach, scheme.preshape_rad, believed_pose=plan.object_pose,
                            fixed_hand=fixed_hand)
    if placed == PLACED and scheme.strategy == PRECISION:
        for _ in range(scheme.retractions):
            sim.retract(scheme.retraction_distance_m)
    return placed


def run_episode(sim, plan: PlannedGrasp, controller: LawRunner | None = None,
                params: Mapping[str, Any] | None = None, record: bool = False,
                early_stop: EarlyStop | None = None,
                fixed_hand: bool = False,
                watch: Callable[[float, LawRunner, object, object], None] | None = None,
                law: str = DEFAULT_LAW) -> tuple[GraspOutcome, EpisodeLog | None]:
    """Execute `plan` on `sim` (a pbd_grasp.sim.HandSimulator, already reset to its scene).

    Args:
        controller: reused across episodes if given (reset here); else control law `law` is built
            with `params` (its parameter values by name) over its defaults (`make_controller`).
        record: keep an EpisodeLog of every tick.
        early_stop: end the episode as soon as these rules decide it (pbd_grasp.learning.early_stop); None =
            the plan's whole duration (the paper's protocol).
        fixed_hand: place the hand for the plan's believed pose without re-approaching the object
            where it really stands (`approach_object`; paper Fig. 10).
        watch: called every WATCH_EVERY_TICKS ticks after the controller's update with (time since
            the episode's start [s], the controller, the HandState it was given, sim); it must not
            change the simulation (studies of stopping rules: `pbd-grasp bench stopping`).
    Returns:
        The outcome (discarded_* when the approach is refused, simulation_error when MuJoCo
        diverges, failed naming the law and the tick when the law breaks, else the simulator's
        evaluation at the end or at the early decision) and the log (None unless record).
    """
    wall_start = time.perf_counter()
    controller = controller or make_controller(law, params)
    setpoints = controller_setup(plan)
    placed = approach_object(sim, plan, fixed_hand)
    if placed != PLACED:
        return GraspOutcome(placed, wall_time_s=time.perf_counter() - wall_start,
                            message=f"approach refused: {placed}"), None
    controller.reset(setpoints)
    n_ticks = int(round(plan.scheme.duration_s / TICK_S))
    log = EpisodeLog.empty(n_ticks) if record else None
    state = sim.state()
    t_start = state.time_s
    judge = early_stop.judge() if early_stop is not None else None
    every = early_stop.every_ticks if early_stop is not None else 0
    for k in range(n_ticks):
        torque = controller.update(state.q_rad, state.tactile_n, state.time_s)
        if log is not None:
            log.record(k, state.time_s, state.q_rad, state.tactile_n, controller, torque)
        if controller.law_failure:  # stopped safely: zero torques, no further steps
            if log is not None:
                log.truncate(k + 1)
            return GraspOutcome(FAILED, sim_time_s=state.time_s - t_start,
                                wall_time_s=time.perf_counter() - wall_start,
                                final_q_rad=np.array(state.q_rad), message=controller.law_failure), log
        if watch is not None and k % WATCH_EVERY_TICKS == 0:
            watch(state.time_s - t_start, controller, state, sim)
        if every and k % every == 0 and judge.update(state.time_s, controller, state, sim):
            if log is not None:
                log.truncate(k + 1)
            break
        state = sim.step(torque)
        if sim.diverged:
            if log is not None:
                log.truncate(k + 1)
            return GraspOutcome(SIMULATION_ERROR, sim_time_s=state.time_s - t_start,
                                wall_time_s=time.perf_counter() - wall_start,
                                final_q_rad=np.array(state.q_rad),
                                message=f"MuJoCo diverged at t = {state.time_s:.3f} s"), log
    # the early-stop judge may have evaluated this very state already
    outcome = judge.outcome if judge is not None and judge.outcome is not None else sim.evaluate()
    outcome.sim_time_s = state.time_s - t_start
    outcome.wall_time_s = time.perf_counter() - wall_start
    verdict = controller.phase if not controller.failed else f"failed ({controller.failure})"
    early = f"decided early ({judge.decision}) at {judge.decided_at_s - t_start:.3f} s" if judge and judge.decision \
        else ""
    outcome.message = "; ".join(m for m in (outcome.message, f"controller {verdict}", early) if m)
    if log is not None:
        log.contact_time_s = controller.contact_time_s
    return outcome, log
