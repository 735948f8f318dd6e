"""The early-stop rules (pbd_grasp.learning.early_stop) on hand-made episodes - scripted controller, sensor and
object values tick by tick - and on real MuJoCo episodes against the paper's fixed 5-s episode."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pytest

from pbd_grasp.learning.early_stop import DECIDED_AT_REST, DECIDED_HOPELESS, DECIDED_SETTLED, NAMED_RULES, EarlyStop
from pbd_grasp.learning.execution import run_episode
from pbd_grasp.parameters import load_node_params
from pbd_grasp.parameters.hybrid_controller import configured_law
from pbd_grasp.planning.mapping import GraspScheme, PlannedGrasp
from pbd_grasp.sim.simulator import HandSimulator
from pbd_grasp.vocabulary import (
    CLOSING,
    FAILED,
    FORCE_CLOSURE,
    HOLDING,
    RAMPING,
    TICK_S,
    Approach,
    ObjectPlacement,
    TablePose,
)

RULES = EarlyStop()
LIMIT_RAD = 2.44  # the scripted hand's proximal limit
DT = 0.01  # the judge is asked every 10 ticks


@dataclass
class Tick:
    """What the judge reads at one moment: the controller's phase, contact time and forces [N], the
    hand's joint angles [rad] and speeds [rad/s], pad forces [N], the target's speed [m/s, rad/s]."""

    phase: str = HOLDING
    contact_time_s: float | None = 0.2
    force_setpoint_n: float = 5.0
    grasp_force_n: float = 4.8
    q_rad: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.2, 1.2, 1.3]))
    qd_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(4))
    tactile_n: np.ndarray = field(default_factory=lambda: np.array([2.0, 2.0, 1.0]))
    object_speed: tuple[float, float] = (0.0, 0.0)
    outcome: str = FORCE_CLOSURE  # what the simulator's evaluation of the grasp would say now
    evaluations: list = field(default_factory=list)  # the times it was asked (one entry each)

    def target_speed(self) -> tuple[float, float]:
        return self.object_speed

    def evaluate(self):
        self.evaluations.append(1)
        return SimpleNamespace(outcome=self.outcome)

    @property
    def proximal_limit_rad(self) -> float:
        return LIMIT_RAD


def decide(ticks, rules: EarlyStop = RULES) -> tuple[str, float | None]:
    """Feed the ticks (one every DT seconds, from t = 0) to a fresh judge: (decision, its time [s])."""
    judge = rules.judge()
    for k, tick in enumerate(ticks):
        judge.update(k * DT, tick, tick, tick)
    return judge.decision, judge.decided_at_s


def one_judgement_after(due_s: float, at_s: float | None) -> bool:
    """The decision came at the first judgement at or after due_s [s] (float rounding aside)."""
    return at_s is not None and due_s - 1e-9 <= at_s <= due_s + DT + 1e-9


def test_a_grasp_at_rest_on_its_set_point_is_settled_after_the_hold_time():
    decision, at = decide([Tick() for _ in range(50)])
    assert decision == DECIDED_SETTLED and one_judgement_after(RULES.hold_s, at)


def test_at_rest_off_the_set_point_is_decided_but_not_called_settled():
    decision, _ = decide([Tick(grasp_force_n=3.0) for _ in range(50)])
    assert decision == DECIDED_AT_REST


def test_nothing_is_decided_while_the_force_ramps_or_anything_moves():
    assert decide([Tick(phase=RAMPING) for _ in range(100)])[0] == ""
    closing = np.array([0.0, 0.3, 0.3, 0.3])
    assert decide([Tick(phase=CLOSING, contact_time_s=None, qd_rad_s=closing) for _ in range(100)])[0] == ""
    assert decide([Tick(qd_rad_s=np.array([0.0, 0.02, 0.0, 0.0])) for _ in range(100)])[0] == ""
    assert decide([Tick(object_speed=(0.002, 0.0)) for _ in range(100)])[0] == ""
    assert decide([Tick(object_speed=(0.0, 0.02)) for _ in range(100)])[0] == ""


def test_a_movement_during_the_hold_restarts_it():
    still, moving = Tick(), Tick(qd_rad_s=np.array([0.0, 0.05, 0.05, 0.05]))
    decision, at = decide([still] * 15 + [moving] + [still] * 40)  # 0.15 s at rest, a jerk at 0.15 s
    assert decision == DECIDED_SETTLED and one_judgement_after(0.16 + RULES.hold_s, at)


def test_every_pad_lost_for_the_lost_time_is_hopeless_a_shorter_loss_is_not():
    lost = Tick(phase=HOLDING, tactile_n=np.zeros(3), qd_rad_s=np.full(4, 0.5))
    held = Tick(qd_rad_s=np.full(4, 0.5))  # moving: never at rest
    assert decide([held] * 10 + [lost] * 20 + [held] * 50)[0] == ""  # 0.2 s < lost_s
    decision, at = decide([held] * 10 + [lost] * 50)
    assert decision == DECIDED_HOPELESS and one_judgement_after(0.1 + RULES.lost_s, at)


def test_fingers_closed_on_nothing_are_hopeless():
    open_hand = Tick(phase=CLOSING, contact_time_s=None, q_rad=np.array([0.0, 1.0, 1.0, 1.0]),
                     qd_rad_s=np.full(4, 0.3))
    closed = Tick(phase=CLOSING, contact_time_s=None, q_rad=np.full(4, LIMIT_RAD - 0.005), qd_rad_s=np.full(4, 0.3))
    assert decide([open_hand] * 100)[0] == ""
    decision, at = decide([open_hand] * 30 + [closed])
    assert decision == DECIDED_HOPELESS and at == pytest.approx(0.3)


def test_fingers_blocked_before_any_pad_contact_are_decided_at_rest_after_the_hold_time():
    """Stopped by the palm, a link or the table under the constant closing command: nothing changes."""
    closing = Tick(phase=CLOSING, contact_time_s=None, tactile_n=np.zeros(3), qd_rad_s=np.full(4, 0.3))
    blocked = Tick(phase=CLOSING, contact_time_s=None, tactile_n=np.zeros(3))
    timed_out = Tick(phase=FAILED, contact_time_s=None, tactile_n=np.zeros(3))
    decision, at = decide([closing] * 40 + [blocked] * 50)
    assert decision == DECIDED_AT_REST and one_judgement_after(0.4 + RULES.hold_s, at)
    decision, at = decide([closing] * 40 + [blocked] * 10 + [timed_out] * 50)  # the close timeout changes nothing
    assert decision == DECIDED_AT_REST and one_judgement_after(0.4 + RULES.hold_s, at)
    creeping = Tick(phase=CLOSING, contact_time_s=None, tactile_n=np.zeros(3), object_speed=(0.002, 0.0))
    assert decide([closing] * 40 + [creeping] * 100)[0] == ""


def test_a_grasp_at_rest_is_decided_at_once_if_force_closure_else_only_once_the_joints_are_slower():
    """Joints between confirm_speed_rad_s (0.003) and speed_rad_s (0.01): a force-closure grasp is
    settled after hold_s (evaluated once); one that is not waits until the joints are slower than
    0.003 rad/s for hold_s, however long it was at rest before."""
    creeping = np.array([0.0, 0.005, 0.0, 0.0])
    closed = Tick(qd_rad_s=creeping)
    decision, at = decide([closed] * 50)
    assert decision == DECIDED_SETTLED and one_judgement_after(RULES.hold_s, at) and len(closed.evaluations) == 1
    open_ = Tick(qd_rad_s=creeping, outcome=FAILED)
    slower = Tick(outcome=FAILED)
    assert decide([open_] * 100)[0] == ""
    decision, at = decide([open_] * 60 + [slower] * 40)
    assert decision == DECIDED_SETTLED and one_judgement_after(0.6 + RULES.hold_s, at)
    assert len(open_.evaluations) == 2 and not slower.evaluations  # one per run above, none once slower
    decision, at = decide([open_] * 60 + [slower] * 40, NAMED_RULES["fast"])  # no confirmation
    assert decision == DECIDED_SETTLED and one_judgement_after(RULES.hold_s, at)


def test_the_decision_is_kept():
    judge = RULES.judge()
    judge.update(0.0, Tick(), Tick(), Tick())
    judge.update(RULES.hold_s, Tick(), Tick(), Tick())
    moving = Tick(qd_rad_s=np.full(4, 1.0), tactile_n=np.zeros(3))
    assert judge.update(1.0, moving, moving, moving) == DECIDED_SETTLED and judge.decided_at_s == RULES.hold_s


@pytest.fixture(scope="module")
def params():
    return configured_law("hybrid")


def _episode(approach: Approach, params, early_stop):
    plan = PlannedGrasp(GraspScheme("wrap", "power", (0.0, 0.0, 0.0, 0.0), duration_s=5.0), "rice_box", approach)
    sim = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))])
    return run_episode(sim, plan, params=params, early_stop=early_stop)[0]


@pytest.mark.parametrize("approach, outcome, rules", [
    (Approach(math.pi / 2, 0.0, 0.0), FORCE_CLOSURE, RULES),
    (Approach(0.8, 0.8, 0.0), FAILED, NAMED_RULES["fast"]),  # at rest, unconfirmed (the default waits: it creeps)
    (Approach(0.8, 0.8, 0.8), FAILED, RULES),  # hopeless: every pad lost
], ids=["side_force_closure", "oblique_failed_at_rest", "oblique_failed_hopeless"])
def test_a_real_episode_stopped_early_gives_the_outcome_and_quality_of_the_whole_5_s(approach, outcome, rules,
                                                                                     params):
    full = _episode(approach, params, None)
    assert full.outcome == outcome
    early = _episode(approach, params, rules)
    assert full.sim_time_s == pytest.approx(5.0, abs=0.002)
    assert early.sim_time_s < 0.8 * full.sim_time_s and "decided early" in early.message
    assert early.outcome == full.outcome
    if full.outcome == FORCE_CLOSURE:
        assert early.epsilon_l1 == pytest.approx(full.epsilon_l1, rel=0.02)
        assert early.volume_l1 == pytest.approx(full.volume_l1, rel=0.02)


def test_the_stopping_study_sees_what_separate_early_stopped_runs_of_the_sweep_give():
    """bench stopping judges one 5-s episode per approach with every rule side by side; its numbers
    stand for separate early-stopped runs only if watching changes nothing: each rule's evaluation
    and time are those of the sweep's own early-stopped job, the episode's end that of the 5-s job."""
    from pbd_grasp.bench.stopping import EpisodeWatch, evaluation
    from pbd_grasp.learning import sweep
    from pbd_grasp.planning import approaches

    settings = load_node_params("experience")
    grid = approaches.configured_grid(settings, (3, 4, 2))
    looser = EarlyStop(hold_s=0.1, every_ticks=20)
    compared = 0
    for grasp in ("two_finger_thumb", "wrap"):
        five_s, early = (sweep.learn_jobs("rice_box", grasp, "dynamic", "detailed", grid, settings, early_stop=e)
                         for e in ("", "default"))
        for full_job, early_job in zip(five_s, early):
            watch = EpisodeWatch({"default": RULES, "looser": looser}, full_job.scheme.strategy)
            (watched,) = sweep.watched_episodes(full_job, watch)
            (full_row,) = sweep.run_job(full_job)
            assert (watched.outcome, watched.sim_time_s) == (full_row["outcome"], full_row["sim_time_s"])
            assert evaluation(watched, full_job.scheme.strategy)[1] == full_row["quality"]
            if "default" not in watch.decisions:
                continue
            (early_row,) = sweep.run_job(early_job)
            assert watch.decisions["default"] == (early_row["outcome"], early_row["quality"])
            assert watch.decided_s["default"] == pytest.approx(early_row["sim_time_s"], abs=1e-6)
            assert round(watch.decided_s["looser"] / TICK_S) % looser.every_ticks == 0  # judged on its own ticks
            compared += 1
    assert compared >= 4, "too few approaches decided early to compare"


def test_the_stopping_study_refuses_a_rule_judged_between_its_watched_ticks():
    from pbd_grasp.bench.stopping import EpisodeWatch

    with pytest.raises(ValueError, match="every_ticks must be a multiple of 10, got 15"):
        EpisodeWatch({"odd": EarlyStop(every_ticks=15)}, "power")
