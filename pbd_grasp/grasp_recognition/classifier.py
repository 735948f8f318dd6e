"""The grasp-type classifier `logistic` (the default model; pbd_grasp.grasp_recognition.models):
multinomial logistic regression on standardized features.

Inference is plain numpy (softmax of W z + b with z = (x - mean) / scale), so nodes need no
scikit-learn; `fit` fits it with scikit-learn (`pbd_grasp.grasp_recognition.training` makes the data)
and `save` writes the arrays in one .npz file (default: the package's models/grasp_classifier/model.npz).
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pbd_grasp.glove.hand_model import GRASP_NAMES, GRASP_TYPES
from pbd_grasp.grasp_recognition.features import FEATURE_NAMES
from pbd_grasp.infra import safefile
from pbd_grasp.infra.resources import share_path


def default_model_path() -> Path:
    """models/grasp_classifier/model.npz of the package."""
    return share_path("models", "grasp_classifier", "model.npz")


@dataclass(frozen=True)
class Prediction:
    """grasp_type, its Cutkosky number, confidence = its posterior [0, 1]; scores (C,) per class."""

    grasp_type: str
    cutkosky_number: int
    confidence: float
    class_names: tuple[str, ...]
    scores: np.ndarray


def standardization(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mean, scale) (F,) of feature rows X (N, F); a constant feature gets scale 1."""
    mean, std = x.mean(axis=0), x.std(axis=0)
    return mean, np.where(std > 1e-9, std, 1.0)


def prediction(class_names: tuple[str, ...], p: np.ndarray) -> Prediction:
    """The Prediction of posteriors p (C,) over class_names."""
    k = int(np.argmax(p))
    name = class_names[k]
    return Prediction(grasp_type=name, cutkosky_number=GRASP_TYPES[name], confidence=float(p[k]),
                      class_names=class_names, scores=p)


def check_features(features) -> np.ndarray:
    """One (F,) feature vector as floats; ValueError on a wrong shape or non-finite values."""
    x = np.asarray(features, dtype=float)
    if x.shape != (len(FEATURE_NAMES),) or not np.all(np.isfinite(x)):
        raise ValueError(f"features must be {len(FEATURE_NAMES)} finite values, got shape {x.shape}")
    return x


@dataclass(frozen=True)
class GraspClassifier:
    """class_names (C,); mean, scale: (F,) feature standardization; coef (C, F); intercept (C,)."""

    DESCRIPTION = "multinomial logistic regression on the standardized features (the default)"
    FILE_NAME = "model.npz"

    class_names: tuple[str, ...]
    mean: np.ndarray
    scale: np.ndarray
    coef: np.ndarray
    intercept: np.ndarray

    def __post_init__(self):
        c, f = len(self.class_names), len(FEATURE_NAMES)
        shapes = {"mean": (f,), "scale": (f,), "coef": (c, f), "intercept": (c,)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"classifier {name} has shape {np.shape(getattr(self, name))}, "
                                 f"expected {shape}")
        unknown = [n for n in self.class_names if n not in GRASP_TYPES]
        if unknown:
            raise ValueError(f"classifier knows unknown grasp types {unknown}")

    def predict_proba(self, features: np.ndarray) -> np.ndarray:
        """(N, C) class posteriors of (N, F) feature rows (or (C,) for one (F,) row)."""
        x = np.asarray(features, dtype=float)
        logits = ((x - self.mean) / self.scale) @ self.coef.T + self.intercept
        logits = logits - logits.max(axis=-1, keepdims=True)
        p = np.exp(logits)
        return p / p.sum(axis=-1, keepdims=True)

    def predict(self, features: np.ndarray) -> Prediction:
        """Classify one (F,) feature vector. Raises ValueError on a wrong shape or non-finite values."""
        return prediction(self.class_names, self.predict_proba(check_features(features)))

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray, c: float = 1.0) -> "GraspClassifier":
        """Fit on X (N, F), y (N,) indices into GRASP_NAMES (L2, inverse strength `c`)."""
        from sklearn.linear_model import LogisticRegression

        mean, scale = standardization(x)
        model = LogisticRegression(C=c, max_iter=2000).fit((x - mean) / scale, y)
        coef = np.zeros((len(GRASP_NAMES), x.shape[1]))
        intercept = np.full(len(GRASP_NAMES), -1e3)  # a class absent from training is never predicted
        coef[model.classes_] = model.coef_
        intercept[model.classes_] = model.intercept_
        return cls(class_names=GRASP_NAMES, mean=mean, scale=scale, coef=coef, intercept=intercept)

    def save(self, path: str | Path) -> Path:
        """Write the model to `path` (.npz), creating the folder."""
        return safefile.npz(path, dict(class_names=np.array(self.class_names), feature_names=np.array(FEATURE_NAMES),
                                       mean=self.mean, scale=self.scale, coef=self.coef, intercept=self.intercept))

    @classmethod
    def load(cls, path: str | Path | None = None) -> "GraspClassifier":
        """Read a model written by `save` (default: the package model).

        Raises FileNotFoundError with the command that creates it, ValueError if its features differ
        from this code's FEATURE_NAMES (retrain).
        """
        with open_model(path or default_model_path(), "logistic") as data:
            return cls(class_names=tuple(data["class_names"].tolist()), mean=data["mean"],
                       scale=data["scale"], coef=data["coef"], intercept=data["intercept"])


@contextmanager
def open_model(path: str | Path, name: str):
    """The arrays of a model file of classifier `name`, checked to exist and to have this code's
    FEATURE_NAMES (FileNotFoundError / ValueError with the command that (re)creates it)."""
    path = Path(path)
    retrain = f"`pbd-grasp train-grasps --classifier {name}`"
    if not path.is_file():
        raise FileNotFoundError(f"no grasp classifier model at {path}; create it with {retrain}")
    with np.load(path, allow_pickle=False) as data:
        if tuple(data["feature_names"].tolist()) != FEATURE_NAMES:
            raise ValueError(f"{path} was trained on other features; retrain with {retrain}")
        yield data
