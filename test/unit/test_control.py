"""The hybrid force/position control law (paper eqs. 1, 2, Fig. 7) against hand-computed numbers, and
the runner's input checks and watchdog around it."""
import math

import numpy as np
import pytest

from pbd_grasp.control import LawRunner, Setpoints, Watchdog
from pbd_grasp.control.hybrid import HybridController
from pbd_grasp.control.params import PAPER_T, ControllerParams

Q = np.array([0.1, 0.4, 0.6, 0.5])  # spread, f1, f2, f3 [rad]
NO_TOUCH = np.zeros(3)
GAINS = np.array([2.0, 0.05, 0.5, 0.5])


def controller(**overrides):
    params = dict(gains=GAINS, torque_limit_nm=[10.0] * 4, close_force_n=3.0, ramp_s=1.0)
    params.update(overrides)
    c = HybridController(ControllerParams(**params))
    c.reset(Setpoints(spread_rad=0.3, force_n=5.0))
    return c


def test_transform_is_paper_equation_1():
    # x = T q: spread, total closure q1/2 + q2/2 + q3, centering q1/2 + q2/2 - q3, stability q1 - q2.
    np.testing.assert_allclose(PAPER_T @ Q, [0.1, 1.0, 0.0, -0.2])


def test_error_and_torques_while_closing_match_hand_computation():
    c = controller()
    torque = c.update(Q, NO_TOUCH, 0.0)
    # e = (0.3 - 0.1, close force 3 N - 0 N, 0 - 0, 0 - (-0.2)) ; f = D e = (0.4, 0.15, 0, 0.1)
    np.testing.assert_allclose(c.error, [0.2, 3.0, 0.0, 0.2])
    # F = T^T f = (0.4, 0.075 + 0.1, 0.075 - 0.1, 0.15)
    np.testing.assert_allclose(torque, [0.4, 0.175, -0.025, 0.15])
    assert c.phase == "closing"


def test_tactile_mapped_through_T_and_contact_force_starts_the_ramp():
    c = controller(filter_cutoff_hz=1e7)  # filter ~transparent: alpha = 1 - 1.6e-5
    pads = np.array([1.0, 2.0, 3.0])  # T (0, 1, 2, 3) = (0, 4.5, -1.5, -1): closure force 4.5 N
    c.update(Q, pads, 0.0)
    assert c.phase == "ramping"
    assert c.ramp_start_n == pytest.approx(4.5, rel=1e-4)
    assert c.error[1] == pytest.approx(0.0, abs=1e-3)  # ramp starts at the contact force
    c.update(Q, pads, 0.5)  # half-way: set-point 4.5 + 0.5 * (5 - 4.5) = 4.75 N
    assert c.force_setpoint_n == pytest.approx(4.75, rel=1e-4)
    assert c.error[1] == pytest.approx(0.25, abs=1e-3)
    c.update(Q, pads, 1.2)
    assert c.phase == "holding" and c.force_setpoint_n == 5.0
    assert c.grasp_force_n == pytest.approx(4.5, rel=1e-4)


def test_low_pass_step_response_is_first_order():
    c = controller(filter_cutoff_hz=20.0, contact_threshold_n=100.0)
    tau = 1.0 / (2.0 * math.pi * 20.0)
    alpha = 0.001 / (0.001 + tau)
    for k in range(10):
        c.update(Q, np.array([0.0, 0.0, 1.0]), 0.001 * k)  # 1 N on pad 3 -> closure force 1 N
    assert c.grasp_force_n == pytest.approx(1.0 - (1.0 - alpha) ** 10, rel=1e-9)


def test_a_configured_dense_transform_is_used_in_every_row():
    # T is a parameter: any invertible 4x4, not only eq. (1). Reference: eq. (2) in numpy.
    T = np.array([[1.0, 0.2, -0.1, 0.3], [0.4, 0.5, 0.6, 1.0], [-0.2, 0.5, 0.5, -1.0], [0.1, 1.0, -1.0, 0.2]])
    c = controller(transform=T, filter_cutoff_hz=1e7, contact_threshold_n=100.0)
    pads = np.array([0.5, 1.0, 2.0])
    torque = c.update(Q, pads, 0.0)
    alpha = 0.001 / (0.001 + 1.0 / (2.0 * math.pi * 1e7))
    force = (T @ np.r_[0.0, alpha * pads])[1]
    e = np.array([0.3, 0.0, 0.0, 0.0]) - T @ Q
    e[1] = 3.0 - force  # closing: the close force set-point
    np.testing.assert_allclose(c.grasp_force_n, force, rtol=1e-12)
    np.testing.assert_allclose(c.error, e, rtol=1e-12)
    np.testing.assert_allclose(torque, T.T @ (GAINS * e), rtol=1e-12)


def test_torques_saturate_at_the_actuator_limits():
    c = controller(gains=[100.0, 1.0, 100.0, 100.0], torque_limit_nm=[0.5, 0.2, 0.2, 0.3])
    torque = c.update(Q, NO_TOUCH, 0.0)
    # unsaturated: (20, 1.5 + 20, 1.5 - 20, 3) -> clipped per actuator
    np.testing.assert_allclose(torque, [0.5, 0.2, -0.2, 0.3])
    assert c.saturated_ticks == 1


