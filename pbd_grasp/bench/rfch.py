"""RFCH object recognition and pose on freshly rendered scenes: recognition, pose error, which-moved, time.

Scenes: random subsets of the five objects at random poses in the workspace (close neighbours
partly occlude each other), rendered by the HandSimulator; the model is the stored one (or
--model). Per scene one object is then moved and the before/after pair tells which one moved.
Each object's visible share of its pixels (segmentation renders) splits the results: the goals
hold for objects at least --min-visible visible (a fully hidden object cannot be seen); the
others are counted apart. A frame's time is the median of --repeats recognitions of it (wall and
process CPU time), so that a stall of the shared machine does not count as a slow frame. The goal
is per frame on one core: OpenCV runs single-threaded here (--threads 1), as on a node that shares
the machine.
Goals (each a key with `_goal` and `_met`): recognition 100 % of the visible objects, position
error p95 <= 1 cm, rotation error p95 <= 5 deg, time per 640x480 frame p95 <= 20 ms.
"""
from __future__ import annotations

import os
import time

import numpy as np

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra.resources import share_path
from pbd_grasp.parameters import load_node_params, schema_of
from pbd_grasp.vocabulary import OBJECTS, ObjectPlacement, TablePose

GOALS = {"recognition_rate": 1.0, "position_error_p95_m": 0.01, "rotation_error_p95_deg": 5.0,
         "time_per_frame_p95_s": 0.02}


def add_arguments(parser) -> None:
    parser.add_argument("--scenes", type=_args.count(1, 100_000), default=50, help="number of random scenes")
    parser.add_argument("--seed", type=_args.seed, default=1234)
    parser.add_argument("--model", default=None, help="model file (default: the node's model_file)")
    parser.add_argument("--variant", choices=("primitive", "detailed"), default="primitive",
                        help="object models of the scenes (the stored model is trained on the primitive ones)")
    parser.add_argument("--repeats", type=_args.count(1, 100), default=3,
                        help="recognitions per frame; its time is their median (1: a single run)")
    parser.add_argument("--min-visible", type=_args.number(0.0, 1.0), default=0.5,
                        help="share of an object's pixels that must be visible for the goals [0..1]")
    parser.add_argument("--threads", type=_args.count(1, 64), default=1,
                        help="OpenCV threads (1: the goal's one core)")


def _timed_recognition(recognizer, image, repeats: int):
    """(detections, wall time [s], CPU time of the process [s]) of recognizing image; the times are
    the medians of `repeats` runs, so that a stall of the shared machine does not count as a slow frame."""
    walls, cpus = [], []
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        detections = recognizer.recognize(image)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    return detections, float(np.median(walls)), float(np.median(cpus))


def _percentile(values, q: float):
    return float(np.percentile(values, q)) if len(values) else None


