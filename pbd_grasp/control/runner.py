"""Runs any control law (pbd_grasp.control.law) tick by tick, safely: the part of the controller that is
not the law, shared by the controller node and the in-process episode (pbd_grasp.learning.execution).

Per tick `LawRunner.update` checks the state (shapes (4,) / (3,), finite, within the hand's bounds:
`limits.hand_state`; a bad state is counted and answered with the last command), steps the law, and
checks its answer: a law that raises, returns NaN or Inf, a shape other than (4,), or spends more
than `budget_s` of CPU time on `OVERRUNS` consecutive ticks stops the episode: from that tick on the
runner answers zero torques without calling the law, `law_failure` names the law and the tick
("law 'my_law' returned NaN at tick 812") and the phase is failed, until the next `reset`. Torques
are saturated at the motors' limits (limits.TORQUE_LIMIT_NM). A wall-clock watchdog
(`check_watchdog`) gives the safe command when states stop arriving.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from pbd_grasp.control.law import ControlLaw, Setpoints, clip_into
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import FAILED, IDLE, SETTLED, TICK_S, WATCHDOG

# The bounds of a plausible state (limits.hand_state), unpacked for the per-tick check.
_S_LO, _S_HI = (b + s * limits.STATE_MARGIN_RAD for b, s in zip(limits.SPREAD_RANGE_RAD, (-1, 1)))
_P_LO, _P_HI = (b + s * limits.STATE_MARGIN_RAD for b, s in zip(limits.PROXIMAL_RANGE_RAD, (-1, 1)))
_F_HI = limits.MAX_PAD_FORCE_N
WATCHDOG_ACTIONS = ("hold", "open")
OVERRUNS = 2  # consecutive ticks over the budget that stop the episode (one may be a GC pause)


@dataclass(frozen=True)
class Watchdog:
    """watchdog_s: no fresh state this long -> safe command [s] (> 0); action: 'hold' (repeat the
    last command) or 'open' (open the fingers with open_torque_nm [N m], spread unactuated)."""

    watchdog_s: float = 0.1
    watchdog_action: str = "hold"
    open_torque_nm: float = 0.2

    def __post_init__(self) -> None:
        if not (math.isfinite(self.watchdog_s) and self.watchdog_s > 0.0):
            raise ValueError(f"watchdog_s must be finite and > 0 [s], got {self.watchdog_s!r}")
        if self.watchdog_action not in WATCHDOG_ACTIONS:
            raise ValueError(f"watchdog_action must be one of {WATCHDOG_ACTIONS}, got {self.watchdog_action!r}")
        if not (math.isfinite(self.open_torque_nm) and self.open_torque_nm >= 0.0):
            raise ValueError(f"open_torque_nm must be finite and >= 0 [N m], got {self.open_torque_nm!r}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> "Watchdog":
        """From the node's parameters (other keys ignored)."""
        return cls(**{k: values[k] for k in ("watchdog_s", "watchdog_action", "open_torque_nm") if k in values})


