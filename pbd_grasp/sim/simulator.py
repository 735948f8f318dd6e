"""The hand simulator: BarrettHand + objects on the table in MuJoCo, stepped at 1 ms.

Two ways to grasp:
- dynamic: `place_hand`, then `step(torques)` for every 1 ms tick (the hybrid controller's loop),
  then `evaluate()`;
- kinematic (GraspIt!'s auto-grasp): `place_hand`, then `kinematic_close(preshape)`; the object stays
  fixed and each finger closes until its links touch something.

A grasp counts as FORCE_CLOSURE when the contacts between the hand and the target object alone
(table contacts are not counted) are force closure by `pbd_grasp.robot.quality.grasp_quality`: then the hand
could resist any wrench on the object, so it holds it; the object is not lifted.
"""
from __future__ import annotations

import mujoco
import numpy as np

from pbd_grasp.robot import limits
from pbd_grasp.robot.sim_settings import SimParams
from pbd_grasp.sim import scene
from pbd_grasp.sim.auto_grasp import AutoGrasp
from pbd_grasp.sim.evaluation import Evaluation
from pbd_grasp.sim.placement import HandPlacement, TableProbe
from pbd_grasp.sim.rendering import Rendering
from pbd_grasp.sim.scene import FINGERS
from pbd_grasp.sim.stepping import Stepping
from pbd_grasp.vocabulary import JOINT_NAMES, PAD_NAMES, ObjectPlacement, TablePose

HOME_POS = np.array([0.0, 0.6, 1.4])  # [m] palm out of the camera's view, pointing down
HOME_QUAT = np.array([0.0, 1.0, 0.0, 0.0])