def run(args) -> dict:
    import cv2

    from pbd_grasp.vision.events import turn_rad, which_moved
    from pbd_grasp.vision.model import RfchModel
    from pbd_grasp.vision.recognizer import Recognizer
    from pbd_grasp.vision.scenes import SceneRenderer, random_scene

    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    cv2.setNumThreads(args.threads)
    node = schema_of("object_recognizer").load()
    recognizer = Recognizer(RfchModel.load(args.model or share_path(node["model_file"])))
    training = load_node_params("rfch_training")
    x_range, y_range = training["workspace_x_m"], training["workspace_y_m"]
    renderer = SceneRenderer(args.variant)
    rng = np.random.default_rng(args.seed)
    present = correct = false_positives = moved_right = moved_visible = hidden = hidden_found = 0
    position_m = {n: [] for n in OBJECTS}
    rotation_deg = {n: [] for n in OBJECTS}
    times_s, cpu_times_s = [], []
    for _ in range(args.scenes):
        scene = random_scene(rng, x_range, y_range)
        image = renderer.render(scene)
        detections, wall_s, cpu_s = _timed_recognition(recognizer, image, args.repeats)
        times_s.append(wall_s)
        cpu_times_s.append(cpu_s)
        visible = renderer.visible_fractions(scene)
        found = {d.name: d for d in detections}
        false_positives += len(set(found) - {p.name for p in scene})
        for placement in scene:
            d = found.get(placement.name)
            if visible[placement.name] < args.min_visible:
                hidden += 1
                hidden_found += d is not None
                continue
            present += 1
            if d is None:
                continue
            correct += 1
            position_m[placement.name].append(np.hypot(d.pose.x - placement.pose.x, d.pose.y - placement.pose.y))
            if d.phi_defined:
                turn = turn_rad(placement.pose.phi, d.pose.phi, d.phi_period_rad)
                rotation_deg[placement.name].append(np.degrees(turn))
        mover = int(rng.integers(len(scene)))
        others = scene[:mover] + scene[mover + 1:]
        for _ in range(1000):
            target = TablePose(float(rng.uniform(*x_range)), float(rng.uniform(*y_range)),
                               float(rng.uniform(-np.pi, np.pi)))
            if np.hypot(target.x - scene[mover].pose.x, target.y - scene[mover].pose.y) >= 0.05 and all(
                    np.hypot(target.x - p.pose.x, target.y - p.pose.y) >= 0.12 for p in others):
                break
        after = others + [ObjectPlacement(scene[mover].name, target)]
        event = which_moved(detections, recognizer.recognize(renderer.render(after)),
                            node["min_move_m"], np.radians(node["min_turn_deg"]))
        if visible[scene[mover].name] >= args.min_visible and \
                renderer.visible_fractions(after)[scene[mover].name] >= args.min_visible:
            moved_visible += 1
            moved_right += int(event is not None and event.object_name == scene[mover].name)
    all_positions = [e for v in position_m.values() for e in v]
    all_rotations = [e for v in rotation_deg.values() for e in v]
    figures = {"recognition_rate": correct / present, "position_error_p95_m": _percentile(all_positions, 95),
               "rotation_error_p95_deg": _percentile(all_rotations, 95),
               "time_per_frame_p95_s": _percentile(times_s, 95)}
    goals = {}
    for key, value in figures.items():
        goals[key] = value
        goals[f"{key}_goal"] = GOALS[key]
        goals[f"{key}_met"] = value is not None and (value >= GOALS[key] if key == "recognition_rate"
                                                     else value <= GOALS[key])
    return {**goals, "load_avg_1min": round(os.getloadavg()[0], 2),
        "scenes": args.scenes,
        "variant": args.variant,
        "min_visible": args.min_visible,
        "objects_present": present,
        "recognition_rate": correct / present,
        "false_positives": false_positives,
        "objects_hidden": hidden,
        "hidden_recognized": hidden_found,
        "position_error_m": {"p50": _percentile(all_positions, 50), "p95": _percentile(all_positions, 95),
                             "goal_p95": 0.01,
                             "per_object_p95": {n: _percentile(v, 95) for n, v in position_m.items()}},
        "rotation_error_deg": {"p50": _percentile(all_rotations, 50), "p95": _percentile(all_rotations, 95),
                               "goal_p95": 5.0,
                               "per_object_p95": {n: (_percentile(v, 95) if n in recognizer_phi_objects(recognizer)
                                                      else "undefined (symmetric)") for n, v in rotation_deg.items()}},
        "which_moved_pairs": moved_visible,
        "which_moved_accuracy": moved_right / moved_visible if moved_visible else None,
        "time_per_frame_s": {"p50": _percentile(times_s, 50), "p95": _percentile(times_s, 95), "goal": 0.05,
                             "repeats": args.repeats},
        "cpu_per_frame_s": {"p50": _percentile(cpu_times_s, 50), "p95": _percentile(cpu_times_s, 95),
                            "opencv_threads": _opencv_threads()},
        "image_size": [recognizer.model.camera.width, recognizer.model.camera.height],
    }


def _opencv_threads() -> int:
    import cv2

    return cv2.getNumThreads()


def recognizer_phi_objects(recognizer) -> set[str]:
    """Names of the objects whose phi is defined (not rotationally symmetric)."""
    return {o.name for o in recognizer.model.objects if o.phi_period_rad > 0}
