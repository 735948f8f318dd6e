"""Control laws as plug-ins (pbd_grasp.control): found by name, each with its parameter schema, the
position law against hand-computed numbers, and the runner stopping a broken law safely, naming the law
and the tick, in process on the real MuJoCo hand (the next episode runs)."""
import sys

import numpy as np
import pytest
from plugins import BROKEN_LAWS

from pbd_grasp.control import LawNotFound, LawRunner, Setpoints, registry
from pbd_grasp.learning.execution import make_controller, run_episode
from pbd_grasp.parameters.hybrid_controller import configured_law, schema_for
from pbd_grasp.planning.mapping import GraspMapping, PlannedGrasp
from pbd_grasp.sim import HandSimulator
from pbd_grasp.vocabulary import FAILED, FORCE_CLOSURE, ObjectPlacement, TablePose

Q = np.array([0.1, 0.4, 0.6, 0.5])
NO_TOUCH = np.zeros(3)


@pytest.fixture(scope="module")
def broken():
    """The classes of test/support/broken_law (imported from the folder: no entry points needed here)."""
    sys.path.insert(0, str(BROKEN_LAWS))
    import broken_law

    yield broken_law
    sys.path.remove(str(BROKEN_LAWS))
    del sys.modules["broken_law"]


def test_the_laws_of_the_tree_are_installed_with_descriptions_and_schemas():
    described = registry.descriptions()
    assert {"hybrid", "position"} <= set(described) and all(described[n][0] for n in ("hybrid", "position"))
    assert "PD" in described["position"][1] and "hybrid" in described["hybrid"][1]
    # the node declares the default law's parameters by their old names, another law's under its name
    assert schema_for("hybrid")["gains"].unit == "" and "law" in schema_for("hybrid").parameters
    kp = schema_for("position")["position.kp_finger"]
    assert kp.unit == "N m/rad" and kp.text().endswith("[0, 100]") and kp.default == 1.0
    assert configured_law("position") == registry.defaults("position")


def test_a_law_not_installed_is_refused_naming_the_installed_ones():
    with pytest.raises(LawNotFound, match=r"no control law 'pd_plus' is installed; installed: .*hybrid.*position"):
        registry.make("pd_plus")
    with pytest.raises(ValueError, match=r"control law 'position' has no parameter\(s\) \['kp'\]"):
        registry.make("position", {"kp": 1.0})
    with pytest.raises(ValueError, match="parameter 'kp_finger' must be <= 100, got 500"):
        registry.make("position", {"kp_finger": 500.0})
    with pytest.raises(ValueError, match="transform is singular"):
        registry.make("hybrid", {"transform": [1.0] * 16})


def test_the_identity_of_the_default_law_at_its_defaults_is_empty_and_any_other_names_law_and_values():
    assert registry.identity("hybrid", {}) == "" == registry.identity("hybrid", configured_law("hybrid"))
    stiffer = registry.identity("hybrid", {"gains": [2.0, 1.0, 0.5, 0.5]})
    assert stiffer.startswith("hybrid:") and len(stiffer) == len("hybrid:") + 12
    assert registry.identity("position", {}).startswith("position:")
    assert registry.identity("position", {}) != registry.identity("position", {"kp_finger": 2.0})


def test_position_law_is_a_joint_pd_to_the_closing_posture():
    law = registry.make("position", {"closing_rad": 2.0, "kp_spread": 2.0, "kp_finger": 1.0,
                                     "kd_spread": 0.1, "kd_finger": 0.05})
    law.reset(Setpoints(spread_rad=0.3, force_n=5.0))
    np.testing.assert_allclose(law.update(Q, NO_TOUCH, 0.0), [0.4, 1.6, 1.4, 1.5])  # kp e, no speed yet
    moved = Q + np.array([0.0, 0.01, 0.0, -0.02])  # 10 and -20 rad/s over 1 ms
    np.testing.assert_allclose(law.update(moved, NO_TOUCH, 0.001), [0.4, 1.59 - 0.5, 1.4, 1.52 + 1.0])
    assert law.phase == "closing" and law.contact_time_s is None and law.force_setpoint_n == 0.0
    law.update(moved, np.array([0.0, 0.3, 0.0]), 0.002)
    assert law.phase == "holding" and law.contact_time_s == 0.002 and law.grasp_force_n == pytest.approx(0.3)


