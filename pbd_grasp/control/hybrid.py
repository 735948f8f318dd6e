"""The hybrid force/position grasp controller of paper section 3 (eqs. 1, 2; phases of Fig. 7).

x = T q; e = (e_x[0], e_f[1], e_x[2], e_x[3]) with e_x = x_des - T q and
e_f = f_des - T f_tactile (eq. 2); f = D e; joint torques F = T^T f, saturated.
f_tactile is the pad forces as a q-space 4-vector (0, pad f1, pad f2, pad f3) after a first-order
low-pass. x_des = (preshape spread, -, 0, 0): rows 3 and 4 drive the fingers toward equal closing
angles (centering, stability); row 2 is force controlled: a closing force until the first contact,
then a ramp from the contact force to the set-point, then hold.

`update` allocates no arrays: numpy on 4-vectors costs ~1 us per call in overhead alone, so the
tick (~2 us) works on Python floats with T, T^T, D and the limits unpacked at `configure` (T stays
any invertible 4x4), and writes the command into the same (4,) array on every call (copy it to keep
it). Each 4-term dot product sums as (a0 + a2) + (a1 + a3), the order of OpenBLAS's dgemv here, so
the law gives bitwise the numbers of the numpy version it replaced.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from pbd_grasp.control.law import Setpoints, clip_into
from pbd_grasp.control.params import HYBRID_PARAMETERS, ControllerParams
from pbd_grasp.vocabulary import CLOSING, FAILED, HOLDING, IDLE, RAMPING, SETTLED


class HybridController:
    """Hybrid force/position control of the BarrettHand (spread, f1, f2, f3): the control law `hybrid`
    (pbd_grasp.control.law; run by pbd_grasp.control.runner.LawRunner, which checks its inputs).

    Usage: `configure(values)` once (or construct with params), `reset(setpoints)` per grasp,
    `update(q_rad, tactile_n, time_s)` every tick.
    """

    PARAMETERS = HYBRID_PARAMETERS
    DESCRIPTION = "hybrid force/position control of paper eqs. 1-2: closure force to the set-point, spread by position"

    @staticmethod
    def check(values: Mapping[str, Any]) -> None:
        """ValueError when the values do not make valid ControllerParams (e.g. a singular T)."""
        ControllerParams.from_dict(values)

    def __init__(self, params: ControllerParams | None = None) -> None:
        self._cmd = np.zeros(4)  # returned command [N m]
        self.configure(params or ControllerParams())
        self._stage = IDLE
        self.setpoints: Setpoints | None = None
        self._x_des = (0.0, 0.0, 0.0, 0.0)
        self._clear_episode()

    # ----------------------------------------------------------------- configuration
    def configure(self, params: ControllerParams | Mapping[str, Any]) -> None:
        """Take new parameters (a ControllerParams, or its fields by name: validated here); keeps the
        episode state. The plan's gains (`reset`) apply over them for one episode.

        Unpacks for the tick: T and T^T (16 floats each, row-major), the diagonal of D and the
        torque limits (4 floats each) and the filter's time constant tau = 1 / (2 pi f_c) [s].
        """
        if isinstance(params, Mapping):
            params = ControllerParams.from_dict(params)
        if not isinstance(params, ControllerParams):
            raise TypeError(f"params must be ControllerParams or a mapping, got {type(params).__name__}")
        self.configured = params
        self._use(params)

    def _use(self, params: ControllerParams) -> None:
        self.params = params
        self._T = tuple(params.transform.reshape(-1).tolist())
        self._Tt = tuple(params.transform.T.reshape(-1).tolist())
        self._D = tuple(params.gains.tolist())
        self._lim = tuple(params.torque_limit_nm.tolist())
        self._tau_s = 1.0 / (2.0 * math.pi * params.filter_cutoff_hz)

    def reset(self, setpoints: Setpoints) -> None:
        """Start a grasp: the configured parameters with the plan's gains unless all 0, phase
        closing, filter cleared, statistics of the episode cleared."""
        if not isinstance(setpoints, Setpoints):
            raise TypeError(f"setpoints must be Setpoints, got {type(setpoints).__name__}")
        self._use(self.configured.with_gains(setpoints.gains) if any(setpoints.gains) else self.configured)
        self.setpoints = setpoints
        self._x_des = (float(setpoints.spread_rad), 0.0, float(setpoints.centering_rad),
                       float(setpoints.stability_rad))
        self._stage = CLOSING
        self._clear_episode()

    def _clear_episode(self) -> None:
        """Filter, errors and timing back to their start values."""
        self.saturated_ticks = 0
        self._cmd[:] = 0.0
        self._tac_f = (0.0, 0.0, 0.0)  # low-passed pad forces f1, f2, f3 [N]
        self._force_n = 0.0  # filtered closure force (T f_tactile)[1] [N]
        self._error = (0.0, 0.0, 0.0, 0.0)
        self._t0 = None
        self._last_time = None
        self.settled = False
        self.failed = False
        self.failure = ""
        self.contact_time_s = None
        self.settle_time_s = None
        self.ramp_start_n = 0.0
        self.force_setpoint_n = 0.0
        self._on_target_since = None
        self._below_since = None

    # ----------------------------------------------------------------- outputs
    @property
    def phase(self) -> str:
        """One of vocabulary.CONTROLLER_PHASES (failed takes precedence over the control stage)."""
        if self.failed:
            return FAILED
        if self.settled:
            return SETTLED
        return self._stage

    @property
    def grasp_force_n(self) -> float:
        """Filtered total closure force (T f_tactile)[1] [N], last tick."""
        return self._force_n

    @property
    def error(self) -> tuple[float, float, float, float]:
        """e of eq. (2), last tick (4,): rows 1, 3, 4 [rad], row 2 [N]."""
        return self._error

    @property
    def command(self) -> np.ndarray:
        """The last command (4,) [N m] (the same buffer `update` returns)."""
        return self._cmd

    # ----------------------------------------------------------------- the law
    def update(self, q_rad: np.ndarray, tactile_n: np.ndarray, time_s: float) -> np.ndarray:
        """One control tick.

        Args:
            q_rad: (4,) spread, f1, f2, f3 proximal angles [rad] (checked by the runner).
            tactile_n: (3,) pad normal forces of f1, f2, f3 [N].
            time_s: time of this state [s] (simulated time); drives filter and phase timing.
        Returns:
            (4,) joint torques [N m], saturated at torque_limit_nm.
        """
        if self._stage == IDLE:
            return self._cmd
        q0, q1, q2, q3 = q_rad.tolist()
        u1, u2, u3 = tactile_n.tolist()
        last = self._last_time
        dt = self.params.dt_s if last is None or time_s <= last else time_s - last
        self._last_time = time_s
        if self._t0 is None:
            self._t0 = time_s
        # First-order low-pass of the pads: y += dt / (dt + tau) * (u - y).
        a = dt / (dt + self._tau_s)
        y1, y2, y3 = self._tac_f
        y1 += (u1 - y1) * a
        y2 += (u2 - y2) * a
        y3 += (u3 - y3) * a
        self._tac_f = (y1, y2, y3)
        (t00, t01, t02, t03, _, t11, t12, t13,
         t20, t21, t22, t23, t30, t31, t32, t33) = self._T
        # Closure force: row 2 of T times the pads in q-space slots (0, y1, y2, y3).
        force = t12 * y2 + (t11 * y1 + t13 * y3)
        self._force_n = force
        setpoint = self.force_setpoint_n = self._advance_phase(force, time_s)
        # Eq. (2): position errors x_des - T q in rows 1, 3, 4; force error in row 2; f = D e.
        x_des0, _, x_des2, x_des3 = self._x_des
        e0 = x_des0 - ((t00 * q0 + t02 * q2) + (t01 * q1 + t03 * q3))
        e1 = setpoint - force
        e2 = x_des2 - ((t20 * q0 + t22 * q2) + (t21 * q1 + t23 * q3))
        e3 = x_des3 - ((t30 * q0 + t32 * q2) + (t31 * q1 + t33 * q3))
        self._error = (e0, e1, e2, e3)
        d0, d1, d2, d3 = self._D
        f0, f1, f2, f3 = d0 * e0, d1 * e1, d2 * e2, d3 * e3
        # F = T^T f, saturated per actuator.
        (s00, s01, s02, s03, s10, s11, s12, s13,
         s20, s21, s22, s23, s30, s31, s32, s33) = self._Tt
        c0 = (s00 * f0 + s02 * f2) + (s01 * f1 + s03 * f3)
        c1 = (s10 * f0 + s12 * f2) + (s11 * f1 + s13 * f3)
        c2 = (s20 * f0 + s22 * f2) + (s21 * f1 + s23 * f3)
        c3 = (s30 * f0 + s32 * f2) + (s31 * f1 + s33 * f3)
        if clip_into(self._cmd, c0, c1, c2, c3, self._lim):
            self.saturated_ticks += 1
        return self._cmd

    def _advance_phase(self, force: float, t: float) -> float:
        """Phase transitions of Fig. 7; returns the closure force set-point for this tick [N]."""
        p = self.params
        target = self.setpoints.force_n
        if self._stage == CLOSING:
            if force >= p.contact_threshold_n:
                self._stage = RAMPING
                self.contact_time_s = t
                self.ramp_start_n = force
            else:
                if not self.failed and t - self._t0 > p.close_timeout_s:
                    self._fail("no contact within close_timeout_s")
                return p.close_force_n
        # after first contact
        if force < p.contact_threshold_n:
            if self._below_since is None:
                self._below_since = t
            elif not self.failed and t - self._below_since >= p.lost_contact_s:
                self._fail("contact lost for lost_contact_s")
        else:
            self._below_since = None
        if self._stage == RAMPING:
            s = 1.0 if p.ramp_s == 0.0 else (t - self.contact_time_s) / p.ramp_s
            if s < 1.0:
                return self.ramp_start_n + (target - self.ramp_start_n) * s
            self._stage = HOLDING
        if abs(force - target) <= p.settle_tolerance * target:
            if self._on_target_since is None:
                self._on_target_since = t
            if not self.settled and t - self._on_target_since >= p.settle_hold_s:
                self.settled = True
                self.settle_time_s = t
        else:
            self._on_target_since = None
        return target

    def _fail(self, reason: str) -> None:
        self.failed = True
        self.failure = reason
