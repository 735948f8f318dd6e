"""Grasp recognition: live segmentation, replay-speed invariance, bad input, the shipped model."""
import numpy as np
import pytest

from pbd_grasp.glove.demonstration import generate_demonstration
from pbd_grasp.glove.demonstrator import Variability
from pbd_grasp.glove.hand_model import GRASP_NAMES, SENSOR_NAMES
from pbd_grasp.grasp_recognition.classifier import GraspClassifier
from pbd_grasp.grasp_recognition.features import glove_vector
from pbd_grasp.grasp_recognition.segmentation import GraspSegmenter, SegmenterConfig
from pbd_grasp.grasp_recognition.training import (
    TEST_DEMONSTRATOR_START,
    build_dataset,
    fit,
    plan_demonstrations,
    segment_stream,
)
from pbd_grasp.vocabulary import OBJECTS, TablePose

VAR, CFG = Variability.default(), SegmenterConfig.default()
A, B = TablePose(0.10, -0.05, 0.3), TablePose(-0.12, 0.15, 1.0)


def held_out(grasp, k=0):
    return generate_demonstration(grasp, OBJECTS[k % len(OBJECTS)], A, B,
                                  TEST_DEMONSTRATOR_START + k, 11 + k, VAR)


def test_each_demonstration_gives_one_segment_on_the_true_grasp_phase():
    for k, grasp in enumerate(GRASP_NAMES):
        d = held_out(grasp, k)
        (seg,) = segment_stream(d, CFG)
        common = min(seg.grasp_end_s, d.grasp_end_s) - max(seg.grasp_start_s, d.grasp_start_s)
        union = max(seg.grasp_end_s, d.grasp_end_s) - min(seg.grasp_start_s, d.grasp_start_s)
        assert common / union > 0.7, grasp


def test_replayed_at_half_and_double_speed_the_features_are_identical():
    d = held_out("precision_sphere", 3)
    (normal,), (slow,), (fast,) = (segment_stream(d, CFG, k) for k in (1.0, 2.0, 0.5))
    np.testing.assert_array_equal(normal.features, slow.features)
    np.testing.assert_array_equal(normal.features, fast.features)
    assert slow.grasp_start_s == pytest.approx(2 * normal.grasp_start_s)


def test_the_shipped_model_recognizes_held_out_demonstrators():
    model = GraspClassifier.load()
    assert model.class_names == GRASP_NAMES
    right = 0
    for k in range(3):
        for grasp in GRASP_NAMES:
            (seg,) = segment_stream(held_out(grasp, k), CFG)
            p = model.predict(seg.features)
            assert p.scores.shape == (10,) and p.scores.sum() == pytest.approx(1.0)
            assert p.confidence == p.scores.max()
            right += p.grasp_type == grasp
    assert right >= 28  # of 30; the benchmark measures ~99 % on 300


def test_a_small_training_run_generalizes_to_other_demonstrators():
    x, y, *_ = build_dataset(plan_demonstrations(range(6), 1, seed=5), VAR, CFG)
    xt, yt, *_ = build_dataset(plan_demonstrations(range(2000, 2003), 1, seed=6), VAR, CFG)
    model = fit(x, y)
    assert np.mean(model.predict_proba(xt).argmax(1) == yt) >= 0.8


def test_glove_vector_reorders_by_name_and_names_bad_input():
    values = np.arange(18.0) / 100
    shuffled = list(reversed(SENSOR_NAMES))
    np.testing.assert_array_equal(glove_vector(shuffled, values[::-1]), values)
    with pytest.raises(ValueError, match="18 named sensors"):
        glove_vector(SENSOR_NAMES[:17], values[:17])
    with pytest.raises(ValueError, match="unknown.*'elbow'"):
        glove_vector(("elbow",) + SENSOR_NAMES[1:], values)
    with pytest.raises(ValueError, match="non-finite.*index_pip"):
        glove_vector(SENSOR_NAMES, np.where(np.arange(18) == 5, np.nan, values))


def test_an_out_of_order_sample_is_refused_and_the_demonstration_still_segments():
    d = held_out("tripod", 2)
    segmenter, found = GraspSegmenter(CFG), []
    for i, (t, q, quat) in enumerate(zip(d.time_s, d.joint_rad, d.wrist_quat_xyzw)):
        if i == 300:
            with pytest.raises(ValueError, match="not after the previous"):
                segmenter.push(float(t) - 1.0, q, quat)
        seg = segmenter.push(float(t), q, quat)
        if seg is not None:
            found.append(seg)
    assert len(found) == 1


def test_missing_model_names_the_command_that_creates_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="train-grasps"):
        GraspClassifier.load(tmp_path / "none.npz")