class LawRunner:
    """One law, run safely (module docstring). name: the law's registered name (in messages)."""

    def __init__(self, law: ControlLaw, name: str, watchdog: Watchdog | None = None,
                 budget_s: float = TICK_S) -> None:
        self.law = law
        self.name = name
        self.watchdog = watchdog or Watchdog()
        self.budget_s = budget_s
        self._cmd = np.zeros(4)  # returned command [N m]
        self._safe = np.zeros(4)  # watchdog command [N m]
        self._active = False  # reset since construction
        self._last_fresh: float | None = None
        self._clear()

    def _clear(self) -> None:
        self.ticks = 0
        self.episode_tick = 0  # index of the next tick of the episode
        self.rejected_inputs = 0
        self.watchdog_trips = 0
        self.saturated_ticks = 0
        self.last_rejection = ""
        self.law_failure = ""
        self.watchdog_active = False
        self._overruns = 0
        self._cmd[:] = 0.0

    def configure(self, values: Mapping[str, Any]) -> None:
        """New parameter values for the law (checked by the caller); take effect at the next reset."""
        self.law.configure(values)

    def reset(self, setpoints: Setpoints) -> None:
        """Start a grasp: the law reset to `setpoints`, counters and any law failure cleared."""
        self._clear()
        self._last_fresh = None
        self.law.reset(setpoints)
        self._active = True

    # ----------------------------------------------------------------- status
    @property
    def phase(self) -> str:
        """The law's phase; watchdog, then a failure of the law itself, take precedence."""
        if self.watchdog_active:
            return WATCHDOG
        if self.law_failure:
            return FAILED
        return self.law.phase if self._active else IDLE

    @property
    def failure(self) -> str:
        """'' or why the episode failed (the runner's stop of a broken law, else the law's own)."""
        return self.law_failure or self.law.failure

    @property
    def failed(self) -> bool:
        return bool(self.failure)

    @property
    def settled(self) -> bool:
        return self.phase == SETTLED

    @property
    def grasp_force_n(self) -> float:
        return self.law.grasp_force_n

    @property
    def force_setpoint_n(self) -> float:
        return self.law.force_setpoint_n

    @property
    def contact_time_s(self) -> float | None:
        return self.law.contact_time_s

    @property
    def error(self) -> list[float]:
        return [float(v) for v in self.law.error]

    @property
    def command(self) -> np.ndarray:
        """The last command (4,) [N m] (the buffer `update` returns)."""
        return self._cmd

    # ----------------------------------------------------------------- the tick
    def update(self, q_rad, tactile_n, time_s: float, now_s: float | None = None,
               tick: int | None = None) -> np.ndarray:
        """One tick: q_rad (4,) [rad], tactile_n (3,) [N], time_s: simulated time of the state [s];
        now_s: the watchdog's clock when the state arrived [s] (default time_s); tick: the lane's tick
        id of the state, named in a failure (default the law's own count of the episode's ticks).
        Returns the (4,) command [N m] (the same buffer every tick: copy it to keep it)."""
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
        if not self._active or self.law_failure:
            return self._cmd
        if tick is None:
            tick = self.episode_tick
        self.episode_tick += 1
        start = time.thread_time()
        try:
            out = self.law.update(q_rad, tactile_n, time_s)
        except Exception as exc:  # noqa: BLE001 - any error of the law stops its episode, named
            return self._stop(f"raised {type(exc).__name__}: {exc}", tick)
        spent = time.thread_time() - start
        if spent > self.budget_s:
            self._overruns += 1
            if self._overruns >= OVERRUNS:
                return self._stop(f"took {spent * 1e3:.2f} ms of CPU time (the tick is {self.budget_s * 1e3:g} ms)",
                                  tick)
        else:
            self._overruns = 0
        if type(out) is not np.ndarray or out.shape != (4,):
            shape = getattr(out, "shape", None)
            return self._stop(f"returned {type(out).__name__}" + (f" of shape {shape}" if shape is not None else "")
                              + " instead of a (4,) array", tick)
        c0, c1, c2, c3 = out.tolist()
        if not math.isfinite(c0 + c1 + c2 + c3):
            return self._stop("returned NaN" if math.isnan(c0 + c1 + c2 + c3) else "returned Inf", tick)
        if clip_into(self._cmd, c0, c1, c2, c3, limits.TORQUE_LIMIT_NM):
            self.saturated_ticks += 1
        return self._cmd

    def _stop(self, what: str, tick: int) -> np.ndarray:
        """The law broke at episode tick `tick`: zero torques from now on, the failure named."""
        self.law_failure = f"law '{self.name}' {what} at tick {tick}"
        self._cmd[:] = 0.0
        return self._cmd

    def reject(self, reason: str) -> np.ndarray:
        """Count a bad input (reason names it) and return the last command (4,) [N m]."""
        self.rejected_inputs += 1
        self.last_rejection = reason
        return self._cmd

    # ----------------------------------------------------------------- watchdog
    def check_watchdog(self, now_s: float) -> np.ndarray | None:
        """Safe command (4,) [N m] if no fresh state for more than watchdog_s, else None.

        now_s is on the clock of `update`'s now_s (or time_s). Counts one trip per silence; the next
        valid update ends it."""
        w = self.watchdog
        if self._last_fresh is None or now_s - self._last_fresh <= w.watchdog_s:
            return None
        if not self.watchdog_active:
            self.watchdog_active = True
            self.watchdog_trips += 1
            if w.watchdog_action == "open":
                lim = np.array(limits.TORQUE_LIMIT_NM)
                self._safe[:] = np.clip(np.array([0.0, -1.0, -1.0, -1.0]) * w.open_torque_nm, -lim, lim)
            else:
                self._safe[:] = self._cmd
        return self._safe
