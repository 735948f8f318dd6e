"""HandSimulator's stepping: joint torques in, one 1 ms MuJoCo step with the BarrettHand's breakaway
(TorqueSwitch), the hand's state and tactile readings out; the target's speed (early stopping reads it)."""
from __future__ import annotations

import mujoco
import numpy as np

from pbd_grasp.sim.scene import DISTAL_RATIO
from pbd_grasp.vocabulary import HandState


class Stepping:
    """The 1 kHz part of HandSimulator. Uses the simulator's model, data and the views and index arrays
    cached by HandSimulator._index."""

    def _release_breakaway(self) -> None:
        self.data.eq_active[self._eq_couple] = True
        self.data.eq_active[self._eq_lock] = False
        self._broken = [False, False, False]
        self._any_broken = False
        self._ctrl_view[4:] = 0.0

    def open_hand(self) -> HandState:
        """Stop the hand and open its fingers at once (spread kept; proximal and distal joints at 0,
        the hand's joint velocities and motor commands 0, breakaway released): the hand after a
        canceled grasp. Objects stay where they are; time does not advance."""
        self._release_breakaway()
        self._ctrl_view[:] = 0.0
        zero = np.zeros(3)
        self._set_fingers(float(self._qpos[self._qadr[0]]), zero, zero)
        self._qvel[self._dadr] = 0.0
        mujoco.mj_forward(self.model, self.data)
        return self.state()

    def step(self, torque_nm: np.ndarray) -> HandState:
        """Apply joint torques (4,) [N m] (spread, f1, f2, f3; positive closes) for one 1 ms step.

        Breakaway (TorqueSwitch): while a finger closes and its proximal link is pressed by more than
        breakaway_force_n, the proximal joint locks and the motor drives the distal joint; it
        re-engages when the finger opens back to the 1:3 relation. After divergence (NaN, MuJoCo
        warning) the simulator stops stepping and `diverged` stays True.
        """
        if self.diverged:
            return self.state()
        d = self.data
        touch, limit = self._prox_touch, self._break_limit
        if self._any_broken or touch[0] > limit or touch[1] > limit or touch[2] > limit:
            self._switch_torque(torque_nm)
        else:  # fast path: all fingers coupled, motors on the proximal joints
            self._ctrl_view[:4] = torque_nm
        mujoco.mj_step(self.model, d)
        self.tick += 1
        # MuJoCo resets the data on a bad acceleration (time restarts); other warnings checked
        # every 64 ticks to keep the 1 kHz loop cheap.
        now = d.time
        if now < self._last_time or ((self.tick & 63) == 0 and d.warning.number.any()):
            self.diverged = True
        self._last_time = now
        return self.state()

    def _switch_torque(self, tau) -> None:
        """Breakaway bookkeeping and torque routing (proximal motor vs distal motor) per finger.

        Works on Python floats and writes the 7 controls at once: numpy scalar reads and writes cost
        ~0.1 us each, and this runs every tick while a finger is broken away.
        """
        d, qpos = self.data, self._qpos
        limit = self._break_limit
        taus = tau.tolist() if type(tau) is np.ndarray else [float(v) for v in tau]
        touch = self._prox_touch.tolist()
        broken = self._broken
        ctrl = [taus[0], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # spread, 3 proximal motors, 3 distal motors
        for i in range(3):
            t = taus[i + 1]
            if not broken[i]:
                if t > 0.0 and touch[i] > limit:
                    self.model.eq_data[self._eq_lock[i], 0] = qpos[self._prox_q[i]]
                    d.eq_active[self._eq_couple[i]] = False
                    d.eq_active[self._eq_lock[i]] = True
                    broken[i] = True
            elif t <= 0.0 and qpos[self._dist_q[i]] <= qpos[self._prox_q[i]] * DISTAL_RATIO:
                d.eq_active[self._eq_couple[i]] = True
                d.eq_active[self._eq_lock[i]] = False
                broken[i] = False
            ctrl[4 + i if broken[i] else 1 + i] = t
        self._ctrl_view[:7] = ctrl
        self._any_broken = broken[0] or broken[1] or broken[2]

    def state(self) -> HandState:
        """Current sensor readings (fresh arrays; ~1 us: positional fields, intp indices)."""
        qpos = self._qpos
        # field order of HandState: q_rad, qd_rad_s, joint_positions_rad, tactile_n, time_s, tick
        # (positional: keyword arguments cost ~0.3 us more per tick)
        return HandState(qpos[self._q_idx], self._qvel[self._qd_idx], qpos[self._qadr],
                         self._sens[0:3].copy(), self.data.time, self.tick)

    def target_speed(self) -> tuple[float, float]:
        """Linear [m/s] and angular [rad/s] speed of the grasp target (its free joint's velocity)."""
        dof = self.model.body_dofadr[self._target_body]
        v = self._qvel[dof:dof + 6]
        return float(np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])), float(np.sqrt(v[3] * v[3] + v[4] * v[4]
                                                                                     + v[5] * v[5]))
