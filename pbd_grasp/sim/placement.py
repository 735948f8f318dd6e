"""Hand placement: approach vectors (paper section 4) to palm poses, the table test, and the march of
the hand along its approach until just before contact (`HandPlacement`, part of HandSimulator).

The palm frame (models/barrett_hand) has +z along the palm normal, i.e. the direction the hand moves
when it approaches. An approach (theta, phi, psi, standoff) puts the palm centre at
``c + standoff * u`` with ``u = (sin theta cos phi, sin theta sin phi, cos theta)`` in the object frame,
its +z pointing at the object centre c (-u), and its +x axis turned by psi about the approach axis from
the spherical unit vector e_theta (so psi = 0 lines F3 -> F1/F2 up with e_phi).
"""
from __future__ import annotations

import mujoco
import numpy as np

from pbd_grasp.robot import limits
from pbd_grasp.sim.scene import DISTAL_RATIO, TABLE_TOP_Z, table_to_world
from pbd_grasp.vocabulary import DISCARDED_REACH, DISCARDED_TABLE, PLACED, Approach, TablePose


def rot_z(angle_rad: float) -> np.ndarray:
    """(3, 3) rotation about +z."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def approach_frame(approach: Approach, object_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit approach position vector u (3,) and palm rotation (3, 3) (columns x, y, z) in the world.

    Args:
        approach: the approach in the object frame; object_rot: (3, 3) world-from-object rotation.
    """
    st, ct = np.sin(approach.theta), np.cos(approach.theta)
    sp, cp = np.sin(approach.phi), np.cos(approach.phi)
    u = np.array([st * cp, st * sp, ct])
    e_theta = np.array([ct * cp, ct * sp, -st])
    e_phi = np.array([-sp, cp, 0.0])
    z = -u
    x = np.cos(approach.psi) * e_theta + np.sin(approach.psi) * e_phi
    y = np.cross(z, x)
    return object_rot @ u, object_rot @ np.column_stack([x, y, z])


def mat_to_quat(rot: np.ndarray) -> np.ndarray:
    """(4,) quaternion (w, x, y, z) of a (3, 3) rotation matrix."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).reshape(9))
    return quat


class TableProbe:
    """Analytic test of whether any hand collision geom reaches below the table top.

    Needed because the palm is a mocap body: MuJoCo does not collide it with the (static) table.
    """

    def __init__(self, model: mujoco.MjModel, geom_ids: np.ndarray, table_top_z: float,
                 half_extent: tuple[float, float]):
        self.ids = np.asarray(geom_ids)
        self.size = model.geom_size[self.ids].copy()
        kind = model.geom_type[self.ids]
        self._masks = [kind == mujoco.mjtGeom.mjGEOM_BOX, kind == mujoco.mjtGeom.mjGEOM_CYLINDER,
                       kind == mujoco.mjtGeom.mjGEOM_CAPSULE]  # anything else: a sphere
        self.top_z = table_top_z
        self.half = np.asarray(half_extent)

    def hits(self, data: mujoco.MjData) -> bool:
        """True if a geom above the table's footprint dips below its top (needs mj_kinematics)."""
        centre = data.geom_xpos[self.ids]
        rot_z_row = data.geom_xmat[self.ids][:, 6:9]  # third row of each rotation: z components
        axis_z = np.abs(rot_z_row[:, 2])
        # Half height of each geom along world z: boxes sum |R_zk| h_k; cylinders (radius size[0],
        # half length size[1]) reach axis_z h + r sqrt(1 - axis_z^2); capsules axis_z h + r;
        # spheres r.
        r, h = self.size[:, 0], self.size[:, 1]
        box_depth = np.einsum("ij,ij->i", np.abs(rot_z_row), self.size)
        cyl_depth = axis_z * h + r * np.sqrt(np.clip(1 - axis_z ** 2, 0, 1))
        depth = np.select(self._masks, [box_depth, cyl_depth, axis_z * h + r], default=r)
        over = np.all(np.abs(centre[:, :2]) <= self.half, axis=1)
        return bool(np.any(over & (centre[:, 2] - depth < self.top_z)))


