"""The trained RFCH model: parameters, vocabulary, per-object histograms, shapes and top faces; npz storage."""
from __future__ import annotations

import dataclasses
import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from pbd_grasp.infra import safefile
from pbd_grasp.vision.camera import CameraModel
from pbd_grasp.vision.descriptors import Vocabulary
from pbd_grasp.vision.pose import TopFace

FORMAT_VERSION = 2


@dataclass(frozen=True)
class RfchParams:
    """Parameters of training and recognition (config/rfch_training.yaml). Pixel sizes are
    in the top view of the table (TableView) at `view_mm_per_px`."""

    view_x_m: tuple[float, ...] = (-0.5, 0.5)
    view_y_m: tuple[float, ...] = (-0.35, 0.85)
    view_mm_per_px: float = 3.5
    n_clusters: int = 48
    colour_sigma_px: float = 1.0
    gradient_sigmas_px: tuple[float, ...] = (1.0,)
    laplacian_sigmas_px: tuple[float, ...] = (2.0,)
    texture_weight: float = 0.5
    lut_levels_colour: int = 32
    lut_levels_texture: int = 10
    pair_distance_px: float = 5.0
    pair_directions: int = 4
    cell_px: int = 8
    window_scale: float = 1.0
    min_score: float = 0.25
    phi_period_deg: dict = field(default_factory=lambda: {"rice_box": 180.0, "zip_disc_box": 90.0,
                                                          "mug": 360.0})
    training_grid: tuple[float, ...] = (3.0, 3.0)
    training_rotations: int = 4
    foreground_log_intensity: float = 0.12
    foreground_chroma: float = 0.02
    min_support: float = 0.6
    top_face_mm_per_px: float = 1.5
    top_face_radius_fraction: float = 0.9
    top_face_angle_step_deg: float = 1.0

    @classmethod
    def from_dict(cls, values: dict) -> "RfchParams":
        """From a parameter dict (unknown keys ignored, so the node's other parameters may be in it).

        Raises ValueError naming a value out of range."""
        known = {f.name: f for f in fields(cls)}
        kwargs = {}
        for key, value in values.items():
            if key not in known:
                continue
            default = known[key].default
            if isinstance(default, tuple):
                kwargs[key] = tuple(float(v) for v in value)
            elif known[key].default_factory is not dataclasses.MISSING:
                kwargs[key] = {str(k): float(v) for k, v in dict(value).items()}
            else:
                kwargs[key] = type(default)(value)
        params = cls(**kwargs)
        for name in ("view_mm_per_px", "n_clusters", "pair_distance_px", "pair_directions", "cell_px",
                     "window_scale", "training_rotations", "top_face_mm_per_px", "top_face_radius_fraction",
                     "top_face_angle_step_deg"):
            if getattr(params, name) <= 0:
                raise ValueError(f"RFCH parameter {name} must be > 0, got {getattr(params, name)}")
        if params.n_clusters > 255:
            raise ValueError(f"n_clusters must be <= 255, got {params.n_clusters}")
        if len(params.training_grid) != 2 or min(params.training_grid) < 1:
            raise ValueError(f"training_grid must be two counts >= 1 (x, y), got {params.training_grid}")
        return params


@dataclass
class ObjectModel:
    """What the recognizer knows of one object.

    bins: (n,) compact co-occurrence bins of its histogram; counts: (n,) mean pair counts there;
    window_cells: side of its search window [cells]; label_weight: (N,) log likelihood ratio
    object / rest of the scene per cluster label; shape_points: (K, 3) surface points [m] in the
    object's frame (origin on the table below its axis, z up: TablePose (0, 0, 0)), whose convex hull
    is the object's silhouette; top_face: its polar top-face image (None for the symmetric objects);
    phi_period_rad: rotation after which the object looks the same (2 pi, pi for a box, 0 =
    symmetric: phi undefined).
    """

    name: str
    bins: np.ndarray
    counts: np.ndarray
    window_cells: int
    label_weight: np.ndarray
    shape_points: np.ndarray
    top_face: TopFace | None
    phi_period_rad: float


@dataclass
class RfchModel:
    """Parameters, camera, vocabulary, compact-bin map (N*N,) int32, the empty table's top view
    background (h, w, 3) uint8 and the object models."""

    params: RfchParams
    camera: CameraModel
    vocabulary: Vocabulary
    bin_map: np.ndarray
    background: np.ndarray
    objects: list[ObjectModel] = field(default_factory=list)

    def save(self, path: str | Path) -> None:
        """Write one compressed .npz (the lookup table is rebuilt at load, so it stays small)."""
        arrays = {"meta": np.array(json.dumps({
            "version": FORMAT_VERSION, "params": asdict(self.params),
            "camera": {"width": self.camera.width, "height": self.camera.height},
            "objects": [{"name": o.name, "window_cells": o.window_cells, "phi_period_rad": o.phi_period_rad,
                         "top_face": None if o.top_face is None else
                         {"height_m": o.top_face.height_m, "radius_m": o.top_face.radius_m,
                          "mm_per_px": o.top_face.mm_per_px}} for o in self.objects]}))}
        arrays["camera_K"] = self.camera.K
        arrays["camera_pose"] = self.camera.table_from_camera
        for key in ("centres", "mean", "scale", "weight", "lo", "hi", "levels"):
            arrays[f"vocab_{key}"] = getattr(self.vocabulary, key)
        arrays["bin_map"] = self.bin_map
        arrays["background"] = self.background
        for i, o in enumerate(self.objects):
            arrays[f"obj{i}_bins"] = o.bins
            arrays[f"obj{i}_counts"] = o.counts.astype(np.float32)
            arrays[f"obj{i}_label_weight"] = o.label_weight.astype(np.float32)
            arrays[f"obj{i}_shape_points"] = o.shape_points
            if o.top_face is not None:
                arrays[f"obj{i}_top_face"] = o.top_face.features.astype(np.float16)
        safefile.npz(path, arrays, compressed=True)

    @classmethod
    def load(cls, path: str | Path) -> "RfchModel":
        """Read a model written by save(). Raises ValueError on a file of another format version."""
        with np.load(path) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("version") != FORMAT_VERSION:
                raise ValueError(f"{path}: RFCH model format {meta.get('version')}, expected "
                                 f"{FORMAT_VERSION}; run `pbd-grasp train-vision`")
            params = RfchParams.from_dict(meta["params"])
            camera = CameraModel(data["camera_K"], meta["camera"]["width"], meta["camera"]["height"],
                                 data["camera_pose"])
            vocab = Vocabulary(*(data[f"vocab_{k}"] for k in
                                 ("centres", "mean", "scale", "weight", "lo", "hi", "levels")),
                               lut=np.zeros(0, np.uint8))
            vocab.lut = vocab.build_lut()
            objects = [ObjectModel(o["name"], data[f"obj{i}_bins"], data[f"obj{i}_counts"], o["window_cells"],
                                   data[f"obj{i}_label_weight"], data[f"obj{i}_shape_points"],
                                   None if o["top_face"] is None else
                                   TopFace(features=data[f"obj{i}_top_face"].astype(np.float32), **o["top_face"]),
                                   o["phi_period_rad"]) for i, o in enumerate(meta["objects"])]
            return cls(params, camera, vocab, data["bin_map"], data["background"], objects)
