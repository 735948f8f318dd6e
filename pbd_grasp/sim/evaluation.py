"""HandSimulator's grasp evaluation: the contacts between the hand and the target (the inputs of
pbd_grasp.robot.quality) and the outcome they give. Table contacts are not counted."""
from __future__ import annotations

import mujoco
import numpy as np

from pbd_grasp.robot.quality import grasp_quality
from pbd_grasp.vocabulary import FAILED, FORCE_CLOSURE, SIMULATION_ERROR, Contacts, GraspOutcome


class Evaluation:
    """Contacts and quality of HandSimulator's current state."""

    def _hand_target_contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(ncon,) geom1 and geom2 of the current contacts and (ncon,) bool masks: the hand's geom first
        and the target's second (obj_second), or the other way round (obj_first)."""
        d = self.data
        ncon = d.ncon
        g1, g2 = d.contact.geom1[:ncon], d.contact.geom2[:ncon]
        return g1, g2, self._hand_geom[g1] & self._target_geom[g2], self._hand_geom[g2] & self._target_geom[g1]

    def contact_count(self) -> int:
        """How many contacts the hand has with the target object now (no forces computed)."""
        _, _, obj_second, obj_first = self._hand_target_contacts()
        return int(np.count_nonzero(obj_second | obj_first))

    def contacts(self) -> Contacts:
        """Contacts between the hand and the target object (world frame, normals into the object)."""
        m, d = self.model, self.data
        con = d.contact
        g1, g2, obj_second, obj_first = self._hand_target_contacts()
        idx = np.flatnonzero(obj_second | obj_first)
        normals = con.frame[idx, :3] * np.where(obj_second[idx], 1.0, -1.0)[:, None]
        force = np.zeros(len(idx))
        out = np.zeros(6)
        for k, i in enumerate(idx):
            mujoco.mj_contactForce(m, d, int(i), out)
            force[k] = out[0]
        bodies = tuple(self._hand_body_of_geom[int(g1[i] if obj_second[i] else g2[i])] for i in idx)
        return Contacts(positions_m=con.pos[idx].copy(), normals=normals, mu=con.friction[idx, 0].copy(),
                        bodies=bodies, normal_force_n=force)

    def evaluate(self) -> GraspOutcome:
        """Quality of the current grasp: FORCE_CLOSURE if the hand contacts alone are force closure,
        FAILED otherwise, SIMULATION_ERROR after divergence."""
        state = self.state()
        if self.diverged:
            return GraspOutcome(SIMULATION_ERROR, sim_time_s=state.time_s, final_q_rad=state.q_rad,
                                message="simulation diverged (NaN or MuJoCo warning)")
        contacts = self.contacts()
        eps, vol, fc = grasp_quality(contacts.positions_m, contacts.normals, contacts.mu,
                                     self.data.xipos[self._target_body], self._max_radius)
        return GraspOutcome(FORCE_CLOSURE if fc else FAILED, epsilon_l1=eps, volume_l1=vol,
                            grasp_force_n=float(contacts.normal_force_n.sum()), sim_time_s=state.time_s,
                            final_q_rad=state.q_rad, contacts=contacts,
                            message=f"{len(contacts.mu)} hand contacts")
