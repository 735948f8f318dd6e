"""Train an RFCH model from rendered views of each object alone on the table.

`render(placements) -> (H, W, 3) uint8` draws the table with exactly the given objects (any other
object out of view); the camera model describes that image. Views: each object at a grid of
positions over the workspace (its streak in the top view grows with the distance from the camera)
and at several rotations over its phi period, seen in the top view of the table (TableView);
object pixels are the foreground against the empty table (recognizer.foreground). The histogram and the label weights
pool all views; the top face of a non-symmetric object is resampled once, at the table centre.
"""
from __future__ import annotations

from typing import Callable, Sequence

import cv2
import numpy as np

from pbd_grasp.vision import cooccurrence
from pbd_grasp.vision.camera import CameraModel, TableView
from pbd_grasp.vision.descriptors import Vocabulary
from pbd_grasp.vision.model import ObjectModel, RfchModel, RfchParams
from pbd_grasp.vision.pose import TopFace, polar_features
from pbd_grasp.vision.recognizer import Background, describe, foreground
from pbd_grasp.vocabulary import OBJECTS, SYMMETRIC_OBJECTS, ObjectPlacement, TablePose

Render = Callable[[list[ObjectPlacement]], np.ndarray]

_SAMPLES_PER_CLASS = 3000  # descriptors per object (and for the table) fed to k-means
_MIN_BIN_FRACTION = 1e-3   # histogram bins below this share of an object's pairs are dropped
_WEIGHT_CLIP = 3.0         # |log likelihood ratio| bound of the label weights


def phi_period_rad(name: str, params: RfchParams) -> float:
    """Rotation [rad] after which the object looks the same; 0 for the symmetric objects."""
    return 0.0 if name in SYMMETRIC_OBJECTS else float(np.radians(params.phi_period_deg.get(name, 360.0)))


def training_positions(x_range_m: Sequence[float], y_range_m: Sequence[float], grid) -> list[tuple[float, float]]:
    """(x, y) [m] of a grid of grid[0] x grid[1] positions spanning the workspace rectangle (one
    count of 1 puts that axis at the rectangle's middle)."""
    axes = [np.linspace(lo, hi, int(n)) if int(n) > 1 else np.array([(lo + hi) / 2])
            for (lo, hi), n in zip((x_range_m, y_range_m), grid)]
    return [(float(x), float(y)) for y in axes[1] for x in axes[0]]


# A top face's outline covers at least this share of the object's outline seen from above.
_TOP_FACE_MIN_AREA = 0.5


def top_face(camera: CameraModel, image: np.ndarray, points: np.ndarray, params: RfchParams) -> TopFace:
    """The polar top face of an object rendered at TablePose (0, 0, 0) with shape points (K, 3) [m]:
    the face at the height of the highest level of points whose outline covers at least half the
    object's outline seen from above (the box's top, not the small spout on it), disc radius
    top_face_radius_fraction of that level's farthest point from the axis."""
    def outline_area(xy: np.ndarray) -> float:
        return float(cv2.contourArea(cv2.convexHull(xy.astype(np.float32))))

    whole = outline_area(points[:, :2])
    for height in np.sort(np.unique(np.round(points[:, 2], 3)))[::-1]:
        level = np.abs(points[:, 2] - height) < 1e-3
        if level.sum() >= 3 and outline_area(points[level, :2]) >= _TOP_FACE_MIN_AREA * whole:
            break
    radius = params.top_face_radius_fraction * float(np.hypot(points[level, 0], points[level, 1]).max())
    height = float(points[level, 2].max())
    patch = camera.plane_patch(image, (0.0, 0.0), height, radius, params.top_face_mm_per_px)
    n_angles = int(round(360.0 / params.top_face_angle_step_deg))
    return TopFace(height, radius, params.top_face_mm_per_px,
                   polar_features(patch, radius * 1000.0 / params.top_face_mm_per_px, n_angles))


