"""Input checks and the feature vector of one segmented grasp.

Features (37, FEATURE_NAMES order), all invariant to stream rate and replay speed (they are means over
the samples of the hold phase, never durations):
  delta_<sensor> (18): mean glove reading during the hold minus the resting-hand baseline [rad]; the
      baseline subtraction removes the demonstrator's calibration offsets;
  shape_<sensor> (16): the hand part of delta divided by its norm [1]: the posture's shape, less
      sensitive to hand size and object width, which scale the whole flexion;
  palm_normal_x/y/z (3): mean palm normal of the wrist tracker in the table frame [1] (side grasp vs
      grasp from above).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from pbd_grasp.glove.hand_model import HAND_SENSORS, N_SENSORS, SENSOR_NAMES
from pbd_grasp.robot import limits

FEATURE_NAMES = tuple(
    [f"delta_{n}" for n in SENSOR_NAMES] + [f"shape_{SENSOR_NAMES[i]}" for i in HAND_SENSORS]
    + ["palm_normal_x", "palm_normal_y", "palm_normal_z"])
_INDEX = {name: i for i, name in enumerate(SENSOR_NAMES)}


def glove_vector(names, positions) -> np.ndarray:
    """(18,) glove reading in SENSOR_NAMES order from a JointState's names and positions [rad].

    Any name order is accepted. Raises ValueError when the count differs from 18, names are unknown,
    missing or repeated, or a value is not finite or beyond +-limits.MAX_ANGLE_RAD.
    """
    names, values = list(names), np.asarray(positions, dtype=float).ravel()
    if len(names) != N_SENSORS or len(values) != N_SENSORS:
        raise ValueError(f"glove sample must have {N_SENSORS} named sensors, got {len(names)} names "
                         f"and {len(values)} positions")
    unknown = sorted(set(names) - set(SENSOR_NAMES))
    if unknown or len(set(names)) != N_SENSORS:
        missing = sorted(set(SENSOR_NAMES) - set(names))
        raise ValueError(f"glove sensor names wrong: unknown {unknown}, missing {missing}")
    if not np.all(np.isfinite(values)):
        bad = [n for n, v in zip(names, values) if not np.isfinite(v)]
        raise ValueError(f"glove sample has non-finite angles for {bad}")
    if not np.all(np.abs(values) <= limits.MAX_ANGLE_RAD):
        bad = [n for n, v in zip(names, values) if abs(v) > limits.MAX_ANGLE_RAD]
        raise ValueError(f"glove sample has angles beyond +-{limits.MAX_ANGLE_RAD:.4g} rad for {bad}")
    out = np.empty(N_SENSORS)
    out[[_INDEX[n] for n in names]] = values
    return out


def quaternion_xyzw(values) -> np.ndarray:
    """(4,) unit quaternion x, y, z, w from a tracker pose (normalized). Raises ValueError if not finite
    or its norm is not within [0.5, 1.5] (a tracker reports unit quaternions)."""
    q = np.asarray(values, dtype=float).ravel()
    norm = float(np.linalg.norm(q)) if q.shape == (4,) and np.all(np.isfinite(q)) else 0.0
    if not 0.5 <= norm <= 1.5:
        raise ValueError(f"wrist tracker orientation must be a finite unit quaternion, got {q.tolist()}")
    return q / norm


def hold_features(baseline_rad: np.ndarray, hold_joint_rad: np.ndarray,
                  hold_quat_xyzw: np.ndarray) -> np.ndarray:
    """(37,) features of one grasp.

    baseline_rad: (18,) resting hand; hold_joint_rad: (M, 18) glove samples of the hold phase;
    hold_quat_xyzw: (M, 4) tracker orientations of the same samples.
    """
    delta = hold_joint_rad.mean(axis=0) - baseline_rad
    hand = delta[HAND_SENSORS]
    shape = hand / max(float(np.linalg.norm(hand)), 1e-6)
    normal = Rotation.from_quat(hold_quat_xyzw).apply([0.0, 0.0, 1.0]).mean(axis=0)
    return np.concatenate([delta, shape, normal])
