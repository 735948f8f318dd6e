"""Hand placement geometry: approach vectors (paper section 4) to palm poses, and the table test.

The palm frame (models/barrett_hand) has +z along the palm normal, i.e. the direction the hand moves
when it approaches. An approach (theta, phi, psi, standoff) puts the palm centre at
``c + standoff * u`` with ``u = (sin theta cos phi, sin theta sin phi, cos theta)`` in the object frame,
its +z pointing at the object centre c (-u), and its +x axis turned by psi about the approach axis from
the spherical unit vector e_theta (so psi = 0 lines F3 -> F1/F2 up with e_phi).
"""
from __future__ import annotations

import mujoco
import numpy as np

from pbd_grasp.vocabulary import Approach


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