@pytest.mark.parametrize(
    "q, pads",
    [
        ([np.nan, 0.4, 0.6, 0.5], [0.0, 0.0, 0.0]),
        ([0.1, 0.4, 0.6, 0.5], [0.0, np.inf, 0.0]),
        ([0.1, 0.4, 0.6], [0.0, 0.0, 0.0]),
    ],
)
def test_bad_input_is_rejected_and_the_last_safe_command_kept(q, pads):
    c = LawRunner(controller(), "hybrid")
    c.reset(Setpoints(spread_rad=0.3, force_n=5.0))
    good = c.update(Q, NO_TOUCH, 0.0).copy()
    out = c.update(np.array(q), np.array(pads), 0.001)
    np.testing.assert_array_equal(out, good)
    assert c.rejected_inputs == 1 and c.last_rejection
    # the filter and phase were not polluted: the next good state behaves normally
    np.testing.assert_allclose(c.update(Q, NO_TOUCH, 0.002), good)
    assert c.phase == "closing"


def test_update_returns_its_preallocated_buffer():
    c = controller()
    assert c.update(Q, NO_TOUCH, 0.0) is c.update(Q, NO_TOUCH, 0.001)


@pytest.mark.parametrize("action, expected", [("hold", None), ("open", [0.0, -0.2, -0.2, -0.2])])
def test_watchdog_fires_within_its_time(action, expected):
    c = LawRunner(controller(), "hybrid", Watchdog(watchdog_s=0.1, watchdog_action=action, open_torque_nm=0.2))
    c.reset(Setpoints(spread_rad=0.3, force_n=5.0))
    assert c.check_watchdog(10.0) is None  # no state yet: nothing to guard
    for k in range(50):
        last = c.update(Q, NO_TOUCH, 0.001 * k).copy()
    assert c.check_watchdog(0.049 + 0.099) is None
    safe = c.check_watchdog(0.049 + 0.101)
    assert safe is not None and c.phase == "watchdog" and c.watchdog_trips == 1
    np.testing.assert_allclose(safe, last if expected is None else expected)
    c.check_watchdog(0.3)
    assert c.watchdog_trips == 1  # one trip per silence
    c.update(Q, NO_TOUCH, 0.31)
    assert c.phase == "closing" and c.check_watchdog(0.32) is None


def test_settles_when_force_is_on_target_for_the_hold_time():
    c = controller(filter_cutoff_hz=1e7, ramp_s=0.1, settle_hold_s=0.2, settle_tolerance=0.1)
    pads = np.array([1.0, 1.0, 4.0])  # closure force 0.5 + 0.5 + 4 = 5 N
    t = 0.0
    while t < 0.25:
        c.update(Q, pads, t)
        t += 0.001
    assert c.phase == "holding" and not c.settled
    while t < 0.35:
        c.update(Q, pads, t)
        t += 0.001
    assert c.settled and c.phase == "settled"
    assert c.settle_time_s == pytest.approx(0.1 + 0.2, abs=0.002)


def test_fails_without_contact_and_after_losing_contact():
    c = controller(close_timeout_s=0.05)
    for k in range(60):
        c.update(Q, NO_TOUCH, 0.001 * k)
    assert c.failed and c.phase == "failed" and "no contact" in c.failure

    c = controller(filter_cutoff_hz=1e7, lost_contact_s=0.02)
    c.update(Q, np.array([0.0, 0.0, 2.0]), 0.0)
    for k in range(1, 30):
        c.update(Q, NO_TOUCH, 0.001 * k)
    assert c.failed and "contact lost" in c.failure


@pytest.mark.parametrize(
    "overrides, name",
    [
        (dict(gains=[1.0, 0.1, 0.5]), "gains"),
        (dict(gains=[1.0, -0.1, 0.5, 0.5]), "gains"),
        (dict(transform=np.ones((4, 4))), "transform"),
        (dict(transform=np.eye(3)), "transform"),
        (dict(torque_limit_nm=[1.0, 1.0, float("nan"), 1.0]), "torque_limit_nm"),
        (dict(filter_cutoff_hz=0.0), "filter_cutoff_hz"),
    ],
)
def test_invalid_parameters_are_refused_naming_the_parameter(overrides, name):
    with pytest.raises(ValueError, match=name):
        ControllerParams(**overrides)


@pytest.mark.parametrize("overrides, name", [(dict(watchdog_s=-1.0), "watchdog_s"),
                                             (dict(watchdog_action="explode"), "watchdog_action")])
def test_invalid_watchdog_settings_are_refused_naming_them(overrides, name):
    with pytest.raises(ValueError, match=name):
        Watchdog(**overrides)


def test_the_plans_gains_apply_for_one_episode_only():
    c = controller()
    c.reset(Setpoints(spread_rad=0.3, force_n=5.0, gains=(4.0, 0.05, 0.5, 0.5)))
    assert c.update(Q, NO_TOUCH, 0.0)[0] == pytest.approx(4.0 * 0.2)
    c.reset(Setpoints(spread_rad=0.3, force_n=5.0))
    assert c.update(Q, NO_TOUCH, 0.0)[0] == pytest.approx(2.0 * 0.2)  # the configured D again


def test_params_from_flat_yaml_dict():
    p = ControllerParams.from_dict({"transform": PAPER_T.reshape(-1).tolist(), "ramp_s": 2,
                                    "node_only_key": 1})
    np.testing.assert_array_equal(p.transform, PAPER_T)
    assert p.ramp_s == 2.0


def test_invalid_setpoints_are_refused():
    with pytest.raises(ValueError, match="force_n"):
        Setpoints(spread_rad=0.0, force_n=-5.0)
    with pytest.raises(ValueError, match="spread_rad"):
        Setpoints(spread_rad=float("nan"))
