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
from dataclasses import dataclass

import numpy as np

from pbd_grasp.control.params import PAPER_FORCE_N, ControllerParams
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import CLOSING, FAILED, HOLDING, IDLE, RAMPING, SETTLED, WATCHDOG

# The bounds of a plausible state (limits.hand_state), unpacked for the per-tick check.
_S_LO, _S_HI = (b + s * limits.STATE_MARGIN_RAD for b, s in zip(limits.SPREAD_RANGE_RAD, (-1, 1)))
_P_LO, _P_HI = (b + s * limits.STATE_MARGIN_RAD for b, s in zip(limits.PROXIMAL_RANGE_RAD, (-1, 1)))
_F_HI = limits.MAX_PAD_FORCE_N


@dataclass(frozen=True)
class Setpoints:
    """Set-points of one grasp.

    spread_rad: desired spread x_des[0] [rad] (the preshape's); force_n: grasp force set-point
    for the total closure x-row [N] (paper: 5 N); centering_rad / stability_rad: x_des[2], x_des[3]
    [rad], 0 = equal closing angles.
    """

    spread_rad: float
    force_n: float = PAPER_FORCE_N
    centering_rad: float = 0.0
    stability_rad: float = 0.0

    def __post_init__(self) -> None:
        for name in ("spread_rad", "force_n", "centering_rad", "stability_rad"):
            if not math.isfinite(float(getattr(self, name))):
                raise ValueError(f"set-point {name} must be finite, got {getattr(self, name)!r}")
        if self.force_n <= 0.0:
            raise ValueError(f"set-point force_n must be > 0, got {self.force_n!r}")