def train(render: Render, camera: CameraModel, params: RfchParams, shapes: dict[str, np.ndarray],
          positions: Sequence[tuple[float, float]], names: Sequence[str] = OBJECTS, seed: int = 0) -> RfchModel:
    """Render the views, fit the vocabulary, build each object's histogram, weights and top face.

    shapes: name -> (K, 3) surface points of the object in its frame [m] (SceneRenderer.shape_points);
    positions: (x, y) [m] where the views are rendered (training_positions).
    """
    rng = np.random.default_rng(seed)
    view = TableView(camera, params.view_x_m, params.view_y_m, params.view_mm_per_px)
    background = view.rectify(render([]))
    empty = Background(background)
    shots = {}  # name -> list of (descriptors (h, w, D), mask (h, w))
    faces = {}
    for name in names:
        period = phi_period_rad(name, params) or 2 * np.pi
        shots[name] = []
        for i, (x, y) in enumerate(positions):
            for k in range(params.training_rotations):
                phi = period * (k + i / len(positions)) / params.training_rotations
                image = view.rectify(render([ObjectPlacement(name, TablePose(x, y, phi))]))
                mask = foreground(image, empty, params)
                if mask.sum() < 20:
                    raise ValueError(f"object {name} is not visible in the camera image at ({x}, {y}) m")
                shots[name].append((describe(image, params), mask))
        if phi_period_rad(name, params) > 0:
            faces[name] = top_face(camera, render([ObjectPlacement(name, TablePose(0.0, 0.0, 0.0))]),
                                   shapes[name], params)

    empty_descriptors = describe(background, params)
    pools = [empty_descriptors.reshape(-1, empty_descriptors.shape[2])]
    pools += [np.concatenate([d[m] for d, m in shots[name]]) for name in names]
    samples = np.concatenate([p[rng.choice(len(p), min(len(p), _SAMPLES_PER_CLASS), replace=False)]
                              for p in pools])
    n_texture = len(params.gradient_sigmas_px) + len(params.laplacian_sigmas_px)
    weight = np.r_[1.0, 1.0, np.full(n_texture, params.texture_weight)]
    levels = np.r_[params.lut_levels_colour, params.lut_levels_colour, np.full(n_texture, params.lut_levels_texture)]
    vocab = Vocabulary.fit(samples, params.n_clusters, weight, levels, seed)
    n = vocab.size
    offsets = cooccurrence.pair_offsets(params.pair_distance_px, params.pair_directions)

    labelled = {name: [(vocab.labels(d), m) for d, m in shots[name]] for name in names}
    label_counts = {name: sum(np.bincount(lab[m], minlength=n) for lab, m in labelled[name]) for name in names}
    table_counts = np.bincount(vocab.labels(empty_descriptors).ravel(), minlength=n)
    histograms = {name: np.mean([cooccurrence.histogram(lab, m, offsets, n) for lab, m in labelled[name]], axis=0)
                  for name in names}
    used = {name: np.flatnonzero(h >= _MIN_BIN_FRACTION * h.sum()) for name, h in histograms.items()}
    all_bins = np.unique(np.concatenate(list(used.values())))
    bin_map = np.full(n * n, -1, np.int32)
    bin_map[all_bins] = np.arange(len(all_bins))

    objects = []
    for name in names:
        own = label_counts[name] / label_counts[name].sum()
        rest = table_counts / table_counts.sum() + sum(label_counts[o] / label_counts[o].sum()
                                                       for o in names if o != name)
        rest = rest / rest.sum()
        label_weight = np.clip(np.log((own + 1e-3) / (rest + 1e-3)), -_WEIGHT_CLIP, _WEIGHT_CLIP).astype(np.float32)
        footprint = max(max(np.ptp(us), np.ptp(vs)) + 1 for us, vs in (np.nonzero(m)[::-1] for _, m in labelled[name]))
        objects.append(ObjectModel(
            name=name, bins=bin_map[used[name]], counts=histograms[name][used[name]].astype(np.float32),
            window_cells=max(1, int(np.ceil(params.window_scale * footprint / params.cell_px))),
            label_weight=label_weight, shape_points=np.asarray(shapes[name], float), top_face=faces.get(name),
            phi_period_rad=phi_period_rad(name, params)))
    return RfchModel(params, camera, vocab, bin_map, np.round(background).astype(np.uint8), objects)
