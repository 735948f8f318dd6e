"""The control-law interface: what every grasp control law of the cell implements (hybrid, position, a
user's), and the set-points of one grasp it is reset with.

A law is a class found by name through the entry-point group `pbd_grasp.control_laws`
(pbd_grasp.control.registry). The class states its parameters (`PARAMETERS`, pbd_grasp.parameters
style: the node declares them, so `ros2 param describe` shows unit and range) and a one-line
`DESCRIPTION`; it is built without arguments, then

- `configure(values)` with the validated values of its parameters (name -> value) when they change,
- `reset(setpoints)` at the start of every grasp (the plan's set-points, `Setpoints`),
- `update(q_rad, tactile_n, time_s) -> torques` every 1 ms tick;
- optionally a static `check(values)` raising ValueError when values that each are in range do not
  fit together (the hybrid law: a singular T),

and keeps a small status that the controller node, the episode runner, early stop and the episode log
read (and nothing else): `phase` (one of vocabulary.CONTROLLER_PHASES), `grasp_force_n`,
`force_setpoint_n`, `contact_time_s` (first contact [s] or None), `failure` ('' or why the grasp failed)
and `error` (the law's tracking error, any length; () when it has none).

The law only computes: the inputs it gets were checked (finite, within the hand's bounds) and its
output is checked (shape (4,), finite, within the motors' limits, in time) by
pbd_grasp.control.runner.LawRunner, which also runs the watchdog.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from pbd_grasp.parameters import Parameter

# The grasp force set-point of the paper's experiments (section 5.1: 5 N) [N]: the default of a plan,
# of the controller's set-points and of hybrid_controller's default_force_setpoint_n.
PAPER_FORCE_N = 5.0


@dataclass(frozen=True)
class Setpoints:
    """Set-points of one grasp (from its plan).

    spread_rad: desired spread [rad] (the preshape's); force_n: grasp force set-point [N] (paper:
    5 N); centering_rad / stability_rad: the hybrid law's x_des[2], x_des[3] [rad], 0 = equal closing
    angles; preshape_rad: (4,) the plan's preshape, spread, f1, f2, f3 [rad]; gains: (4,) the plan's
    gains for the law (all 0 = the law's configured ones; the hybrid law's diagonal of D).
    """

    spread_rad: float
    force_n: float = PAPER_FORCE_N
    centering_rad: float = 0.0
    stability_rad: float = 0.0
    preshape_rad: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    gains: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("spread_rad", "force_n", "centering_rad", "stability_rad"):
            if not math.isfinite(float(getattr(self, name))):
                raise ValueError(f"set-point {name} must be finite, got {getattr(self, name)!r}")
        if self.force_n <= 0.0:
            raise ValueError(f"set-point force_n must be > 0, got {self.force_n!r}")
        for name in ("preshape_rad", "gains"):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != 4 or not all(math.isfinite(v) for v in values):
                raise ValueError(f"set-point {name} must be 4 finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, values)


def clip_into(cmd: np.ndarray, c0: float, c1: float, c2: float, c3: float, lim: tuple) -> bool:
    """Write the torques (c0, c1, c2, c3) [N m], each clipped to +-lim[i] (4 floats), into cmd (4,);
    True when one is at or beyond its limit (a saturated tick). Python floats: no array per tick."""
    l0, l1, l2, l3 = lim
    saturated = abs(c0) >= l0 or abs(c1) >= l1 or abs(c2) >= l2 or abs(c3) >= l3
    if saturated:
        c0 = min(max(c0, -l0), l0)
        c1 = min(max(c1, -l1), l1)
        c2 = min(max(c2, -l2), l2)
        c3 = min(max(c3, -l3), l3)
    cmd[0] = c0
    cmd[1] = c1
    cmd[2] = c2
    cmd[3] = c3
    return saturated


@runtime_checkable
class ControlLaw(Protocol):
    """A grasp control law (module docstring). update's q_rad: (4,) spread, f1, f2, f3 proximal
    [rad]; tactile_n: (3,) pad normal forces of f1, f2, f3 [N]; time_s: simulated time of the state
    [s]; returns (4,) joint torques [N m] (the runner copies them before the next tick)."""

    PARAMETERS: ClassVar[Sequence[Parameter]]
    DESCRIPTION: ClassVar[str]

    phase: str
    grasp_force_n: float
    force_setpoint_n: float
    contact_time_s: float | None
    failure: str
    error: Sequence[float]

    def configure(self, values: Mapping[str, Any]) -> None: ...

    def reset(self, setpoints: Setpoints) -> None: ...

    def update(self, q_rad: np.ndarray, tactile_n: np.ndarray, time_s: float) -> np.ndarray: ...
