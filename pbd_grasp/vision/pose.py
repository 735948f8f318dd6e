"""Pose (x, y, phi) of a recognized object from its known shape and its top face.

Position: seen from the camera, an object covers in the top view of the table the convex hull of
the projections of its surface points (a point at height z appears where its camera ray meets the
table plane, TableView.project), so tall objects become long streaks whose length depends on where
they stand. The pose whose predicted silhouette covers the object's pixels and no table pixels is
found by a pattern search on an evidence map (+1 pixel of the object, 0 pixel of another object,
e.g. an occluder, -1 table).

Rotation: the top face at height h, resampled on the plane z = h (CameraModel.plane_patch), is an
undistorted image of the face wherever the object stands. In polar coordinates about the object's
axis a turn of the object is a circular shift along the angle axis: the views at every angle step
are compared at once by FFT cross-correlation with the trained top face (winner takes all).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import cv2
import numpy as np

from pbd_grasp.vision.camera import CameraModel, TableView

_SUBPIXEL = 4  # fractional bits of the rasterized silhouette's vertices


def parabola_peak(left: float, centre: float, right: float) -> float:
    """Offset in [-0.5, 0.5] of the vertex of the parabola through three equally spaced samples."""
    curvature = left - 2.0 * centre + right
    return 0.0 if curvature >= 0 else float(np.clip(0.5 * (left - right) / curvature, -0.5, 0.5))


class SilhouetteFit:
    """Agreement of an object's predicted top-view silhouette with an evidence map.

    view: the top view; points: (K, 3) surface points of the object in its own frame [m] (origin on
    the table below its axis, z up); evidence: (h, w) float32 crop of the top view starting at
    top-view pixel origin (u0, v0), +1 object / 0 unknown / -1 table.
    """

    def __init__(self, view: TableView, points: np.ndarray, evidence: np.ndarray, origin_px):
        self.evidence = evidence
        # TableView.project of a point (x, y, z) turned into the crop's pixels, split into the part
        # that moves with the pose: px = offset + scale * (x, y) * (1, -1) / res.
        scale = view.centre[2] / (view.centre[2] - points[:, 2])
        foot = view.centre[:2] * (1.0 - scale[:, None])
        self.offset = (np.c_[foot[:, 0] - view.x_min, view.y_max - foot[:, 1]] / view.res_m
                       - np.asarray(origin_px, float))
        self.scaled_xy = points[:, :2] * (scale / view.res_m)[:, None]  # (K, 2) [px] at pose (0, 0, 0)
        self.scale_px = scale / view.res_m  # (K,) [px / m] shift per metre of object motion
        self.scale_column = self.scale_px[:, None]  # (K, 1)

    def hull_px(self, pose) -> np.ndarray:
        """(n, 2) float32 convex hull [crop px] of the silhouette at pose (x [m], y [m], phi [rad])."""
        x, y, phi = pose
        c, s = np.cos(phi), np.sin(phi)
        # u = offset_u + sx c - sy s + k x;  v = offset_v - sx s - sy c - k y  (v points along -y)
        uv = self.offset + self.scaled_xy @ np.array([[c, -s], [-s, -c]]) + self.scale_column * np.array((x, -y))
        return cv2.convexHull(uv.astype(np.float32))[:, 0]

    def _coverage(self, pose) -> tuple[np.ndarray, tuple[slice, slice]]:
        """Anti-aliased silhouette coverage (uint8, 255 = fully inside) of the crop region it touches."""
        hull = self.hull_px(pose)
        h, w = self.evidence.shape
        u0, v0, du, dv = cv2.boundingRect(hull)  # integer box holding the float hull
        u0, v0 = max(u0 - 1, 0), max(v0 - 1, 0)
        u1, v1 = min(u0 + du + 3, w), min(v0 + dv + 3, h)
        if u1 <= u0 or v1 <= v0:
            return np.zeros((0, 0), np.uint8), (slice(0, 0), slice(0, 0))
        mask = np.zeros((v1 - v0, u1 - u0), np.uint8)  # anti-aliasing needs 8 bits
        cv2.fillConvexPoly(mask, np.round((hull - (u0, v0)) * (1 << _SUBPIXEL)).astype(np.int32), 255,
                           cv2.LINE_AA, _SUBPIXEL)
        return mask, (slice(v0, v1), slice(u0, u1))

    def score(self, pose) -> float:
        """Sum of the evidence under the silhouette at pose [px]."""
        coverage, region = self._coverage(pose)
        return float(np.vdot(coverage, self.evidence[region])) / 255.0

    def support(self, pose) -> float:
        """Sum of the evidence under the silhouette at pose / its area (anti-aliased edges): with a
        0/1 foreground mask as the evidence, the silhouette's share on the foreground in [0, 1]."""
        coverage, region = self._coverage(pose)
        area = float(coverage.sum(dtype=np.float64))
        return float(np.vdot(coverage, self.evidence[region])) / area if area > 0 else 0.0


