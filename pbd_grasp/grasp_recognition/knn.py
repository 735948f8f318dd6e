"""The grasp-type classifier `knn` (pbd_grasp.grasp_recognition.models): k nearest neighbours on the
same standardized features as `logistic`, in plain numpy.

The model keeps every training row: features (N, F) standardized by (mean, scale) (F,) and their
labels (N,) (indices into class_names). A feature vector's posterior is the share of each class among
its k nearest training rows (Euclidean, ties broken by the nearer row's class: 1e-6 of a vote per
rank). Saved as one .npz file (default: the package's models/grasp_classifier/knn.npz).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pbd_grasp.glove.hand_model import GRASP_NAMES, GRASP_TYPES
from pbd_grasp.grasp_recognition.classifier import (
    Prediction,
    check_features,
    open_model,
    prediction,
    standardization,
)
from pbd_grasp.grasp_recognition.features import FEATURE_NAMES
from pbd_grasp.infra.resources import share_path

K = 5


@dataclass(frozen=True)
class NearestNeighbours:
    """class_names (C,); mean, scale (F,); rows (N, F) standardized training features; labels (N,)
    indices into class_names; k: neighbours that vote."""

    class_names: tuple[str, ...]
    mean: np.ndarray
    scale: np.ndarray
    rows: np.ndarray
    labels: np.ndarray
    k: int = K

    DESCRIPTION = f"{K} nearest neighbours on the standardized features (votes as posteriors)"
    FILE_NAME = "knn.npz"

    def __post_init__(self):
        f = len(FEATURE_NAMES)
        n = len(self.labels)
        for name, shape in {"mean": (f,), "scale": (f,), "rows": (n, f)}.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"knn {name} has shape {np.shape(getattr(self, name))}, expected {shape}")
        if not 1 <= self.k <= n:
            raise ValueError(f"knn k must be within [1, {n}] (the training rows), got {self.k}")
        unknown = [c for c in self.class_names if c not in GRASP_TYPES]
        if unknown:
            raise ValueError(f"classifier knows unknown grasp types {unknown}")

    def predict_proba(self, features: np.ndarray) -> np.ndarray:
        """(N, C) class posteriors of (N, F) feature rows (or (C,) for one (F,) row)."""
        x = np.atleast_2d(np.asarray(features, dtype=float))
        z = (x - self.mean) / self.scale
        d2 = ((z[:, None, :] - self.rows[None, :, :]) ** 2).sum(axis=-1)
        nearest = np.argsort(d2, axis=1, kind="stable")[:, : self.k]
        votes = np.zeros((len(x), len(self.class_names)))
        weight = 1.0 - 1e-6 * np.arange(self.k)
        np.add.at(votes, (np.arange(len(x))[:, None], self.labels[nearest]), weight)
        p = votes / votes.sum(axis=1, keepdims=True)
        return p[0] if np.ndim(features) == 1 else p

    def predict(self, features: np.ndarray) -> Prediction:
        """Classify one (F,) feature vector. Raises ValueError on a wrong shape or non-finite values."""
        return prediction(self.class_names, self.predict_proba(check_features(features)))

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray, k: int = K) -> "NearestNeighbours":
        """Keep X (N, F) standardized and y (N,) indices into GRASP_NAMES."""
        mean, scale = standardization(x)
        return cls(GRASP_NAMES, mean, scale, (x - mean) / scale, np.asarray(y, dtype=int), min(k, len(y)))

    def save(self, path: str | Path) -> Path:
        """Write the model to `path` (.npz), creating the folder."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, class_names=np.array(self.class_names), feature_names=np.array(FEATURE_NAMES),
                 mean=self.mean, scale=self.scale, rows=self.rows, labels=self.labels, k=self.k)
        return path

    @classmethod
    def load(cls, path: str | Path | None = None) -> "NearestNeighbours":
        """Read a model written by `save` (default: the package's knn.npz)."""
        with open_model(path or share_path("models", "grasp_classifier", cls.FILE_NAME), "knn") as data:
            return cls(tuple(data["class_names"].tolist()), data["mean"], data["scale"], data["rows"],
                       data["labels"], int(data["k"]))
