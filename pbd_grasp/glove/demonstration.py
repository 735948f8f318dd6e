"""Whole teacher demonstrations: rest -> reach -> preshape -> grasp -> move A to B -> release -> retreat.

`generate_demonstration` is a pure function of (grasp type, object, poses, demonstrator, seed,
variability, rate): the same arguments give bit-identical streams. Finger postures and the wrist pose
follow minimum-jerk profiles between keyframes; the glove reports them through the demonstrator's
calibration (gain, offset) plus white noise, the tracker with its own noise.

Nothing in the stream encodes the grasp type trivially: durations depend on the demonstrator, the
trial and the transport distance only, and any object may be demonstrated with any grasp.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from pbd_grasp.glove.demonstrator import Demonstrator, Variability, make_demonstrator
from pbd_grasp.glove.hand_model import (
    APPROACH_TILT_DEG,
    FLEXION_SENSORS,
    GRASP_TYPES,
    N_SENSORS,
    OBJECT_GRASP_HEIGHT_M,
    OBJECT_GRASP_WIDTH_M,
    REFERENCE_WIDTH_M,
    REST_POSTURE_DEG,
    grasp_posture_deg,
)
from pbd_grasp.vocabulary import OBJECTS, TablePose

_TRIAL_SALT = 0xDE30  # separates demonstration streams from demonstrator streams
# Nominal phase durations of a demonstrator with speed 1 [s]; transport adds distance / speed.
_PHASES_S = {"rest": 0.8, "reach": 1.2, "close": 0.5, "lift": 0.6, "transport": 0.5,
             "place": 0.6, "release": 0.5, "retreat": 1.0, "rest_end": 0.8}
_TRANSPORT_SPEED_M_S = 0.35
_HOME_M = np.array([0.0, -0.40, 0.12])  # resting wrist position, table frame [m]
_PREGRASP_BACK_M = 0.10                 # reach passes this far behind the grasp along the approach
_LIFT_M = 0.10                          # the object is lifted this high while moved
_PRESHAPE_CLOSURE = 0.5                 # preshape = rest + this fraction of (grasp - rest) ...
_PRESHAPE_OPEN_DEG = 10.0               # ... minus this extra aperture on the flexion sensors
_CLOSURE_WIDTH_EXPONENT = 0.25          # flexion ~ hand_scale * (reference width / width)^this
_R_HOME = Rotation.from_matrix([[0, 1, 0], [1, 0, 0], [0, 0, -1]])  # palm down, fingers to +y


@dataclass(frozen=True)
class Demonstration:
    """One generated demonstration sampled at `rate_hz`, time from 0.

    time_s: (N,); joint_rad: (N, 18) glove readings in SENSOR_NAMES order [rad];
    wrist_pos_m: (N, 3) and wrist_quat_xyzw: (N, 4) tracker pose in the table frame;
    grasp_start_s / grasp_end_s: ground truth of the stable grasp (fingers closed .. release starts).
    """

    grasp_type: str
    cutkosky_number: int
    object_name: str
    demonstrator: int
    seed: int
    rate_hz: float
    time_s: np.ndarray
    joint_rad: np.ndarray
    wrist_pos_m: np.ndarray
    wrist_quat_xyzw: np.ndarray
    grasp_start_s: float
    grasp_end_s: float

    @property
    def duration_s(self) -> float:
        """Length of the demonstration [s]."""
        return float(self.time_s[-1]) if len(self.time_s) else 0.0


def _min_jerk(t: np.ndarray, key_t: np.ndarray, key_v: np.ndarray) -> np.ndarray:
    """Piecewise minimum-jerk interpolation. t (N,), key_t (K,) increasing, key_v (K, D) -> (N, D)."""
    seg = np.clip(np.searchsorted(key_t, t, side="right") - 1, 0, len(key_t) - 2)
    span = key_t[seg + 1] - key_t[seg]
    tau = np.clip((t - key_t[seg]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
    s = (10 * tau**3 - 15 * tau**4 + 6 * tau**5)[:, None]
    return key_v[seg] * (1 - s) + key_v[seg + 1] * s


def _min_jerk_rotation(t: np.ndarray, key_t: np.ndarray, key_r: Rotation) -> Rotation:
    """Slerp between keyframe rotations with minimum-jerk timing. Returns N rotations."""
    seg = np.clip(np.searchsorted(key_t, t, side="right") - 1, 0, len(key_t) - 2)
    span = key_t[seg + 1] - key_t[seg]
    tau = np.clip((t - key_t[seg]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    return Slerp(np.arange(len(key_t), dtype=float), key_r)(seg + s)


def _measure(who: Demonstrator, var: Variability, rng: np.random.Generator, true_deg: np.ndarray,
             pos_m: np.ndarray, rot: Rotation):
    """What glove and tracker report for the true (N, 18) posture [deg] and N wrist poses:
    (N, 18) readings [rad] (calibration gain, offset, noise), (N, 3) positions, (N, 4) quaternions."""
    n, s = len(true_deg), var.scale
    read_deg = who.gain * true_deg + who.offset_deg \
        + s * var.noise_std_deg * rng.standard_normal((n, N_SENSORS))
    pos = pos_m + s * var.tracker_pos_std_m * rng.standard_normal((n, 3))
    noise = Rotation.from_rotvec(s * np.deg2rad(var.tracker_rot_std_deg) * rng.standard_normal((n, 3)))
    return np.deg2rad(read_deg), pos, (noise * rot).as_quat()


def rest_samples(demonstrator: int, variability: Variability, n: int, rng: np.random.Generator):
    """`n` samples of the demonstrator's hand resting at home between demonstrations:
    (n, 18) glove readings [rad], (n, 3) wrist positions [m], (n, 4) quaternions x, y, z, w."""
    who = make_demonstrator(demonstrator, variability)
    rest = np.tile(REST_POSTURE_DEG + who.rest_dev_deg, (n, 1))
    return _measure(who, variability, rng, rest, np.tile(_HOME_M, (n, 1)),
                    Rotation.concatenate([_R_HOME] * n))


def _check_inputs(grasp_type: str, object_name: str, from_pose: TablePose, to_pose: TablePose,
                  rate_hz: float) -> None:
    if grasp_type not in GRASP_TYPES:
        raise ValueError(f"unknown grasp type {grasp_type!r}; expected one of {tuple(GRASP_TYPES)}")
    if object_name not in OBJECTS:
        raise ValueError(f"unknown object {object_name!r}; expected one of {OBJECTS}")
    for name, pose in (("from_pose", from_pose), ("to_pose", to_pose)):
        if not all(np.isfinite([pose.x, pose.y, pose.phi])) or max(abs(pose.x), abs(pose.y)) > 1.0:
            raise ValueError(f"{name} must be finite and within 1 m of the table centre, got {pose}")
    if not (np.isfinite(rate_hz) and 10.0 <= rate_hz <= 1000.0):
        raise ValueError(f"rate_hz must be within [10, 1000] Hz, got {rate_hz!r}")


def generate_demonstration(grasp_type: str, object_name: str, from_pose: TablePose,
                           to_pose: TablePose, demonstrator: int, seed: int,
                           variability: Variability, rate_hz: float = 100.0) -> Demonstration:
    """Generate one demonstration of `grasp_type` moving `object_name` from `from_pose` to `to_pose`.

    Raises ValueError naming the bad argument (unknown grasp type or object, poses off the table,
    rate outside [10, 1000] Hz, negative demonstrator or seed).
    """
    _check_inputs(grasp_type, object_name, from_pose, to_pose, rate_hz)
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    var = variability
    who = make_demonstrator(demonstrator, var)
    rng = np.random.default_rng([_TRIAL_SALT, int(demonstrator), int(seed)])
    s = var.scale

    # Timing: personal speed x per-phase jitter; the transport phase grows with the distance.
    distance_m = float(np.hypot(to_pose.x - from_pose.x, to_pose.y - from_pose.y))
    nominal = dict(_PHASES_S, transport=_PHASES_S["transport"] + distance_m / _TRANSPORT_SPEED_M_S)
    dur = {k: v * who.speed * float(np.exp(s * var.phase_log_std * rng.standard_normal()))
           for k, v in nominal.items()}
    ends = dict(zip(dur, np.cumsum(list(dur.values()))))

    # Postures [deg]: the reference posture bent to this hand and object, plus style and trial.
    rest = REST_POSTURE_DEG + who.rest_dev_deg
    delta = grasp_posture_deg(grasp_type) - REST_POSTURE_DEG
    width_m = OBJECT_GRASP_WIDTH_M[object_name]
    delta[FLEXION_SENSORS] *= who.hand_scale * (REFERENCE_WIDTH_M / width_m) ** _CLOSURE_WIDTH_EXPONENT
    grasp = rest + delta + who.style_dev_deg[grasp_type] \
        + s * var.trial_std_deg * rng.standard_normal(N_SENSORS)
    preshape = rest + _PRESHAPE_CLOSURE * (grasp - rest)
    preshape[FLEXION_SENSORS] -= _PRESHAPE_OPEN_DEG
    finger_t = np.array([0.0, ends["rest"], ends["rest"] + 0.4 * dur["reach"], ends["reach"],
                         ends["close"], ends["place"], ends["release"], ends["retreat"],
                         ends["rest_end"]])
    finger_v = np.array([rest, rest, rest, preshape, grasp, grasp, preshape, rest, rest])

    # Wrist: approach along the palm normal, tilted from straight down by the grasp's tilt.
    tilt = np.deg2rad(np.clip(APPROACH_TILT_DEG[grasp_type] + who.tilt_dev_deg[grasp_type]
                              + s * var.tilt_std_deg * rng.standard_normal(), 0.0, 100.0))
    azimuth = s * np.deg2rad(10.0) * rng.standard_normal()
    r_grasp = Rotation.from_euler("z", azimuth) * Rotation.from_euler("x", tilt) * _R_HOME
    normal = r_grasp.apply([0.0, 0.0, 1.0])  # palm normal, pointing from the wrist to the object
    height = OBJECT_GRASP_HEIGHT_M[object_name]
    offset = -normal * (width_m / 2 + 0.03)

    def at(pose: TablePose) -> np.ndarray:
        return np.array([pose.x, pose.y, height]) + offset

    grasp_a, grasp_b = at(from_pose), at(to_pose)
    up = np.array([0.0, 0.0, _LIFT_M])
    wrist_t = np.array([0.0, ends["rest"], ends["rest"] + 0.75 * dur["reach"], ends["reach"],
                        ends["close"], ends["lift"], ends["transport"], ends["place"],
                        ends["release"], ends["release"] + 0.5 * dur["retreat"], ends["retreat"],
                        ends["rest_end"]])
    wrist_v = np.array([_HOME_M, _HOME_M, grasp_a - normal * _PREGRASP_BACK_M, grasp_a, grasp_a,
                        grasp_a + up, grasp_b + up, grasp_b, grasp_b,
                        grasp_b - normal * _PREGRASP_BACK_M + up / 2, _HOME_M, _HOME_M])
    wrist_r = Rotation.concatenate([_R_HOME, _R_HOME] + [r_grasp] * 8 + [_R_HOME, _R_HOME])

    time_s = np.arange(0.0, ends["rest_end"], 1.0 / rate_hz)
    joint_rad, pos, quat = _measure(who, var, rng, _min_jerk(time_s, finger_t, finger_v),
                                    _min_jerk(time_s, wrist_t, wrist_v),
                                    _min_jerk_rotation(time_s, wrist_t, wrist_r))
    return Demonstration(grasp_type=grasp_type, cutkosky_number=GRASP_TYPES[grasp_type],
                         object_name=object_name, demonstrator=int(demonstrator), seed=int(seed),
                         rate_hz=float(rate_hz), time_s=time_s, joint_rad=joint_rad,
                         wrist_pos_m=pos, wrist_quat_xyzw=quat, grasp_start_s=float(ends["close"]),
                         grasp_end_s=float(ends["place"]))
