"""Training and evaluation data for the grasp classifier: generated demonstrations, segmented live.

Each demonstration is streamed sample by sample through the same `GraspSegmenter` the node uses, so
training, benchmark and node see identical features. A demonstration plan draws, for every
(demonstrator, grasp type, trial), an object uniformly from all five and random start/goal poses on
the table: neither the object nor the duration tells the grasp type.

Default split (config-free, so results are comparable): training demonstrators 0..N-1, held-out test
demonstrators from 1000 on.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pbd_grasp.glove.demonstration import Demonstration, generate_demonstration
from pbd_grasp.glove.demonstrator import Variability
from pbd_grasp.glove.hand_model import GRASP_NAMES
from pbd_grasp.grasp_recognition import TEST_DEMONSTRATOR_START, TRAIN_DEMONSTRATORS, TRAIN_SEED, TRAIN_TRIALS
from pbd_grasp.grasp_recognition.models import DEFAULT_CLASSIFIER, model_class
from pbd_grasp.grasp_recognition.segmentation import GraspSegmenter, Segment, SegmenterConfig
from pbd_grasp.vocabulary import OBJECTS, TablePose

_TABLE_HALF_M = 0.25  # start and goal poses are drawn within +-this of the table centre [m]


@dataclass(frozen=True)
class DemoSpec:
    """Arguments of one generated demonstration."""

    grasp_type: str
    object_name: str
    from_pose: TablePose
    to_pose: TablePose
    demonstrator: int
    seed: int


def plan_demonstrations(demonstrators, trials_per_type: int, seed: int = 0) -> list[DemoSpec]:
    """Specs for every demonstrator x grasp type x trial, objects and poses drawn from `seed`."""
    rng = np.random.default_rng(seed)
    specs = []
    for who in demonstrators:
        for grasp in GRASP_NAMES:
            for _ in range(trials_per_type):
                a, b = rng.uniform(-_TABLE_HALF_M, _TABLE_HALF_M, (2, 2))
                phi = rng.uniform(-np.pi, np.pi, 2)
                specs.append(DemoSpec(grasp, OBJECTS[rng.integers(len(OBJECTS))],
                                      TablePose(a[0], a[1], phi[0]), TablePose(b[0], b[1], phi[1]),
                                      int(who), int(rng.integers(2**31))))
    return specs


def generate(spec: DemoSpec, variability: Variability) -> Demonstration:
    """The demonstration of `spec`."""
    return generate_demonstration(spec.grasp_type, spec.object_name, spec.from_pose, spec.to_pose,
                                  spec.demonstrator, spec.seed, variability)


def segment_stream(demo: Demonstration, config: SegmenterConfig, time_scale: float = 1.0) -> list[Segment]:
    """Stream `demo` sample by sample through a fresh segmenter; stamps are multiplied by
    `time_scale` (2 = played at half speed). Returns every segment found (normally one)."""
    segmenter = GraspSegmenter(config)
    segments = []
    for t, q, quat in zip(demo.time_s * time_scale, demo.joint_rad, demo.wrist_quat_xyzw):
        seg = segmenter.push(float(t), q, quat)
        if seg is not None:
            segments.append(seg)
    return segments


def build_dataset(specs, variability: Variability, config: SegmenterConfig):
    """Features of every spec's demonstration. Returns X (N, F), y (N,) class indices into
    GRASP_NAMES, durations_s (N,), objects (N,) and the number of demonstrations that did not
    yield exactly one segment (left out)."""
    rows, labels, durations, objects, failures = [], [], [], [], 0
    for spec in specs:
        demo = generate(spec, variability)
        segments = segment_stream(demo, config)
        if len(segments) != 1:
            failures += 1
            continue
        rows.append(segments[0].features)
        labels.append(GRASP_NAMES.index(spec.grasp_type))
        durations.append(demo.duration_s)
        objects.append(OBJECTS.index(spec.object_name))
    return (np.asarray(rows), np.asarray(labels), np.asarray(durations), np.asarray(objects),
            failures)


def fit(x: np.ndarray, y: np.ndarray, classifier: str = DEFAULT_CLASSIFIER):
    """Fit classifier `classifier` (pbd_grasp.grasp_recognition.models) on X (N, F), y (N,)."""
    return model_class(classifier).fit(x, y)


__all__ = ["TEST_DEMONSTRATOR_START", "TRAIN_DEMONSTRATORS", "TRAIN_SEED", "TRAIN_TRIALS"]


def train_model(variability: Variability, config: SegmenterConfig,
                demonstrators: int = TRAIN_DEMONSTRATORS, trials: int = TRAIN_TRIALS,
                seed: int = TRAIN_SEED, classifier: str = DEFAULT_CLASSIFIER) -> tuple[object, dict]:
    """Generate, segment and fit classifier `classifier`. Returns the model and a summary (counts,
    training accuracy)."""
    x, y, _, _, failures = build_dataset(plan_demonstrations(range(demonstrators), trials, seed),
                                         variability, config)
    if len(y) == 0:
        raise ValueError("no demonstration was segmented; check the segmentation parameters")
    model = fit(x, y, classifier)
    accuracy = float(np.mean(model.predict_proba(x).argmax(axis=1) == y))
    return model, {"classifier": classifier, "demonstrators": demonstrators, "trials_per_type": trials, "seed": seed,
                   "demonstrations": len(y), "unsegmented": failures, "train_accuracy": accuracy}