class HybridController:
    """Hybrid force/position control of the BarrettHand (spread, f1, f2, f3).

    Usage: `configure(params)` once (or construct with params), `reset(setpoints)` per grasp,
    `update(q_rad, tactile_n, time_s)` every tick, `check_watchdog(now_s)` from a timer.
    """

    def __init__(self, params: ControllerParams | None = None) -> None:
        self._cmd = np.zeros(4)  # returned command [N m]
        self._safe = np.zeros(4)  # watchdog command [N m]
        self.configure(params or ControllerParams())
        self._stage = IDLE
        self.setpoints: Setpoints | None = None
        self._x_des = (0.0, 0.0, 0.0, 0.0)
        self._clear_episode()

    # ----------------------------------------------------------------- configuration
    def configure(self, params: ControllerParams) -> None:
        """Take new parameters (already validated by ControllerParams); keeps the episode state.

        Unpacks for the tick: T and T^T (16 floats each, row-major), the diagonal of D and the
        torque limits (4 floats each) and the filter's time constant tau = 1 / (2 pi f_c) [s].
        """
        if not isinstance(params, ControllerParams):
            raise TypeError(f"params must be ControllerParams, got {type(params).__name__}")
        self.params = params
        self._T = tuple(params.transform.reshape(-1).tolist())
        self._Tt = tuple(params.transform.T.reshape(-1).tolist())
        self._D = tuple(params.gains.tolist())
        self._lim = tuple(params.torque_limit_nm.tolist())
        self._tau_s = 1.0 / (2.0 * math.pi * params.filter_cutoff_hz)

    def reset(self, setpoints: Setpoints) -> None:
        """Start a grasp: phase closing, filter cleared, statistics of the episode cleared."""
        if not isinstance(setpoints, Setpoints):
            raise TypeError(f"setpoints must be Setpoints, got {type(setpoints).__name__}")
        self.setpoints = setpoints
        self._x_des = (float(setpoints.spread_rad), 0.0, float(setpoints.centering_rad),
                       float(setpoints.stability_rad))
        self._stage = CLOSING
        self._clear_episode()

    def _clear_episode(self) -> None:
        """Filter, errors, timing and the episode's statistics back to their start values."""
        self.ticks = 0
        self.rejected_inputs = 0
        self.watchdog_trips = 0
        self.saturated_ticks = 0
        self.last_rejection = ""
        self._cmd[:] = 0.0
        self._tac_f = (0.0, 0.0, 0.0)  # low-passed pad forces f1, f2, f3 [N]
        self._force_n = 0.0  # filtered closure force (T f_tactile)[1] [N]
        self._error = (0.0, 0.0, 0.0, 0.0)
        self._t0 = None
        self._last_time = None
        self._last_fresh = None
        self.watchdog_active = False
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
        """One of vocabulary.CONTROLLER_PHASES (watchdog and failed take precedence over the control stage)."""
        if self.watchdog_active:
            return WATCHDOG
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
    def error(self) -> np.ndarray:
        """e of eq. (2), last tick (4,): rows 1, 3, 4 [rad], row 2 [N] (a fresh array)."""
        return np.array(self._error)

    @property
    def command(self) -> np.ndarray:
        """The last command (4,) [N m] (the same buffer `update` returns)."""
        return self._cmd

    # ----------------------------------------------------------------- the law
    def update(self, q_rad, tactile_n, time_s: float, now_s: float | None = None) -> np.ndarray:
        """One control tick.

        Args:
            q_rad: (4,) spread, f1, f2, f3 proximal angles [rad].
            tactile_n: (3,) pad normal forces of f1, f2, f3 [N].
            time_s: time of this state [s] (simulated time); drives filter and phase timing.
            now_s: time on the watchdog's clock [s] when the state arrived (default time_s).
        Returns:
            (4,) joint torques [N m], saturated; the last safe command if the input is rejected
            (wrong shape, NaN/Inf, an angle or pad force out of bounds: `limits.hand_state`; see
            `rejected_inputs` / `last_rejection`).
        """
        if type(q_rad) is not np.ndarray:
            q_rad = np.asarray(q_rad, dtype=float)
        if type(tactile_n) is not np.ndarray:
            tactile_n = np.asarray(tactile_n, dtype=float)
        if q_rad.shape != (4,) or tactile_n.shape != (3,):
            return self.reject("q_rad must have shape (4,) and tactile_n (3,)")
        q0, q1, q2, q3 = q_rad.tolist()
        u1, u2, u3 = tactile_n.tolist()
        if not math.isfinite(q0 + q1 + q2 + q3 + u1 + u2 + u3 + time_s):
            return self.reject("NaN or Inf in q_rad, tactile_n or time_s")
        if not (_S_LO <= q0 <= _S_HI and _P_LO <= q1 <= _P_HI and _P_LO <= q2 <= _P_HI and _P_LO <= q3 <= _P_HI
                and 0.0 <= u1 <= _F_HI and 0.0 <= u2 <= _F_HI and 0.0 <= u3 <= _F_HI):
            return self.reject(limits.hand_state((q0, q1, q2, q3), (u1, u2, u3)))
        self._last_fresh = time_s if now_s is None else now_s
        self.watchdog_active = False
        self.ticks += 1
        if self._stage == IDLE:
            return self._cmd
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
        l0, l1, l2, l3 = self._lim
        if abs(c0) > l0 or abs(c1) > l1 or abs(c2) > l2 or abs(c3) > l3:
            self.saturated_ticks += 1
            c0 = min(max(c0, -l0), l0)
            c1 = min(max(c1, -l1), l1)
            c2 = min(max(c2, -l2), l2)
            c3 = min(max(c3, -l3), l3)
        cmd = self._cmd
        cmd[0] = c0
        cmd[1] = c1
        cmd[2] = c2
        cmd[3] = c3
        return cmd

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

    def reject(self, reason: str) -> np.ndarray:
        """Count a bad input (reason names it) and return the last safe command (4,) [N m]."""
        self.rejected_inputs += 1
        self.last_rejection = reason
        return self._cmd

    # ----------------------------------------------------------------- watchdog
    def check_watchdog(self, now_s: float) -> np.ndarray | None:
        """Safe command (4,) [N m] if no fresh state for more than watchdog_s, else None.

        now_s is on the clock of `update`'s now_s (or time_s). 'hold' repeats the last command,
        'open' drives the fingers open with open_torque_nm and leaves the spread unactuated.
        Counts one trip per silence; the next valid update ends it.
        """
        if self._last_fresh is None or now_s - self._last_fresh <= self.params.watchdog_s:
            return None
        if not self.watchdog_active:
            self.watchdog_active = True
            self.watchdog_trips += 1
            if self.params.watchdog_action == "open":
                lim = self.params.torque_limit_nm
                self._safe[:] = np.clip(np.array([0.0, -1.0, -1.0, -1.0]) * self.params.open_torque_nm,
                                        -lim, lim)
            else:
                self._safe[:] = self._cmd
        return self._safe