class HandSimulator(HandPlacement, Stepping, Evaluation, AutoGrasp, Rendering):
    """BarrettHand BH8-280 + objects on the table.

    This class builds the scene and indexes the model (`reset`, `_index`), moves objects and reads
    their poses; each other job is one part: HandPlacement (pbd_grasp.sim.placement), Stepping
    (stepping: torques, breakaway, state and tactile), Evaluation (evaluation: contacts, quality),
    AutoGrasp (auto_grasp: the kinematic close) and Rendering (rendering: images, camera models).

    Args:
        objects: the objects on the table (any subset of OBJECTS, each once).
        variant: 'primitive' or 'detailed' models.
        target: the object to grasp (default: the first).
        params: SimParams.
    Raises:
        ValueError: unknown object/variant, pose off the table, target not in the scene.
    """

    def __init__(self, objects: list[ObjectPlacement], variant: str = "primitive",
                 target: str | None = None, params: SimParams | None = None):
        self.params = params or SimParams()
        self.reset(objects, variant, target)

    # ------------------------------------------------------------------ scene
    @staticmethod
    def validate(objects: list[ObjectPlacement], variant: str, target: str | None = None) -> str:
        """Check a scene without building it; returns the target. Raises ValueError naming what is
        wrong (unknown object or variant, a pose off the table, a repeated object, a missing target)."""
        return scene.validate_scene(tuple(o.name for o in objects), [o.pose for o in objects], variant, target)

    def reset(self, objects: list[ObjectPlacement], variant: str = "primitive",
              target: str | None = None) -> None:
        """Rebuild the scene: objects at rest on the table, hand at home, fingers open, time 0."""
        names = tuple(o.name for o in objects)
        self.target = self.validate(objects, variant, target)
        self.variant = variant
        self.names = names
        m = self.model = scene.build_model(names, variant, self.target, self.params.object_scale)
        d = self.data = mujoco.MjData(m)
        self._index()
        for o in objects:
            self.move_object(o.name, o.pose)
        d.mocap_pos[0], d.mocap_quat[0] = HOME_POS, HOME_QUAT
        mujoco.mj_forward(m, d)
        self._max_radius = scene.max_radius(m, d, self._target_body)
        self.tick = 0
        self.diverged = False
        self.placement_message = ""  # why the last place_hand discarded its approach
        self._renderers: dict = {}

    def _index(self) -> None:
        m = self.model
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINT_NAMES]
        self._qadr = m.jnt_qposadr[jid]
        self._dadr = m.jnt_dofadr[jid]
        # intp index arrays: numpy converts int32 ones on every fancy index (~0.4 us each per tick)
        self._qadr = self._qadr.astype(np.intp)
        self._q_idx = self._qadr[[0, 1, 3, 5]]
        self._qd_idx = self._dadr[[0, 1, 3, 5]].astype(np.intp)
        self._prox_q, self._dist_q = self._qadr[[1, 3, 5]].tolist(), self._qadr[[2, 4, 6]].tolist()
        f2s = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "f2_spread")
        self._f2_spread_q = m.jnt_qposadr[f2s]
        eq = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, n)  # noqa: E731
        self._eq_couple = [eq(f"{f}_coupling") for f in FINGERS]
        self._eq_lock = [eq(f"{f}_lock") for f in FINGERS]
        sens = lambda n: m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, n)]  # noqa: E731
        self._pad_adr = np.array([sens(p) for p in PAD_NAMES])
        self._prox_touch_adr = np.array([sens(f"{f}_proximal_touch") for f in FINGERS])
        hand_root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "palm")
        hand_bodies = [b for b in range(m.nbody) if self._is_below(b, hand_root)]
        self._hand_geom = np.isin(m.geom_bodyid, hand_bodies) & (m.geom_contype > 0)
        self._hand_body_of_geom = {g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
                                   for g in np.flatnonzero(self._hand_geom)}
        self._body = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in self.names}
        self._target_body = self._body[self.target]
        self._target_geom = m.geom_bodyid == self._target_body
        self._object_geom = np.isin(m.geom_bodyid, list(self._body.values()))
        # Per finger: which of its collision geoms are proximal (True) or distal (False).
        self._finger_geoms = []
        for f in FINGERS:
            ids = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{f}_{part}"): part
                   for part in ("proximal", "distal")}
            self._finger_geoms.append({g: ids[m.geom_bodyid[g]] for g in range(m.ngeom)
                                       if m.geom_bodyid[g] in ids and m.geom_contype[g] > 0})
        self._probe = TableProbe(m, np.flatnonzero(self._hand_geom), scene.TABLE_TOP_Z,
                                 limits.TABLE_HALF_EXTENT_M)
        self._prox_limit = m.jnt_range[jid[1], 1]
        self._dist_limit = m.jnt_range[jid[2], 1]
        self._broken = [False, False, False]
        self._break_limit = self.params.breakaway_limit_n
        # Views into MjData, cached: attribute access costs ~0.3 us each in the 1 kHz loop.
        d = self.data
        self._qpos, self._qvel, self._sens, self._ctrl_view = d.qpos, d.qvel, d.sensordata, d.ctrl
        self._last_time = 0.0
        self._any_broken = False
        # Sensor layout (bh280.xml): pads 0:3, proximal touch 3:6.
        if list(self._pad_adr) != [0, 1, 2] or list(self._prox_touch_adr) != [3, 4, 5]:
            raise RuntimeError("unexpected sensor layout in bh280.xml")
        if m.nu != 7:  # spread, 3 proximal motors, 3 distal motors (step's torque routing)
            raise RuntimeError(f"unexpected actuator count {m.nu} in bh280.xml (expected 7)")
        self._prox_touch = d.sensordata[3:6]
        self._palm_rot = np.eye(3)

    def _is_below(self, body: int, root: int) -> bool:
        while body > 0:
            if body == root:
                return True
            body = self.model.body_parentid[body]
        return False

    def object_pose(self, name: str) -> TablePose:
        """True pose of an object on the table (x, y [m] in the table frame, phi [rad] about +z)."""
        body = self._require(name)
        pos, mat = self.data.xpos[body], self.data.xmat[body].reshape(3, 3)
        return TablePose(float(pos[0]), float(pos[1]), float(np.arctan2(mat[1, 0], mat[0, 0])))

    def move_object(self, name: str, pose: TablePose) -> None:
        """Put an object (at rest, upright) at a new pose on the table (the teacher moves it)."""
        body = self._require(name)
        scene.validate_scene((name,), (pose,), self.variant, None)
        pos, quat = scene.table_to_world(pose, name, self.variant, self._height_scale(name))
        m, d = self.model, self.data
        jnt = m.body_jntadr[body]
        if jnt >= 0:
            adr, dof = m.jnt_qposadr[jnt], m.jnt_dofadr[jnt]
            d.qpos[adr:adr + 3], d.qpos[adr + 3:adr + 7] = pos, quat
            d.qvel[dof:dof + 6] = 0.0
        else:
            m.body_pos[body], m.body_quat[body] = pos, quat
        mujoco.mj_kinematics(m, d)

    def _require(self, name: str) -> int:
        if name not in self._body:
            raise ValueError(f"object {name!r} is not in the scene {list(self.names)}")
        return self._body[name]

    def _height_scale(self, name: str) -> float:
        """The z factor of `name`'s geometry (object_scale applies to the grasp target only)."""
        return float(self.params.object_scale[2]) if name == self.target else 1.0

    @property
    def proximal_limit_rad(self) -> float:
        """Upper limit of the fingers' proximal joints [rad]."""
        return float(self._prox_limit)

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Palm position (3,) [m] and quaternion (4,) (w, x, y, z) in the world."""
        return self.data.mocap_pos[0].copy(), self.data.mocap_quat[0].copy()
