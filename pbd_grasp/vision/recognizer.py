"""Recognize the known objects in one table-camera image and estimate their (x, y, phi).

1. Resample the camera image to a top view of the table (TableView), label every pixel
   (receptive-field descriptors -> vocabulary) and mark the foreground (what differs from the
   empty table, after removing a global change of light).
2. RFCH: vote map per object = normalized histogram intersection of its co-occurrence histogram
   with every sliding window (pairs of foreground pixels); the best window above `min_score` is
   a detection.
3. Pose (pbd_grasp.vision.pose): the object's rotation from its top face, then (x, y[, phi]) from
   its predicted silhouette fitted to the evidence near the window (a silhouette that changes when
   the object turns is also probed at other rotations), then the top face again at the fitted
   position (within 5 deg of the silhouette's rotation when it turns). A detection needs a support
   of min_support (share of the silhouette on the foreground).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from pbd_grasp.vision import cooccurrence
from pbd_grasp.vision.camera import TableView
from pbd_grasp.vision.descriptors import receptive_field_responses
from pbd_grasp.vision.model import ObjectModel, RfchModel, RfchParams
from pbd_grasp.vision.pose import SilhouetteFit, pattern_search, polar_features, top_face_patch, top_face_rotation
from pbd_grasp.vocabulary import TablePose

_PLATEAU = 0.02         # windows within this intersection of the best belong to its plateau
# Silhouette search steps (x [m], y [m], phi [rad]): first, end of the coarse search from each
# start, last; starts (when the silhouette turns): the top face's rotation, then rotations over
# the period until one fits well.
_FIT_STEPS = np.array([0.008, 0.008, np.radians(8.0)])
_FIT_COARSE_STEPS = np.array([0.002, 0.002, np.radians(2.0)])
_FIT_MIN_STEPS = np.array([5e-4, 5e-4, np.radians(1.0)])
_FIT_STARTS = 4
_BLOB_STARTS = 3  # blobs of the object's pixels in its window that start a search
_GOOD_START = 0.9  # a start whose coarse fit has this support (share on the foreground) needs no other
_SILHOUETTE_AGREE = np.radians(5.0)  # top-face turns this near a turning silhouette's are candidates
_TURN_PROBES = 12  # rotations over the period at which a turning silhouette's fit is probed
_ROUND = 0.97  # outline area / area of the circle about the axis above which turning changes nothing
_GAIN_SAMPLE = 13       # every 13th top-view pixel estimates the change of light
_GAIN_OUTLIER = 3.0     # residuals beyond this many median residuals are objects, not light


@dataclass(frozen=True)
class Detection:
    """One recognized object: pose in the table frame (phi in [-period/2, period/2) where the
    period is the rotation after which the object looks the same, 0 = symmetric: phi
    meaningless), RFCH score in [0, 1], support in [0, 1]: the share of its fitted silhouette on
    the foreground (the object or what hides it, not the table)."""

    name: str
    pose: TablePose
    phi_period_rad: float
    score: float
    support: float

    @property
    def phi_defined(self) -> bool:
        """False for rotationally symmetric objects (phi_period_rad 0)."""
        return self.phi_period_rad > 0


def describe(top_view: np.ndarray, params: RfchParams) -> np.ndarray:
    """Receptive-field descriptors (h, w, D) of a (h, w, 3) float32 top view with RfchParams."""
    return receptive_field_responses(top_view, params.colour_sigma_px, params.gradient_sigmas_px,
                                     params.laplacian_sigmas_px)


class Background:
    """The empty table's top view (h, w, 3), prepared for foreground(): its log intensity (h, w),
    the planes r, g (each (h, w)) and two lighting regions (Otsu on its intensity: table, floor), in each of which
    a change of the lights changes the log intensity smoothly (a quadratic in u, v)."""

    def __init__(self, top_view: np.ndarray):
        self.log_total, self.chroma = _log_total_and_chroma(top_view)
        grey = cv2.normalize(self.log_total, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
        self.bright = cv2.threshold(grey, 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)[1].astype(bool)
        h, w = grey.shape
        v, u = (np.mgrid[0:h, 0:w] / max(h, w)).astype(np.float32)
        self.terms = [np.ones_like(u), u, v, u * u, u * v, v * v]  # quadratic in (u, v), each (h, w)
        self.samples = [np.flatnonzero(self.bright.ravel() == b)[::_GAIN_SAMPLE] for b in (True, False)]
        self.sample_terms = [np.stack([t.ravel()[i] for t in self.terms], axis=1) for i in self.samples]
        # per region its pixels (flat indices) and the terms there: a field is evaluated where it applies
        self.regions = [np.flatnonzero(self.bright.ravel() == b) for b in (True, False)]
        self.region_terms = [[t.ravel()[i] for t in self.terms] for i in self.regions]

    def light_change(self, change: np.ndarray) -> np.ndarray:
        """The smooth part (h, w) of an (h, w) change of log intensity: per region a quadratic fitted
        to every _GAIN_SAMPLE-th pixel, refitted twice without the outliers (objects)."""
        field = np.zeros(change.size, np.float32)
        for samples, basis, pixels, terms in zip(self.samples, self.sample_terms, self.regions, self.region_terms):
            if len(samples) < 2 * len(self.terms):
                continue
            values = change.ravel()[samples]
            keep = np.arange(len(samples))
            for _ in range(3):
                kept = basis.take(keep, axis=0)
                coef = np.linalg.solve(kept.T @ kept, kept.T @ values.take(keep))  # least squares
                residual = np.abs(values - basis @ coef)
                keep = np.flatnonzero(residual <= _GAIN_OUTLIER * _median(residual.take(keep)) + 1e-3)
            field[pixels] = sum(np.float32(c) * t for c, t in zip(coef, terms))
        return field.reshape(change.shape)


def _median(values: np.ndarray) -> np.floating:
    """np.median of a non-empty (n,) float array without NaN: the middle value, or the mean of the two
    middle values in the array's own type (its cost without np.median's checks)."""
    k = len(values) // 2
    if len(values) % 2:
        return np.partition(values, k)[k]
    low, high = np.partition(values, (k - 1, k))[k - 1:k + 1]
    return values.dtype.type((low + high) / 2)


def _log_total_and_chroma(top_view: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """(h, w) log(R + G + B + 3) and the (h, w) planes r, g of a (h, w, 3) top view."""
    rgb = top_view.astype(np.float32) + np.float32(1.0)
    total = cv2.transform(rgb, np.ones((1, 3), np.float32))
    red, green, _ = cv2.split(rgb)
    return cv2.log(total), (red / total, green / total)


def foreground(top_view: np.ndarray, background: Background, params: RfchParams) -> np.ndarray:
    """(h, w) bool: pixels of a (h, w, 3) top view whose log intensity (less the smooth change of a
    change of light, Background.light_change) or normalized colour r, g differs from the empty
    table's by more than foreground_log_intensity / foreground_chroma."""
    log_total, chroma = _log_total_and_chroma(top_view)
    change = log_total - background.log_total
    change -= background.light_change(change)
    colour = cv2.max(*(cv2.absdiff(c, b) for c, b in zip(chroma, background.chroma)))
    return (np.abs(change) > params.foreground_log_intensity) | (colour > params.foreground_chroma)


