"""Grasp-classifier models by name: the entry points of group `pbd_grasp.grasp_classifiers`
(pbd_grasp.infra.plugins). pbd_grasp declares `logistic` (multinomial logistic regression, the
default; classifier.GraspClassifier) and `knn` (k nearest neighbours; knn.NearestNeighbours).

A model class has a one-line `DESCRIPTION`, `FILE_NAME` (its trained file in the package's
models/grasp_classifier/), `fit(x, y)` (a classmethod: X (N, F), y (N,) indices into
glove.hand_model.GRASP_NAMES -> a model), `load(path=None)` (a classmethod; None = its package file),
and on the model `save(path)`, `predict(features) -> classifier.Prediction` and
`predict_proba(X) -> (N, C)`.
"""
from __future__ import annotations

from pathlib import Path

from pbd_grasp.infra import plugins
from pbd_grasp.infra.resources import share_path

GROUP = "pbd_grasp.grasp_classifiers"
DEFAULT_CLASSIFIER = "logistic"
KIND = "grasp classifier"
REQUIRED = ("DESCRIPTION", "FILE_NAME", "fit", "load", "save", "predict", "predict_proba")


def model_class(name: str) -> type:
    """The class of classifier `name` (PluginNotFound, a ValueError, naming the installed ones)."""
    return plugins.load(GROUP, name, KIND, REQUIRED)


def installed() -> list[str]:
    """The names of the installed classifiers, sorted."""
    return list(plugins.installed(GROUP))


def model_path(name: str) -> Path:
    """The package's trained file of classifier `name` (models/grasp_classifier/<FILE_NAME>)."""
    return share_path("models", "grasp_classifier", model_class(name).FILE_NAME)


def load(name: str = DEFAULT_CLASSIFIER, path: str | Path | None = None):
    """Classifier `name` read from `path` (default its package file)."""
    return model_class(name).load(path or model_path(name))


def add_classifier_argument(parser, **kwargs) -> None:
    """`--classifier NAME` (a classifier that loads, else exit 2 naming the installed ones)."""
    kwargs.setdefault("default", DEFAULT_CLASSIFIER)
    kwargs.setdefault("help", f"grasp classifier model (default {DEFAULT_CLASSIFIER}; installed: entry points of "
                              f"group {GROUP})")
    parser.add_argument("--classifier", type=plugins.argument(GROUP, KIND, REQUIRED), metavar="NAME", **kwargs)