def pattern_search(f: Callable[[np.ndarray], float], start: np.ndarray, steps: np.ndarray,
                   min_steps: np.ndarray) -> tuple[np.ndarray, float]:
    """Maximize f by compass search: try +- step along each coordinate, keep improvements, halve the
    steps when none improves, stop when all steps are below min_steps; f is evaluated once per point
    (about a fifth of the trials revisit one). Returns (argmax, max).

    The bookkeeping runs on Python floats (the same IEEE arithmetic as numpy's float64, without its
    per-call cost on 3-vectors); f gets each trial as a (3,) float64 array."""
    x, best = [float(v) for v in start], f(start)
    step, low = [float(v) for v in steps], [float(v) for v in min_steps]
    seen = {tuple(x): best}  # a step back after an improvement returns to a point already valued
    while any(s >= m for s, m in zip(step, low)):
        improved = False
        for i in [i for i, (s, m) in enumerate(zip(step, low)) if s >= m]:
            for sign in (1.0, -1.0):
                trial = list(x)
                trial[i] += sign * step[i]
                key = tuple(trial)
                value = seen[key] if key in seen else seen.setdefault(key, f(np.array(trial)))
                if value > best:
                    x, best, improved = trial, value, True
                    break
        if not improved:
            step = [s / 2 for s in step]
    return np.array(x), best


@dataclass(frozen=True)
class TopFace:
    """Polar image of an object's top face: height_m above the table, radius_m of the resampled
    disc, mm_per_px of the patch and features (A, R, 3) float32 (A angle steps over 360 deg from
    the +u axis towards +v, R radii; channels r, g and log intensity, each standardized)."""

    height_m: float
    radius_m: float
    mm_per_px: float
    features: np.ndarray

    @cached_property
    def spectrum(self) -> np.ndarray:
        """(A // 2 + 1, R, 3) complex conjugate of the features' FFT along the angle axis."""
        return np.conj(np.fft.rfft(self.features, axis=0))


def polar_features(patch: np.ndarray, radius_px: float, n_angles: int) -> np.ndarray:
    """(n, n, 3) float32 patch -> (n_angles, R, 3) standardized polar features about its centre:
    normalized colour r, g and log intensity (a global light change only shifts the latter).
    Computed channel by channel (numpy's loops over a last axis of 3 cost several times more)."""
    n = patch.shape[0]
    polar = cv2.warpPolar(patch, (int(np.ceil(radius_px)), n_angles), ((n - 1) / 2, (n - 1) / 2), radius_px,
                          cv2.WARP_POLAR_LINEAR | cv2.INTER_LINEAR)[:, 1:] + np.float32(1.0)
    total = cv2.transform(polar, np.ones((1, 3), np.float32))  # R + G + B
    red, green, _ = cv2.split(polar)
    channels = [red / total, green / total, cv2.log(total)]
    mean, std = cv2.meanStdDev(cv2.merge(channels))  # per channel, (3, 1) float64
    mean, std = mean.ravel().astype(np.float32), std.ravel().astype(np.float32) + np.float32(1e-6)
    return cv2.merge([(c - m) / d for c, m, d in zip(channels, mean, std)])


def top_face_patch(camera: CameraModel, image: np.ndarray, face: TopFace, x: float, y: float) -> np.ndarray:
    """The top face of an object standing at (x, y) [m]: (n, n, 3) float32 patch of its plane."""
    return camera.plane_patch(image, (x, y), face.height_m, face.radius_m, face.mm_per_px)


def top_face_rotation(face: TopFace, features: np.ndarray, near_rad: float | None = None,
                      within_rad: float = np.pi, period_rad: float = 2 * np.pi) -> tuple[float, float]:
    """Turn [rad] of observed polar features (A, R, 3) against the trained top face and the
    normalized correlation in [-1, 1] of the best turn (parabolic interpolation between steps);
    with near_rad, only turns within within_rad of it (modulo period_rad) are candidates.

    A turn by +phi about +z (counter-clockwise seen from above) moves the patch content by -phi in
    its angle, whose axis runs clockwise because v points along -y.
    """
    spectrum = np.fft.rfft(features, axis=0) * face.spectrum
    correlation = np.fft.irfft(spectrum, n=len(features), axis=0).sum(axis=(1, 2)) / face.features.size
    n = len(correlation)
    candidates = correlation
    if near_rad is not None:
        turns = -np.arange(n) * 2 * np.pi / n
        off = np.abs(np.mod(turns - near_rad + period_rad / 2, period_rad) - period_rad / 2)
        candidates = np.where(off <= within_rad, correlation, -np.inf)
    k = int(np.argmax(candidates))
    offset = parabola_peak(correlation[k - 1], correlation[k], correlation[(k + 1) % n])
    return float(-(k + offset) * 2 * np.pi / n), float(correlation[k])
