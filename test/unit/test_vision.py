"""RFCH recognition and pose on rendered table-camera images the training never saw (real MuJoCo
renders, the stored model), which-moved on a before/after pair, lighting change, bad images."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from pbd_grasp.infra.resources import share_path
from pbd_grasp.parameters import load_node_params, schema_of
from pbd_grasp.vision import Recognizer, RfchModel, which_moved
from pbd_grasp.vision.camera import TableView
from pbd_grasp.vision.cooccurrence import cell_integral, histogram, pair_offsets, window_intersection
from pbd_grasp.vision.events import turn_rad
from pbd_grasp.vision.pose import SilhouetteFit, pattern_search
from pbd_grasp.vision.scenes import SceneRenderer
from pbd_grasp.vocabulary import ObjectPlacement, TablePose

PARAMS = schema_of("object_recognizer").load()
TRAINING = load_node_params("rfch_training")
# A spread-out scene (no occlusion) at poses that are not training views (those lie on a 3 x 3 grid
# over the workspace at 4 rotations each).
SCENE = [ObjectPlacement("rice_box", TablePose(-0.2, 0.12, 0.4)),
         ObjectPlacement("zip_disc_box", TablePose(0.18, 0.15, 0.3)),
         ObjectPlacement("mug", TablePose(0.02, -0.12, 1.0)),
         ObjectPlacement("bottle", TablePose(0.25, -0.1, 0.0)),
         ObjectPlacement("orange", TablePose(-0.22, -0.14, 0.0))]


@pytest.fixture(scope="module")
def renderer():
    return SceneRenderer()


@pytest.fixture(scope="module")
def recognizer():
    return Recognizer(RfchModel.load(share_path(PARAMS["model_file"])))


def _by_name(detections):
    return {d.name: d for d in detections}


def test_table_view_agrees_with_the_camera(recognizer):
    """A table point's top-view pixel maps back to the same point, and the rectified image shows
    what the camera shows there."""
    view = recognizer.view
    point = np.array([[0.1, -0.05, 0.08]])
    assert np.allclose(view.pixel_to_table(view.project(point), 0.08), point[:, :2], atol=1e-9)
    with pytest.raises(ValueError, match="bad table view"):
        TableView(recognizer.model.camera, (0.1, -0.1), (-0.2, 0.2), 3.0)


def test_histogram_intersection_finds_a_pattern_window():
    """The window holding a learned label pattern scores 1, windows of other labels score ~0."""
    labels = np.zeros((64, 64), np.uint8)
    labels[32:48, 16:32] = (np.indices((16, 16)).sum(0) % 3 + 1).astype(np.uint8)
    offsets = pair_offsets(3, 4)
    mask = np.zeros_like(labels, bool)
    mask[32:48, 16:32] = True
    model = histogram(labels, mask, offsets, 4)
    bins = np.flatnonzero(model)
    bin_map = np.full(16, -1)
    bin_map[bins] = np.arange(len(bins))
    votes = window_intersection(cell_integral(labels, np.ones_like(mask), offsets, 4, 8, bin_map), 2,
                                np.arange(len(bins)), model[bins])
    assert np.unravel_index(np.argmax(votes), votes.shape) == (4, 2)
    assert votes.max() == pytest.approx(1.0)
    assert votes[0, 0] == 0.0


def test_silhouette_fit_recovers_the_pose_of_a_box_from_its_own_outline(renderer, recognizer):
    """Evidence = the rice box's predicted silhouette at a pose; the search from 2 cm and 10 deg away
    returns to that pose (the streak of a tall box far from the camera)."""
    points = renderer.shape_points("rice_box")
    truth = np.array([0.2, 0.2, 0.5])
    blank = SilhouetteFit(recognizer.view, points, np.zeros((1, 1), np.float32), (0, 0))
    hull = blank.hull_px(truth)
    evidence = -np.ones(recognizer.view.size[::-1], np.float32)
    cv2.fillConvexPoly(evidence, np.round(hull).astype(np.int32), 1.0)
    fit = SilhouetteFit(recognizer.view, points, evidence, (0, 0))
    found, _ = pattern_search(fit.score, truth + [0.02, -0.02, np.radians(10)], np.array([0.008, 0.008, 0.14]),
                              np.array([2e-4, 2e-4, 0.005]))
    assert np.hypot(*(found[:2] - truth[:2])) < 0.002
    assert abs(np.degrees(found[2] - truth[2])) < 2.0


def _assert_poses(found, scene, max_error_m=0.01, max_turn_deg=5.0):
    assert set(found) == {p.name for p in scene}
    for placement in scene:
        d = found[placement.name]
        error_m = np.hypot(d.pose.x - placement.pose.x, d.pose.y - placement.pose.y)
        assert error_m < max_error_m, f"{placement.name}: position error {error_m * 1000:.1f} mm"
        if d.phi_defined:
            turn = np.degrees(turn_rad(placement.pose.phi, d.pose.phi, d.phi_period_rad))
            assert turn < max_turn_deg, f"{placement.name}: rotation error {turn:.1f} deg"
    assert not found["bottle"].phi_defined and not found["orange"].phi_defined
    assert found["mug"].phi_defined and found["rice_box"].phi_defined and found["zip_disc_box"].phi_defined


def test_recognizes_all_five_and_their_poses(renderer, recognizer):
    _assert_poses(_by_name(recognizer.recognize(renderer.render(SCENE))), SCENE)


def test_partly_hidden_object_is_found_and_placed(renderer, recognizer):
    """The mug behind the rice box (seen from the camera) shows only part of itself: found and placed
    (its rotation is not checked: the box hides part of its top face, see the bench)."""
    scene = [ObjectPlacement("rice_box", TablePose(0.0, -0.05, 0.2)),
             ObjectPlacement("mug", TablePose(0.08, 0.09, 2.0))]
    visible = renderer.visible_fractions(scene)
    assert visible["rice_box"] == 1.0 and 0.3 < visible["mug"] < 0.9
    found = _by_name(recognizer.recognize(renderer.render(scene)))
    assert set(found) == {"rice_box", "mug"}
    mug = found["mug"]
    assert np.hypot(mug.pose.x - 0.08, mug.pose.y - 0.09) < 0.01


def test_absent_objects_are_not_reported(renderer, recognizer):
    scene = [SCENE[1], SCENE[4]]
    assert set(_by_name(recognizer.recognize(renderer.render(scene)))) == {"zip_disc_box", "orange"}


def test_which_moved_on_a_before_after_pair(renderer, recognizer):
    before = recognizer.recognize(renderer.render(SCENE))
    moved = TablePose(-0.05, 0.1, 0.0)
    after_scene = [p if p.name != "orange" else ObjectPlacement("orange", moved) for p in SCENE]
    event = which_moved(before, recognizer.recognize(renderer.render(after_scene)), PARAMS["min_move_m"],
                        np.radians(PARAMS["min_turn_deg"]))
    assert event is not None and event.object_name == "orange"
    assert np.hypot(event.to_pose.x - moved.x, event.to_pose.y - moved.y) < 0.02
    assert np.hypot(event.from_pose.x - SCENE[4].pose.x, event.from_pose.y - SCENE[4].pose.y) < 0.02
    assert which_moved(before, before) is None


def test_robust_to_a_lighting_change(renderer, recognizer):
    try:
        renderer.set_light(0.7)
        found = _by_name(recognizer.recognize(renderer.render(SCENE)))
    finally:
        renderer.set_light(1.0)
    _assert_poses(found, SCENE)


@pytest.mark.parametrize("image, message", [
    (np.zeros((0, 0, 3), np.uint8), "empty"),
    (np.zeros((240, 320, 3), np.uint8), r"\(240, 320, 3\) uint8, expected \(480, 640, 3\)"),
    (np.zeros((480, 640), np.uint8), "expected"),
    (np.zeros((480, 640, 3), np.float32), "float32"),
])
def test_bad_images_are_rejected_with_a_clear_error(recognizer, image, message):
    with pytest.raises(ValueError, match=message):
        recognizer.recognize(image)
