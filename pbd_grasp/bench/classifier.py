"""Grasp recognition on held-out demonstrators: accuracy, confusion matrix, latency, variability sweep.

The main result evaluates the shipped model of the first --classifier (default logistic:
models/grasp_classifier/model.npz, trained on demonstrators 0..23) on demonstrators from 1000 on,
streamed sample by sample through the live segmenter; `side_by_side` gives every --classifier's held-out
accuracy and latency (segmenting the last sample + classifying) on the same segments. Also: replay
invariance (the same demonstrations with stamps stretched 0.5x / 2x), how well the segmented hold phase
matches the true grasp phase, trivial-cue baselines (object alone, duration alone: they must stay near
chance), and a sweep of the variability scale where each step trains and tests on its own population.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from pbd_grasp.glove.hand_model import GRASP_NAMES
from pbd_grasp.grasp_recognition import models
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import plugins, safefile

GOAL_ACCURACY = 0.97  # held-out accuracy over the ten grasp types
GOAL_LATENCY_MS = 10.0  # p99 of segmenting the demonstration's last sample + classifying [ms]


def add_arguments(parser) -> None:
    parser.add_argument("--test-demonstrators", type=_args.count(1, 10_000), default=10,
                        help="held-out demonstrators (default %(default)s)")
    parser.add_argument("--trials", type=_args.count(1, 1000), default=3, help="demonstrations per type and person")
    parser.add_argument("--seed", type=_args.seed, default=1, help="seed of the test plan")
    parser.add_argument("--classifier", nargs="+", type=plugins.argument(models.GROUP, models.KIND, models.REQUIRED),
                        default=None, metavar="NAME",
                        help="classifier models compared (default: every installed one, logistic first)")
    parser.add_argument("--model", default=None, help="model file of the first classifier (default: its package "
                                                      "file)")
    parser.add_argument("--scales", default="0.5,1,1.5,2,2.5,3",
                        help="variability scales of the sweep, comma separated ('' = no sweep)")
    parser.add_argument("--sweep-train-demonstrators", type=_args.count(1, 10_000), default=20)
    parser.add_argument("--sweep-test-demonstrators", type=_args.count(1, 10_000), default=8)
    parser.add_argument("--sweep-trials", type=_args.count(1, 1000), default=2)
    parser.add_argument("--png", default="out/bench/classifier_confusion.png",
                        help="confusion-matrix image ('' = none)")


def _percentiles_ms(values_s) -> dict:
    v = np.asarray(values_s) * 1e3
    return {"p50": float(np.percentile(v, 50)), "p99": float(np.percentile(v, 99)),
            "max": float(v.max()), "mean": float(v.mean())}


def _held_out(model, specs, variability, config, segments: list) -> dict:
    """Stream every spec; time the sample that ends each demonstration (segment + classify). Appends
    (features, true class index, segmenting time [s]) of every segmented demonstration to `segments`."""
    from pbd_grasp.grasp_recognition.segmentation import GraspSegmenter
    from pbd_grasp.grasp_recognition.training import generate

    truth, predicted, latency_s, per_sample_s, overlap, failures = [], [], [], [], [], 0
    for spec in specs:
        demo = generate(spec, variability)
        segmenter = GraspSegmenter(config)
        found = []
        for t, q, quat in zip(demo.time_s, demo.joint_rad, demo.wrist_quat_xyzw):
            start = time.perf_counter()
            segment = segmenter.push(float(t), q, quat)
            pushed = time.perf_counter()
            if segment is not None:
                prediction = model.predict(segment.features)
                latency_s.append(time.perf_counter() - start)
                found.append((segment, prediction, pushed - start))
            else:
                per_sample_s.append(pushed - start)
        if len(found) != 1:
            failures += 1
            continue
        segment, prediction, push_s = found[0]
        segments.append((segment.features, GRASP_NAMES.index(spec.grasp_type), push_s))
        truth.append(GRASP_NAMES.index(spec.grasp_type))
        predicted.append(GRASP_NAMES.index(prediction.grasp_type))
        common = min(segment.grasp_end_s, demo.grasp_end_s) - max(segment.grasp_start_s, demo.grasp_start_s)
        union = max(segment.grasp_end_s, demo.grasp_end_s) - min(segment.grasp_start_s, demo.grasp_start_s)
        overlap.append(max(common, 0.0) / union)
    truth, predicted = np.asarray(truth), np.asarray(predicted)
    confusion = np.zeros((len(GRASP_NAMES), len(GRASP_NAMES)), dtype=int)
    np.add.at(confusion, (truth, predicted), 1)
    per_class = {g: float(confusion[i, i] / max(confusion[i].sum(), 1)) for i, g in enumerate(GRASP_NAMES)}
    return {"accuracy": float(np.mean(truth == predicted)) if len(truth) else 0.0,
            "per_class_accuracy": per_class, "confusion_matrix": confusion.tolist(),
            "demonstrations": len(specs), "unsegmented": failures,
            "hold_phase_iou_with_truth": {"mean": float(np.mean(overlap)), "min": float(np.min(overlap))},
            "latency_ms_per_demonstration": _percentiles_ms(latency_s),
            "per_sample_us_p99": float(np.percentile(per_sample_s, 99) * 1e6)}


def _side_by_side(names, first, segments) -> dict:
    """Held-out accuracy and latency [ms] (the first model's segmenting time of each demonstration plus
    this model's classification) of each classifier in `names` (its package model; `first` is the
    first's model) on the same `segments`."""
    out = {}
    for name in names:
        model = first if name == names[0] else models.load(name)
        right, latency_s = 0, []
        for features, truth, push_s in segments:
            start = time.perf_counter()
            guess = model.predict(features)
            latency_s.append(push_s + time.perf_counter() - start)
            right += GRASP_NAMES.index(guess.grasp_type) == truth
        ms = _percentiles_ms(latency_s)
        out[name] = {"description": models.model_class(name).DESCRIPTION,
                     "accuracy": right / len(segments) if segments else 0.0,
                     "latency_ms_p50": ms["p50"], "latency_ms_p99": ms["p99"], "demonstrations": len(segments)}
    return out


def _replay_invariance(model, specs, variability, config) -> dict:
    """Share of demonstrations classified identically with stamps x0.5 and x2 (= played 2x / 0.5x)."""
    from pbd_grasp.grasp_recognition.training import generate, segment_stream

    same = 0
    for spec in specs:
        demo = generate(spec, variability)
        labels = {tuple(model.predict(s.features).grasp_type for s in segment_stream(demo, config, k))
                  for k in (1.0, 0.5, 2.0)}
        same += len(labels) == 1
    return {"demonstrations": len(specs), "same_result_at_0.5x_1x_2x": same / max(len(specs), 1)}


def _trivial_cues(train, test) -> dict:
    """Accuracy of classifiers that see only the object or only the duration (chance = 0.1)."""
    from sklearn.linear_model import LogisticRegression

    (y, dur, obj), (yt, dur_t, obj_t) = train, test
    eye = np.eye(5)
    out = {}
    for name, a, b in (("object_only", eye[obj], eye[obj_t]),
                       ("duration_only", dur[:, None], dur_t[:, None])):
        clf = LogisticRegression(max_iter=1000).fit(a, y)
        out[name] = float(np.mean(clf.predict(b) == yt))
    return out


def _save_png(confusion, accuracy, path: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    m = np.asarray(confusion)
    ax.imshow(m, cmap="Blues")
    for (i, j), n in np.ndenumerate(m):
        if n:
            ax.text(j, i, str(n), ha="center", va="center", color="white" if n > m.max() / 2 else "black")
    ax.set_xticks(range(len(GRASP_NAMES)), GRASP_NAMES, rotation=60, ha="right")
    ax.set_yticks(range(len(GRASP_NAMES)), GRASP_NAMES)
    ax.set_xlabel("recognized")
    ax.set_ylabel("demonstrated")
    ax.set_title(f"Grasp recognition, held-out demonstrators: {100 * accuracy:.1f} %")
    fig.tight_layout()
    safefile.figure(fig, path, dpi=100)
    plt.close(fig)
    return str(path)


def run(args) -> dict:
    from pbd_grasp.glove.demonstrator import Variability
    from pbd_grasp.grasp_recognition import TEST_DEMONSTRATOR_START
    from pbd_grasp.grasp_recognition.segmentation import SegmenterConfig
    from pbd_grasp.grasp_recognition.training import build_dataset, fit, plan_demonstrations

    started = time.perf_counter()
    names = args.classifier or sorted(models.installed(), key=lambda n: n != models.DEFAULT_CLASSIFIER)
    variability, config = Variability.default(), SegmenterConfig.default()
    model = models.load(names[0], args.model)
    test_people = range(TEST_DEMONSTRATOR_START, TEST_DEMONSTRATOR_START + args.test_demonstrators)
    specs = plan_demonstrations(test_people, args.trials, args.seed)
    segments: list = []
    result = {"classifier": names[0], "held_out": _held_out(model, specs, variability, config, segments),
              "class_names": list(GRASP_NAMES),
              "replay": _replay_invariance(model, specs[:: max(len(specs) // 20, 1)], variability, config)}
    result["accuracy"] = result["held_out"]["accuracy"]
    result["latency_ms_p99"] = result["held_out"]["latency_ms_per_demonstration"]["p99"]
    for key, goal, met in (("accuracy", GOAL_ACCURACY, result["accuracy"] >= GOAL_ACCURACY),
                           ("latency_ms_p99", GOAL_LATENCY_MS, result["latency_ms_p99"] <= GOAL_LATENCY_MS)):
        result[f"{key}_goal"], result[f"{key}_met"] = goal, met
    result["side_by_side"] = _side_by_side(names, model, segments)
    sweep = []
    for scale in [float(s) for s in args.scales.split(",") if s.strip()]:
        var = variability.scaled(scale)
        train = build_dataset(plan_demonstrations(range(args.sweep_train_demonstrators),
                                                  args.sweep_trials, args.seed + 100), var, config)
        test = build_dataset(plan_demonstrations(
            range(TEST_DEMONSTRATOR_START, TEST_DEMONSTRATOR_START + args.sweep_test_demonstrators),
            args.sweep_trials, args.seed + 200), var, config)
        clf = fit(train[0], train[1], names[0])
        step = {"scale": scale, "accuracy": float(np.mean(clf.predict_proba(test[0]).argmax(1) == test[1])),
                "train": len(train[1]), "test": len(test[1]), "unsegmented": train[4] + test[4]}
        if scale == 1.0:
            result["trivial_cues"] = _trivial_cues(train[1:4], test[1:4])
        sweep.append(step)
    result["variability_sweep"] = sweep
    if args.png:
        result["confusion_png"] = _save_png(result["held_out"]["confusion_matrix"], result["accuracy"],
                                            Path(args.png))
    result["wall_time_s"] = time.perf_counter() - started
    return result