class HandPlacement:
    """HandSimulator's hand placement: the palm put on an approach of the target and moved along it
    until just before contact; the fingers set to a preshape. Uses the simulator's model, data and
    index arrays (HandSimulator._index)."""

    def _set_fingers(self, spread: float, prox: np.ndarray, dist: np.ndarray) -> None:
        d = self.data
        d.qpos[self._qadr[0]] = spread
        d.qpos[self._f2_spread_q] = spread
        d.qpos[self._prox_q] = prox
        d.qpos[self._dist_q] = dist

    def _object_frame(self, pose: TablePose) -> tuple[np.ndarray, np.ndarray]:
        pos, _ = table_to_world(pose, self.target, self.variant, self._height_scale(self.target))
        return pos, rot_z(pose.phi)
    def _touching(self) -> np.ndarray:
        """(ncon,) bool: contacts between a hand geom and any object (needs mj_collision)."""
        con = self.data.contact
        g1, g2 = con.geom1, con.geom2
        return ((self._hand_geom[g1] & self._object_geom[g2])
                | (self._hand_geom[g2] & self._object_geom[g1]))

    def _collide(self) -> None:
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)

    def arm_distance_m(self, approach: Approach, believed_pose: TablePose | None = None) -> float:
        """Distance [m] from the arm's shoulder to where its reach is measured (wrist_offset_m behind
        the palm) when the palm starts on `approach` (planned for `believed_pose`, default the true
        pose); more than reach_m is out of reach. Pure geometry: the scene is not changed."""
        centre, obj_rot = self._object_frame(believed_pose or self.object_pose(self.target))
        u, _ = approach_frame(approach, obj_rot)
        wrist = centre + (approach.standoff + self.params.wrist_offset_m) * u
        return float(np.linalg.norm(wrist - np.asarray(self.params.arm_base_m)))

    def place_hand(self, approach: Approach, preshape_rad: np.ndarray,
                   believed_pose: TablePose | None = None, fixed_hand: bool = False) -> str:
        """Put the hand on an approach of the target and move it along the approach until just before
        contact with an object.

        Args:
            approach: in the target's frame, computed from `believed_pose` if given (pose-estimation
                errors enter here), else from the true pose.
            preshape_rad: (4,) spread, f1, f2, f3 proximal angles [rad] (distal = proximal / 3).
            fixed_hand: the hand is placed once for the believed pose and not moved again: the
                approach stops where it would touch the target standing at `believed_pose`, and the
                target then stands at its true pose (paper Fig. 10: the hand placed for the nominal
                bottle, the bottle moved on a grid). False: the approach stops at the target as it is.
        Returns:
            PLACED; DISCARDED_REACH when the start is beyond the arm's reach (`arm_distance_m`) or
            inside an object, or (fixed_hand) the target at its true pose is inside the hand;
            DISCARDED_TABLE when the start is below the table top (the approach comes through the
            table) or the hand touches the table at the start or on the way.
        """
        limits.approach(approach)
        if believed_pose is not None:
            limits.table_pose("believed pose", believed_pose)
        if fixed_hand and believed_pose is not None:
            true_pose = self.object_pose(self.target)
            self.move_object(self.target, believed_pose)
            try:
                placed = self.place_hand(approach, preshape_rad)
            finally:
                self.move_object(self.target, true_pose)
            self._collide()
            if placed == PLACED and self._touching().any():
                placed = self._discard(DISCARDED_REACH, "the object at its true pose is inside the hand "
                                                        "placed for its believed pose")
            mujoco.mj_forward(self.model, self.data)
            return placed
        pre = self._check_preshape(preshape_rad)
        self.placement_message = ""
        centre, obj_rot = self._object_frame(believed_pose or self.object_pose(self.target))
        u, palm_rot = approach_frame(approach, obj_rot)
        self._palm_rot = palm_rot
        d = self.data
        d.qvel[:] = 0.0
        self._set_fingers(pre[0], pre[1:], pre[1:] * DISTAL_RATIO)
        self._release_breakaway()
        d.mocap_quat[0] = mat_to_quat(palm_rot)
        start = centre + approach.standoff * u
        distance = self.arm_distance_m(approach, believed_pose)
        beyond_reach = distance > self.params.reach_m
        if beyond_reach or start[2] < TABLE_TOP_Z:
            d.mocap_pos[0] = start
            mujoco.mj_forward(self.model, d)
            if beyond_reach:
                return self._discard(DISCARDED_REACH, f"the arm would need to reach {distance:.3f} m from its "
                                                      f"shoulder, beyond its reach of {self.params.reach_m} m")
            return self._discard(DISCARDED_TABLE, f"the start is {TABLE_TOP_Z - start[2]:.3f} m below "
                                                  "the table top (the approach comes through the table)")

        def blocked(s: float) -> str | None:
            d.mocap_pos[0] = centre + s * u
            self._collide()
            if self._probe.hits(d):
                return DISCARDED_TABLE
            return "object" if self._touching().any() else None

        s_free = approach.standoff
        hit = blocked(s_free)
        if hit is not None:  # the start itself is in the table (table) or in an object (unreachable)
            mujoco.mj_forward(self.model, d)
            if hit == DISCARDED_TABLE:
                return self._discard(DISCARDED_TABLE, "the hand touches the table at the start")
            return self._discard(DISCARDED_REACH, "the hand starts inside an object")
        s_hit = None
        while hit is None and s_free > 0.0:
            s = max(s_free - self.params.march_step_m, 0.0)
            hit = blocked(s)
            if hit is None:
                s_free = s
            elif hit == DISCARDED_TABLE:
                mujoco.mj_forward(self.model, d)
                return self._discard(DISCARDED_TABLE, f"the hand hits the table {s:.3f} m from the object's "
                                                      "centre, before it reaches the object")
            else:
                s_hit = s
        if s_hit is not None:  # bisect the contact to 0.1 mm, then back off by the gap
            while s_free - s_hit > 1e-4:
                mid = 0.5 * (s_free + s_hit)
                if blocked(mid) is None:
                    s_free = mid
                else:
                    s_hit = mid
            s_free = min(s_free + self.params.gap_m, approach.standoff)
        d.mocap_pos[0] = centre + s_free * u
        mujoco.mj_forward(self.model, d)
        return PLACED

    def _discard(self, outcome: str, why: str) -> str:
        self.placement_message = why
        return outcome

    def retract(self, distance_m: float) -> None:
        """Move the hand back along its approach axis by distance_m [m] (precision grasps)."""
        self.data.mocap_pos[0] -= distance_m * self._palm_rot[:, 2]
        mujoco.mj_forward(self.model, self.data)

    def _check_preshape(self, preshape_rad) -> np.ndarray:
        """(4,) preshape; ValueError naming the angle outside its joint's range (pbd_grasp.robot.limits)."""
        pre = np.asarray(preshape_rad, dtype=float).reshape(-1)
        if pre.shape != (4,):
            raise ValueError(f"preshape must be 4 angles (spread, f1, f2, f3) [rad], got {pre}")
        return np.array(limits.preshape("preshape", tuple(pre.tolist())))
