"""The control law `position`: joint-space PD to the preshape's closing posture, no force loop (the
baseline a hybrid force/position law is meant to beat).

Target q* = (the preshape's spread, closing_rad, closing_rad, closing_rad) [rad]; per joint
tau = kp (q* - q) - kd dq/dt, dq/dt the backward difference of the joint angles [rad/s] (0 on the first
tick); the runner saturates tau at the motors' limits. The fingers close until the object stops them
and then squeeze with whatever torque their remaining position error gives: the grasp force is not
controlled. Status: grasp_force_n = sum of the three pad forces [N] (no filter); force_setpoint_n = 0
(there is none); phase closing until a pad reads contact_threshold_n, then holding; failed when no pad
touches within close_timeout_s. The plan's gains (the hybrid law's D) are not used.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from pbd_grasp.control.law import Setpoints
from pbd_grasp.parameters import Parameter
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import CLOSING, FAILED, HOLDING, IDLE

_NEXT = " (takes effect at the next episode)"
PARAMETERS = (
    Parameter("closing_rad", 2.0, "proximal angle of every finger in the closing posture" + _NEXT, "rad",
              limits.PROXIMAL_RANGE_RAD[0], limits.PROXIMAL_RANGE_RAD[1], dynamic=True),
    Parameter("kp_spread", 2.0, "proportional gain of the spread" + _NEXT, "N m/rad", 0.0, limits.MAX_GAIN,
              dynamic=True),
    Parameter("kp_finger", 1.0, "proportional gain of each finger's proximal joint" + _NEXT, "N m/rad", 0.0,
              limits.MAX_GAIN, dynamic=True),
    Parameter("kd_spread", 0.02, "derivative gain of the spread" + _NEXT, "N m s/rad", 0.0, 10.0, dynamic=True),
    Parameter("kd_finger", 0.02, "derivative gain of each finger's proximal joint" + _NEXT, "N m s/rad", 0.0,
              10.0, dynamic=True),
    Parameter("contact_threshold_n", 0.1, "pad force that counts as first contact" + _NEXT, "N", 0.0,
              limits.MAX_FORCE_SETPOINT_N, dynamic=True),
    Parameter("close_timeout_s", 3.0, "no contact this long after the start -> failed" + _NEXT, "s", 0.0,
              limits.MAX_EPISODE_S, open_low=True, dynamic=True),
)


class PositionLaw:
    """Joint-space PD to the closing posture (module docstring); pbd_grasp.control.law's interface."""

    PARAMETERS = PARAMETERS
    DESCRIPTION = "joint-space PD to the preshape's closing posture, no force loop (the baseline)"

    def __init__(self) -> None:
        self._cmd = np.zeros(4)
        self.configure({p.name: p.default for p in PARAMETERS})
        self.reset(Setpoints(spread_rad=0.0))
        self.phase = IDLE

    def configure(self, values: Mapping[str, Any]) -> None:
        """Take the validated parameter values (name -> value; missing ones keep theirs)."""
        for name in (p.name for p in PARAMETERS):
            if name in values:
                setattr(self, name, float(values[name]))

    def reset(self, setpoints: Setpoints) -> None:
        self._target = (setpoints.spread_rad, self.closing_rad, self.closing_rad, self.closing_rad)
        self._last_q: tuple | None = None
        self._last_t = 0.0
        self._t0: float | None = None
        self.phase = CLOSING
        self.grasp_force_n = 0.0
        self.force_setpoint_n = 0.0
        self.contact_time_s: float | None = None
        self.failure = ""
        self.error: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)

    def update(self, q_rad: np.ndarray, tactile_n: np.ndarray, time_s: float) -> np.ndarray:
        """tau (4,) [N m] for q_rad (4,) [rad], tactile_n (3,) [N] at time_s [s]."""
        q = q_rad.tolist()
        pads = tactile_n.tolist()
        if self._t0 is None:
            self._t0 = time_s
        self.grasp_force_n = pads[0] + pads[1] + pads[2]
        if self.contact_time_s is None and max(pads) >= self.contact_threshold_n:
            self.contact_time_s = time_s
            self.phase = HOLDING
        elif self.contact_time_s is None and not self.failure and time_s - self._t0 > self.close_timeout_s:
            self.failure = "no contact within close_timeout_s"
            self.phase = FAILED
        last, dt = self._last_q, time_s - self._last_t
        speed = [0.0] * 4 if last is None or dt <= 0.0 else [(a - b) / dt for a, b in zip(q, last)]
        self._last_q, self._last_t = q, time_s
        self.error = tuple(t - a for t, a in zip(self._target, q))
        gains = ((self.kp_spread, self.kd_spread),) + ((self.kp_finger, self.kd_finger),) * 3
        for i, ((kp, kd), e, v) in enumerate(zip(gains, self.error, speed)):
            self._cmd[i] = kp * e - kd * v
        return self._cmd
