"""Parameters of the hybrid force/position grasp controller (paper section 3), validated at load, and
their schema (HYBRID_PARAMETERS: the node hybrid_controller declares them under these names).

Coordinates: q = (spread, f1, f2, f3 proximal) [rad] (vocabulary.HAND_DOF_NAMES);
x = T q with T of paper eq. (1): x = (spread, total closure, centering offset, stability difference).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from pbd_grasp.parameters import Parameter
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import TICK_S

# Paper eq. (1): rows = spread, total closure, centering (F1/F2 side vs. F3), stability (F1 vs. F2).
PAPER_T = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.5, 1.0],
        [0.0, 0.5, 0.5, -1.0],
        [0.0, 1.0, -1.0, 0.0],
    ]
)


@dataclass(frozen=True)
class ControllerParams:
    """Everything the control law needs besides the set-points of one grasp.

    transform: (4, 4) T of eq. (1), must be invertible.
    gains: (4,) diagonal of D: spread [N m/rad], closure force [N m/N], centering [N m/rad],
        stability [N m/rad]; all >= 0.
    close_force_n: x-space closure force set-point while closing before contact [N] (force
        control with no measured force gives a constant closing torque D[1] * close_force_n).
    contact_threshold_n: filtered closure force [N] that counts as first contact.
    ramp_s: time to ramp the force set-point from the contact force to the grasp set-point [s].
    filter_cutoff_hz: cut-off of the first-order low-pass on the tactile pads [Hz].
    dt_s: nominal update period [s], used when the state time does not advance.
    torque_limit_nm: (4,) symmetric saturation of each actuator torque [N m].
    settle_tolerance: |force - set-point| / set-point that counts as on target (fraction).
    settle_hold_s: time the force must stay on target in the hold phase to be settled [s].
    close_timeout_s: no contact within this time after reset -> failed [s].
    lost_contact_s: closure force below the contact threshold this long after contact -> failed [s].
    """

    transform: np.ndarray = field(default_factory=lambda: PAPER_T.copy())
    gains: np.ndarray = field(default_factory=lambda: np.array([2.0, 1.5, 0.5, 0.5]))
    close_force_n: float = 0.3
    contact_threshold_n: float = 0.1
    ramp_s: float = 1.0
    filter_cutoff_hz: float = 10.0
    dt_s: float = TICK_S
    torque_limit_nm: np.ndarray = field(default_factory=lambda: np.array([1.0, 1.5, 1.5, 1.5]))
    settle_tolerance: float = 0.1
    settle_hold_s: float = 0.5
    close_timeout_s: float = 3.0
    lost_contact_s: float = 0.3

    def __post_init__(self) -> None:
        object.__setattr__(self, "transform", _matrix("transform", self.transform))
        object.__setattr__(self, "gains", _vector("gains", self.gains, minimum=0.0))
        object.__setattr__(
            self, "torque_limit_nm", _vector("torque_limit_nm", self.torque_limit_nm, minimum=0.0)
        )
        for name in ("close_force_n", "contact_threshold_n", "ramp_s", "settle_hold_s",
                     "lost_contact_s"):
            object.__setattr__(self, name, _scalar(name, getattr(self, name), minimum=0.0))
        for name in ("filter_cutoff_hz", "dt_s", "close_timeout_s"):
            object.__setattr__(
                self, name, _scalar(name, getattr(self, name), minimum=0.0, strict=True)
            )
        object.__setattr__(
            self, "settle_tolerance",
            _scalar("settle_tolerance", self.settle_tolerance, minimum=0.0, strict=True),
        )

    @classmethod
    def from_dict(cls, values: dict) -> "ControllerParams":
        """Build from a flat dict (e.g. the node's YAML parameters); T may be given as 16 numbers.

        Unknown keys are ignored so the node's own parameters can share the YAML section.
        """
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in known})

    def with_gains(self, gains) -> "ControllerParams":
        """Copy with another diagonal of D (4,), validated."""
        return replace(self, gains=np.asarray(gains, dtype=float))


def _matrix(name: str, value) -> np.ndarray:
    m = np.array(value, dtype=float)
    if m.size == 16:
        m = m.reshape(4, 4)
    if m.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 matrix (or 16 numbers), got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} contains NaN or Inf")
    if np.linalg.cond(m) > 1e12:
        raise ValueError(f"{name} is singular (condition number {np.linalg.cond(m):.3g})")
    m.setflags(write=False)
    return m


def _vector(name: str, value, minimum: float) -> np.ndarray:
    try:
        v = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 4 numbers, got {value!r}") from None
    if v.shape != (4,):
        raise ValueError(f"{name} must have 4 entries (spread, f1/closure, f2, f3), got {v.shape[0]}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} contains NaN or Inf: {v.tolist()}")
    if np.any(v < minimum):
        raise ValueError(f"{name} must be >= {minimum}, got {v.tolist()}")
    v.setflags(write=False)
    return v


def _scalar(name: str, value, minimum: float, strict: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v < minimum or (strict and v == minimum):
        op = ">" if strict else ">="
        raise ValueError(f"{name} must be finite and {op} {minimum}, got {value!r}")
    return v


NEXT_EPISODE = " (takes effect at the next episode)"
_D = ControllerParams()


def _law(name, description, unit="", low=None, high=None, open_low=False, length=None):
    default = getattr(_D, name)
    default = default.reshape(-1).tolist() if hasattr(default, "reshape") else default
    return Parameter(name, default, description + NEXT_EPISODE, unit, low, high, open_low, (), length,
                     dynamic=True)


HYBRID_PARAMETERS = (
    _law("transform", "T of paper eq. (1), 16 values row-major: x = T q (spread, closure, centering, "
         "stability); invertible", low=-100.0, high=100.0, length=16),
    _law("gains", "diagonal of D: spread [N m/rad], closure force [N m/N], centering, stability [N m/rad]",
         low=0.0, high=limits.MAX_GAIN, length=4),
    _law("close_force_n", "closure-force set-point before contact (closing torque D[1] x this)", "N",
         0.0, limits.MAX_FORCE_SETPOINT_N),
    _law("contact_threshold_n", "filtered closure force that counts as first contact", "N",
         0.0, limits.MAX_FORCE_SETPOINT_N),
    _law("ramp_s", "ramp of the force set-point from the contact force to the grasp force", "s",
         0.0, limits.MAX_EPISODE_S),
    _law("filter_cutoff_hz", "cut-off of the first-order low-pass on the tactile pads", "Hz", 0.0, 500.0,
         open_low=True),
    _law("dt_s", "nominal tick, used when the state time does not advance", "s", 0.0, 0.1, open_low=True),
    _law("torque_limit_nm", "saturation of each actuator torque (spread, f1, f2, f3)", "N m", 0.0, 10.0,
         length=4),
    _law("settle_tolerance", "|force - set-point| / set-point that counts as on target", "", 0.0, 1.0,
         open_low=True),
    _law("settle_hold_s", "on target this long in the hold phase -> settled", "s", 0.0, limits.MAX_EPISODE_S),
    _law("close_timeout_s", "no contact this long after the start -> failed", "s", 0.0, limits.MAX_EPISODE_S,
         open_low=True),
    _law("lost_contact_s", "force below the contact threshold this long after contact -> failed", "s",
         0.0, limits.MAX_EPISODE_S),
)
