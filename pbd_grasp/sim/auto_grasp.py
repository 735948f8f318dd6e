"""HandSimulator's kinematic grasp (GraspIt!'s auto-grasp): every finger closed from the preshape until
its links touch something, the object fixed; then the grasp evaluated."""
from __future__ import annotations

import time

import numpy as np

from pbd_grasp.sim.scene import DISTAL_RATIO
from pbd_grasp.vocabulary import GraspOutcome


class AutoGrasp:
    """`kinematic_close` of HandSimulator (uses its placement's `_set_fingers`, `_collide`, `retract`
    and `_check_preshape` and its evaluation's `evaluate`)."""

    def kinematic_close(self, preshape_rad: np.ndarray) -> GraspOutcome:
        """GraspIt!'s auto-grasp: from the current hand pose, close every finger until its links touch
        something (the object stays fixed); a blocked proximal link lets the distal link close on, as
        GraspIt!'s model of the Barrett's finger DOFs does (its BreakAwayDOF), whatever
        SimParams.breakaway says (that switch is the dynamic TorqueSwitch's); with
        SimParams.kinematic_breakaway off a finger stops when either link touches (the fixed coupling).
        Surfaces within contact_tolerance_m count as touching: the hand is moved that far forward
        along its approach for the close and the evaluation, and back afterwards. Returns the quality
        of the final contacts (contact forces are not meaningful here)."""
        wall = time.perf_counter()
        pre = self._check_preshape(preshape_rad)
        self.retract(-self.params.contact_tolerance_m)
        try:
            self._auto_grasp(pre)
            outcome = self.evaluate()
        finally:
            self.retract(self.params.contact_tolerance_m)
        outcome.wall_time_s = time.perf_counter() - wall
        return outcome

    def _auto_grasp(self, pre: np.ndarray) -> None:
        """The finger closing of `kinematic_close` from the (4,) preshape [rad]."""
        d = self.data
        prox, dist = pre[1:].copy(), pre[1:] * DISTAL_RATIO
        step = self.params.close_step_rad

        def finger_hits() -> tuple[np.ndarray, np.ndarray]:
            """(3,) bool each: proximal / distal link of each finger touches anything."""
            self._set_fingers(pre[0], prox, dist)
            self._collide()
            hit_p, hit_d = np.zeros(3, bool), np.zeros(3, bool)
            ncon = d.ncon
            geoms = np.concatenate([d.contact.geom1[:ncon], d.contact.geom2[:ncon]])
            for i, fg in enumerate(self._finger_geoms):
                for g in geoms:
                    part = fg.get(int(g))
                    if part == "proximal":
                        hit_p[i] = True
                    elif part == "distal":
                        hit_d[i] = True
            return hit_p, hit_d

        def advance(p, q, prox_moving, dist_moving, amount):
            """Close the moving links by `amount` [rad] (coupled distal follows its proximal)."""
            p = np.where(prox_moving, np.minimum(p + amount, self._prox_limit), p)
            q = np.where(prox_moving, p * DISTAL_RATIO, np.where(dist_moving, q + amount, q))
            return p, np.minimum(q, self._dist_limit)

        hit_p, hit_d = finger_hits()
        prox_moving = ~hit_p & ~hit_d
        dist_moving = ~hit_d
        while True:
            prox_moving &= ~hit_p & ~hit_d & (prox < self._prox_limit)
            dist_moving &= ~hit_d & (dist < self._dist_limit)
            if not self.params.kinematic_breakaway:  # the fixed coupling: the distal link moves with its proximal
                dist_moving &= prox_moving
            if not dist_moving.any():
                break
            base_p, base_d = prox.copy(), dist.copy()
            prox, dist = advance(base_p, base_d, prox_moving, dist_moving, step)
            hit_p, hit_d = finger_hits()
            # A finger is newly blocked when a link that moved now touches: the coupled finger on
            # either link, the broken-away finger on its distal link.
            new = np.where(prox_moving, hit_p | hit_d, hit_d & dist_moving)
            if new.any():  # bisect the increment of the newly blocked fingers to step / 32
                lo_a, hi_a = np.zeros(3), np.full(3, step)
                for _ in range(5):
                    mid = np.where(new, 0.5 * (lo_a + hi_a), hi_a)
                    prox, dist = advance(base_p, base_d, prox_moving, dist_moving, mid)
                    hp, hd = finger_hits()
                    touched = np.where(prox_moving, hp | hd, hd)
                    hi_a = np.where(new & touched, mid, hi_a)
                    lo_a = np.where(new & ~touched, mid, lo_a)
                prox, dist = advance(base_p, base_d, prox_moving, dist_moving, hi_a)
                hit_p, hit_d = finger_hits()