def silhouette_turns(points: np.ndarray) -> bool:
    """Whether turning an object with (K, 3) shape points [m] about its axis changes its silhouette:
    its outline seen from above is not (nearly) the circle about the axis through its farthest point."""
    outline = cv2.convexHull(points[:, :2].astype(np.float32))
    return cv2.contourArea(outline) < _ROUND * np.pi * float(np.hypot(points[:, 0], points[:, 1]).max()) ** 2


def wrap(phi: float, period: float) -> float:
    """phi [rad] into [-period/2, period/2) (unchanged for period 0)."""
    return float(np.mod(phi + period / 2, period) - period / 2) if period > 0 else phi


class Recognizer:
    """Runs a trained RfchModel on (H, W, 3) uint8 RGB images of the model's camera."""

    def __init__(self, model: RfchModel):
        self.model = model
        self.params = model.params
        self.view = TableView(model.camera, self.params.view_x_m, self.params.view_y_m,
                              self.params.view_mm_per_px)
        self.offsets = cooccurrence.pair_offsets(self.params.pair_distance_px, self.params.pair_directions)
        self.background = Background(model.background)
        # evidence of a foreground pixel per label: 1 if the label speaks for the object more than
        # for the table and for any other object, else 0 (another object's or unsure)
        weights = np.stack([o.label_weight for o in model.objects])
        self.own_label = {o.name: ((weights[i] > 0) & (weights[i] >= weights.max(axis=0))).astype(np.float32)
                          for i, o in enumerate(model.objects)}
        self.silhouette_turns = {o.name: silhouette_turns(o.shape_points) for o in model.objects}

    def check_image(self, image: np.ndarray) -> None:
        """Raise ValueError naming what is wrong unless image is (height, width, 3) uint8."""
        expected = (self.model.camera.height, self.model.camera.width, 3)
        if not isinstance(image, np.ndarray) or image.size == 0:
            raise ValueError("empty image")
        if image.dtype != np.uint8 or image.shape != expected:
            raise ValueError(f"image is {image.shape} {image.dtype}, expected {expected} uint8 RGB")

    def vote_maps(self, labels: np.ndarray, mask: np.ndarray) -> dict[str, np.ndarray]:
        """RFCH vote map of every object from the (h, w) labels of the (h, w) foreground mask,
        (Hc - k + 1, Wc - k + 1) indexed by window top-left cell."""
        n = self.model.vocabulary.size
        integral = cooccurrence.cell_integral(labels, mask, self.offsets, n, self.params.cell_px,
                                              self.model.bin_map)
        return {o.name: cooccurrence.window_intersection(integral, o.window_cells, o.bins, o.counts)
                for o in self.model.objects}

    def top_face_phi(self, obj: ObjectModel, image: np.ndarray, x: float, y: float,
                     near_rad: float | None = None) -> float:
        """Rotation [rad] of obj standing at (x, y) [m] from its top face in the camera image (with
        near_rad: the best within _SILHOUETTE_AGREE of it, modulo the object's period)."""
        face = obj.top_face
        patch = top_face_patch(self.model.camera, image, face, x, y)
        features = polar_features(patch, face.radius_m * 1000.0 / face.mm_per_px, len(face.features))
        return top_face_rotation(face, features, near_rad, _SILHOUETTE_AGREE, obj.phi_period_rad)[0]

    def starts(self, obj: ObjectModel, image: np.ndarray, evidence: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               origin: np.ndarray):
        """Start poses (x [m], y [m], phi [rad]) of the silhouette search, most likely first: the
        centroids of the largest blobs of the object's pixels in the window (lo, hi) of the
        evidence crop (whose top-left is top-view pixel origin), seen at half the object's height;
        per blob the top face's rotation, then rotations over the period if the silhouette turns."""
        inside = (evidence[lo[1]:hi[1], lo[0]:hi[0]] > 0).astype(np.uint8)
        count, _, stats, centroids = cv2.connectedComponentsWithStats(inside)
        order = np.argsort(-stats[1:, cv2.CC_STAT_AREA])[:_BLOB_STARTS] + 1
        centres = centroids[order] if count > 1 else [(hi - lo) / 2]
        height = float(obj.shape_points[:, 2].max())
        turns = list(np.arange(_FIT_STARTS) * obj.phi_period_rad / _FIT_STARTS) if self.silhouette_turns[obj.name] \
            else []
        for centre in centres:
            x, y = self.view.pixel_to_table(origin + lo + centre, height / 2)[0]
            first = [self.top_face_phi(obj, image, x, y)] if obj.top_face is not None else [] if turns else [0.0]
            for phi in first + turns:
                yield x, y, phi

    def fit(self, obj: ObjectModel, image: np.ndarray, labels: np.ndarray, mask: np.ndarray,
            window_px: tuple[np.ndarray, np.ndarray]) -> tuple[TablePose, float]:
        """Pose of obj and the support of its silhouette (its share on the foreground, in [0, 1]),
        from the window [top-view px] (top-left (u, v), bottom-right) where RFCH found it."""
        lo, hi = window_px
        margin = obj.window_cells * self.params.cell_px // 2
        size = np.array(labels.shape[::-1])
        lo, hi = np.clip(lo - margin, 0, size), np.clip(hi + margin, 0, size)
        crop = (slice(lo[1], hi[1]), slice(lo[0], hi[0]))
        evidence = np.where(mask[crop], self.own_label[obj.name][labels[crop]], np.float32(-1.0))
        silhouette = SilhouetteFit(self.view, obj.shape_points, evidence, lo)
        on_mask = SilhouetteFit(self.view, obj.shape_points, mask[crop].astype(np.float32), lo)
        free = (1, 1, self.silhouette_turns[obj.name])  # a zero step is never taken
        steps = _FIT_STEPS * free
        best = None
        for x, y, phi in self.starts(obj, image, evidence, window_px[0] - lo, window_px[1] - lo, lo):
            coarse = pattern_search(silhouette.score, np.array([x, y, phi]), steps, _FIT_COARSE_STEPS)
            best = coarse if best is None or coarse[1] > best[1] else best
            if on_mask.support(best[0]) >= _GOOD_START:
                break
        if self.silhouette_turns[obj.name]:
            best = self._other_turns(silhouette, best, obj.phi_period_rad, steps)
        (x, y, phi), _ = pattern_search(silhouette.score, best[0], _FIT_COARSE_STEPS / 2 * free, _FIT_MIN_STEPS)
        if obj.top_face is not None:  # the top face refines a turning silhouette's rotation
            near = phi if self.silhouette_turns[obj.name] else None
            phi = wrap(self.top_face_phi(obj, image, x, y, near), obj.phi_period_rad)
        else:
            phi = 0.0
        return TablePose(float(x), float(y), phi), on_mask.support((x, y, phi))

    @staticmethod
    def _other_turns(silhouette: SilhouetteFit, best: tuple[np.ndarray, float], period_rad: float,
                     steps: np.ndarray) -> tuple[np.ndarray, float]:
        """Probe the fitted position at _TURN_PROBES other rotations over the period; search from
        the best probe if it beats the fit (a small feature such as a mug's handle put on the wrong
        side costs little support but table evidence under it). Returns the better (pose, score)."""
        pose, score = best
        probes = [pose + (0.0, 0.0, k * period_rad / _TURN_PROBES) for k in range(1, _TURN_PROBES)]
        values = [silhouette.score(probe) for probe in probes]
        k = int(np.argmax(values))
        if values[k] <= score:
            return best
        other = pattern_search(silhouette.score, probes[k], steps, _FIT_COARSE_STEPS)
        return other if other[1] > score else best

    def recognize(self, image: np.ndarray) -> list[Detection]:
        """All objects found in one image, best RFCH score first. Raises ValueError on a bad image."""
        self.check_image(image)
        top = self.view.rectify(image)
        mask = foreground(top, self.background, self.params)
        labels = self.model.vocabulary.labels(describe(top, self.params))
        cell = self.params.cell_px
        detections = []
        for obj, votes in zip(self.model.objects, self.vote_maps(labels, mask).values()):
            score = float(votes.max())
            if score < self.params.min_score:
                continue
            # A window larger than the object holds all of it at several places: take the middle
            # of the connected plateau of best windows around the best one.
            plateau = (votes >= score - _PLATEAU).astype(np.uint8)
            _, components = cv2.connectedComponents(plateau)
            rows, cols = np.nonzero(components == components.flat[int(np.argmax(votes))])
            top_left = np.array([cols.mean(), rows.mean()]) * cell
            window = (np.round(top_left).astype(int), np.round(top_left).astype(int) + obj.window_cells * cell)
            pose, support = self.fit(obj, image, labels, mask, window)
            if support < self.params.min_support:
                continue
            detections.append(Detection(obj.name, pose, obj.phi_period_rad, score, support))
        return sorted(detections, key=lambda d: -d.score)
