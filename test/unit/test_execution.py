"""In-process grasp episodes on the real MuJoCo hand under the hybrid controller (pbd_grasp.learning.execution)."""
import math

import numpy as np
import pytest

from pbd_grasp.learning.execution import EpisodeLog, run_episode
from pbd_grasp.parameters.hybrid_controller import configured_law
from pbd_grasp.planning.mapping import GraspScheme, PlannedGrasp
from pbd_grasp.sim.simulator import HandSimulator
from pbd_grasp.viz.plots import plot_episode
from pbd_grasp.vocabulary import DISCARDED_REACH, FORCE_CLOSURE, Approach, ObjectPlacement, TablePose

SIDE = Approach(math.pi / 2, 0.0, 0.0)  # from the side, fingers across the box's 6 cm depth
ABOVE = Approach(0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def params():
    return configured_law("hybrid")


def simulator(name="rice_box"):
    return HandSimulator([ObjectPlacement(name, TablePose(0.0, 0.0))])


def plan(barrett_grasp, approach, strategy="power", **scheme):
    """A PlannedGrasp on the rice box (true pose) from the open hand."""
    return PlannedGrasp(GraspScheme(barrett_grasp, strategy, (0.0, 0.0, 0.0, 0.0), **scheme), "rice_box", approach)


def test_rice_box_wrap_reaches_force_closure_and_holds_the_set_point(params, tmp_path):
    outcome, log = run_episode(simulator(), plan("wrap", SIDE, duration_s=5.0), params=params, record=True)
    assert outcome.outcome == FORCE_CLOSURE and outcome.epsilon_l1 > 0.05
    assert outcome.sim_time_s == pytest.approx(5.0, abs=0.002)
    after_3s = log.grasp_force_n[log.time_s - log.time_s[0] >= 3.0]
    assert np.all(np.abs(after_3s - 5.0) <= 0.5)  # within 10 % of the 5 N set-point
    # Fig. 7: close, then the ramp starts from the force at contact and ends on the set-point
    k = int(np.searchsorted(log.time_s, log.contact_time_s))
    assert 0 < log.contact_time_s - log.time_s[0] < 1.0
    assert log.force_setpoint_n[k] == pytest.approx(log.grasp_force_n[k], abs=0.05)
    assert log.force_setpoint_n[-1] == 5.0
    # centering: the finger angles get closer to equal with time (Fig. 7)
    assert np.ptp(log.q_rad[-1, 1:]) < 0.7 * np.ptp(log.q_rad[k, 1:])
    assert np.ptp(log.q_rad[-1, 1:]) < math.radians(6.0)
    png = plot_episode(tmp_path / "fig7.png", log, "wrap")
    assert png.stat().st_size > 10_000
    log.save(tmp_path / "log.npz")
    back = EpisodeLog.load(tmp_path / "log.npz")
    np.testing.assert_array_equal(back.q_rad, log.q_rad)
    assert back.contact_time_s == log.contact_time_s


def test_precision_strategy_retracts_before_closing(params):
    sim = simulator()
    precision = plan("two_finger_thumb", ABOVE, "precision", retractions=2, retraction_distance_m=0.01,
                     duration_s=2.0)
    reference = simulator()
    reference.place_hand(ABOVE, np.zeros(4))
    outcome, _ = run_episode(sim, precision, params=params)
    moved = sim.palm_pose()[0] - reference.palm_pose()[0]
    assert moved[2] == pytest.approx(0.02, abs=1e-6)  # 2 x 10 mm back up along the approach
    assert outcome.outcome == FORCE_CLOSURE


def test_refused_approach_is_reported_without_control(params):
    far = Approach(math.pi / 2, math.pi / 2, 0.0, standoff=2.0)  # beyond the arm's reach
    outcome, log = run_episode(simulator(), plan("wrap", far), params=params, record=True)
    assert outcome.outcome == DISCARDED_REACH and log is None and outcome.sim_time_s == 0.0


@pytest.mark.parametrize("kwargs, name", [
    (dict(barrett_grasp="fist"), "barrett_grasp"),
    (dict(preshape_rad=[0.0, 0.0, 0.0]), "preshape_rad"),
    (dict(strategy="hope"), "strategy"),
    (dict(retractions=-1), "retractions"),
    (dict(duration_s=0.0), "duration_s"),
    (dict(duration_s=1e9), "duration_s"),
    (dict(duration_s=float("nan")), "duration_s"),
    (dict(gains=[1.0, float("nan"), 0.5, 0.5]), "gains"),
    (dict(gains=[1.0, -1.0, 0.5, 0.5]), "gains"),
    (dict(force_setpoint_n=-5.0), "force_setpoint_n"),
])
def test_bad_schemes_are_refused_naming_the_field(kwargs, name):
    values = dict(barrett_grasp="wrap", strategy="power", preshape_rad=(0.0, 0.0, 0.0, 0.0))
    values.update(kwargs)
    with pytest.raises(ValueError, match=name):
        GraspScheme(**values)


@pytest.mark.parametrize("approach, name", [
    (Approach(float("nan"), 0.0, 0.0), "theta"),
    (Approach(0.0, 0.0, float("inf")), "psi"),
    (Approach(0.0, 1e300, 0.0), "phi"),
    (Approach(0.0, 0.0, 0.0, standoff=-0.1), "standoff"),
])
def test_bad_approaches_are_refused_naming_the_field(approach, name):
    scheme = GraspScheme("wrap", "power", (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=name):
        PlannedGrasp(scheme, "rice_box", approach)
    with pytest.raises(ValueError, match=name):
        simulator().place_hand(approach, np.zeros(4))
