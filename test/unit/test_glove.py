"""The simulated glove: deterministic demonstrations, phases that make sense, no trivial cues."""
import numpy as np
import pytest

from pbd_grasp.glove.demonstration import generate_demonstration, rest_samples
from pbd_grasp.glove.demonstrator import Variability
from pbd_grasp.glove.hand_model import GRASP_NAMES, N_SENSORS
from pbd_grasp.vocabulary import TablePose

A, B = TablePose(0.10, -0.05, 0.3), TablePose(-0.12, 0.15, 1.0)
VAR = Variability.default()


def demo(grasp="tripod", obj="mug", who=3, seed=7, var=VAR, **kw):
    return generate_demonstration(grasp, obj, A, B, who, seed, var, **kw)


def test_same_arguments_give_identical_streams_and_another_seed_does_not():
    first, again, other = demo(), demo(), demo(seed=8)
    for name in ("time_s", "joint_rad", "wrist_pos_m", "wrist_quat_xyzw"):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))
    assert first.joint_rad.shape == (len(first.time_s), N_SENSORS)
    assert not np.allclose(first.joint_rad[: len(other.time_s)], other.joint_rad[: len(first.time_s)])


def test_the_object_is_carried_from_a_to_b_and_the_hand_returns_home():
    d = demo()
    t = d.time_s
    at_start = d.wrist_pos_m[np.searchsorted(t, d.grasp_start_s)]
    at_end = d.wrist_pos_m[np.searchsorted(t, d.grasp_end_s) - 1]
    carried = at_end[:2] - at_start[:2]
    np.testing.assert_allclose(carried, [B.x - A.x, B.y - A.y], atol=0.01)  # tracker noise ~2 mm
    np.testing.assert_allclose(d.wrist_pos_m[0], d.wrist_pos_m[-1], atol=0.01)
    # fingers: rest at both ends, clearly flexed away from rest while holding
    hold = d.joint_rad[(t > d.grasp_start_s) & (t < d.grasp_end_s)]
    assert np.abs(d.joint_rad[-1] - d.joint_rad[0]).max() < np.deg2rad(3)
    assert np.sqrt(np.mean((hold.mean(0)[:16] - d.joint_rad[0, :16]) ** 2)) > np.deg2rad(12)


def test_duration_depends_on_demonstrator_and_trial_but_not_on_the_grasp_type():
    durations = {g: demo(grasp=g).duration_s for g in GRASP_NAMES}
    assert len(set(durations.values())) == 1
    assert demo(who=4).duration_s != durations["tripod"]
    assert demo(seed=9).duration_s != durations["tripod"]


def test_variability_scale_zero_makes_every_demonstrator_the_same_person():
    flat = VAR.scaled(0.0)
    np.testing.assert_array_equal(demo(who=1, var=flat).joint_rad, demo(who=2, var=flat).joint_rad)
    ref = demo(who=1, var=flat).joint_rad[:50]  # the resting hand before the reach
    spread = [np.abs(demo(who=1, var=VAR.scaled(s)).joint_rad[:50] - ref).mean() for s in (1.0, 3.0)]
    assert 0 < spread[0] < spread[1]


def test_rest_samples_match_the_start_of_a_demonstration():
    joints, pos, quat = rest_samples(3, VAR, 50, np.random.default_rng(0))
    d = demo()
    np.testing.assert_allclose(joints.mean(0), d.joint_rad[:50].mean(0), atol=np.deg2rad(0.5))
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0)
    assert pos.shape == (50, 3)


@pytest.mark.parametrize("kwargs, word", [
    ({"grasp": "fist"}, "grasp type"), ({"obj": "banana"}, "object"), ({"seed": -1}, "seed"),
    ({"who": -2}, "demonstrator"), ({"rate_hz": 1.0}, "rate_hz")])
def test_bad_arguments_are_named(kwargs, word):
    with pytest.raises(ValueError, match=word):
        demo(**kwargs)


def test_a_pose_off_the_table_is_refused():
    with pytest.raises(ValueError, match="from_pose"):
        generate_demonstration("tripod", "mug", TablePose(float("nan"), 0.0), B, 0, 0, VAR)


def test_variability_values_are_checked():
    with pytest.raises(ValueError, match="gain_std"):
        Variability.from_params(dict(VAR.__dict__, gain_std=-0.1))
