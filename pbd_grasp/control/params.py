"""Parameters of the hybrid force/position grasp controller (paper section 3), validated at load.

Coordinates: q = (spread, f1, f2, f3 proximal) [rad] (vocabulary.HAND_DOF_NAMES);
x = T q with T of paper eq. (1): x = (spread, total closure, centering offset, stability difference).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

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

# The grasp force set-point of the paper's experiments (section 5.1: 5 N) [N]: the default of a plan,
# of the controller's set-points and of hybrid_controller's default_force_setpoint_n.
PAPER_FORCE_N = 5.0

WATCHDOG_ACTIONS = ("hold", "open")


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
    watchdog_s: no fresh state for this long -> safe command [s].
    watchdog_action: 'hold' (repeat the last command) or 'open' (open the fingers).
    open_torque_nm: finger torque magnitude of the 'open' safe command [N m].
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
    watchdog_s: float = 0.1
    watchdog_action: str = "hold"
    open_torque_nm: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "transform", _matrix("transform", self.transform))
        object.__setattr__(self, "gains", _vector("gains", self.gains, minimum=0.0))
        object.__setattr__(
            self, "torque_limit_nm", _vector("torque_limit_nm", self.torque_limit_nm, minimum=0.0)
        )
        for name in ("close_force_n", "contact_threshold_n", "ramp_s", "settle_hold_s",
                     "lost_contact_s", "open_torque_nm"):
            object.__setattr__(self, name, _scalar(name, getattr(self, name), minimum=0.0))
        for name in ("filter_cutoff_hz", "dt_s", "close_timeout_s", "watchdog_s"):
            object.__setattr__(
                self, name, _scalar(name, getattr(self, name), minimum=0.0, strict=True)
            )
        object.__setattr__(
            self, "settle_tolerance",
            _scalar("settle_tolerance", self.settle_tolerance, minimum=0.0, strict=True),
        )
        if self.watchdog_action not in WATCHDOG_ACTIONS:
            raise ValueError(
                f"watchdog_action must be one of {WATCHDOG_ACTIONS}, got {self.watchdog_action!r}"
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