@pytest.mark.parametrize("fault, message", [
    ("ReturnsNaN", "law 'my_law' returned NaN at tick 812"),
    ("ReturnsInf", "law 'my_law' returned Inf at tick 812"),
    ("Raises", "law 'my_law' raised ZeroDivisionError: the user's law divided by zero at tick 812"),
    ("WrongShape", "law 'my_law' returned ndarray of shape (3,) instead of a (4,) array at tick 812"),
    ("TooSlow", "law 'my_law' took 5.0"),
])
def test_a_broken_law_is_stopped_with_zero_torques_naming_the_law_and_the_tick(broken, fault, message):
    runner = LawRunner(getattr(broken, fault)(), "my_law")
    runner.reset(Setpoints(spread_rad=0.3))
    for k in range(812):
        assert runner.update(Q, NO_TOUCH, 0.001 * k).tolist() == [0.0, 0.3, 0.3, 0.3]
    out = runner.update(Q, NO_TOUCH, 0.812)
    if fault == "TooSlow":  # one overrun may be a pause of the process: the second one stops it
        assert not runner.law_failure
        out = runner.update(Q, NO_TOUCH, 0.813)
        assert runner.law_failure.endswith("ms of CPU time (the tick is 1 ms) at tick 813")
    assert runner.law_failure.startswith(message) and runner.phase == FAILED and runner.failed
    assert out.tolist() == [0.0] * 4
    calls = runner.law.k
    assert runner.update(Q, NO_TOUCH, 0.9).tolist() == [0.0] * 4 and runner.law.k == calls  # not called again
    runner.reset(Setpoints(spread_rad=0.3))  # the next episode runs
    assert runner.law_failure == "" and runner.update(Q, NO_TOUCH, 1.0).tolist() == [0.0, 0.3, 0.3, 0.3]


def test_torques_beyond_the_motors_are_saturated_and_counted():
    runner = make_controller("position", {"kp_finger": 100.0})
    runner.reset(Setpoints(spread_rad=0.1))
    assert runner.update(Q, NO_TOUCH, 0.0).tolist() == [0.0, 1.5, 1.5, 1.5] and runner.saturated_ticks == 1


def _rice_box_wrap():
    mapping = GraspMapping.load()
    plan = PlannedGrasp(mapping.barrett_scheme("wrap"), "rice_box", mapping.defaults[("rice_box", "wrap")],
                        TablePose(0.0, 0.0, 0.0))
    sim = HandSimulator([ObjectPlacement("rice_box", TablePose(0.0, 0.0))], "primitive", "rice_box")
    return plan, sim


def test_in_process_a_broken_law_ends_its_episode_as_failed_and_the_next_episode_runs(broken):
    plan, sim = _rice_box_wrap()
    runner = LawRunner(broken.ReturnsNaN(), "broken_nan")
    outcome, log = run_episode(sim, plan, controller=runner, record=True)
    assert outcome.outcome == FAILED and outcome.message == "law 'broken_nan' returned NaN at tick 812"
    assert len(log.time_s) == 813 and log.torque_nm[-1].tolist() == [0.0] * 4
    assert np.all(np.isfinite(log.torque_nm)) and outcome.sim_time_s == pytest.approx(0.812, abs=1e-9)
    sim.reset([ObjectPlacement("rice_box", TablePose(0.0, 0.0))], "primitive", "rice_box")
    outcome, _ = run_episode(sim, plan, params=configured_law("hybrid"))
    assert outcome.outcome == FORCE_CLOSURE


def test_the_position_law_grasps_without_a_force_loop():
    plan, sim = _rice_box_wrap()
    _, hybrid = run_episode(sim, plan, params=configured_law("hybrid"), record=True)
    sim.reset([ObjectPlacement("rice_box", TablePose(0.0, 0.0))], "primitive", "rice_box")
    outcome, log = run_episode(sim, plan, law="position", record=True)
    assert "controller holding" in outcome.message and log.contact_time_s is not None
    # no force loop: the pads end far from the hybrid law's set-point (5 N closure force) and the
    # fingers push with the torque their position error gives
    settled = slice(-500, None)
    assert abs(hybrid.grasp_force_n[settled].mean() - 5.0) < 0.5
    assert abs(log.tactile_n[settled].sum(axis=1).mean() - 5.0) > 1.0
    assert np.all(log.force_setpoint_n == 0.0)
