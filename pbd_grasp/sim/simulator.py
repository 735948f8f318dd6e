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

import time

import mujoco
import numpy as np

from pbd_grasp.robot import limits
from pbd_grasp.robot.quality import grasp_quality
from pbd_grasp.robot.sim_settings import SimParams
from pbd_grasp.sim import scene
from pbd_grasp.sim.placement import TableProbe, approach_frame, mat_to_quat, rot_z
from pbd_grasp.vocabulary import (
    DISCARDED_REACH,
    DISCARDED_TABLE,
    FAILED,
    FORCE_CLOSURE,
    JOINT_NAMES,
    PAD_NAMES,
    PLACED,
    SIMULATION_ERROR,
    Approach,
    Contacts,
    GraspOutcome,
    HandState,
    ObjectPlacement,
    TablePose,
)

FINGERS = ("f1", "f2", "f3")
DISTAL_RATIO = 1.0 / 3.0  # distal / proximal angle before breakaway
HOME_POS = np.array([0.0, 0.6, 1.4])  # [m] palm out of the camera's view, pointing down
HOME_QUAT = np.array([0.0, 1.0, 0.0, 0.0])


class HandSimulator:
    """BarrettHand BH8-280 + objects on the table.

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

    # ------------------------------------------------------------------ placement
    def _set_fingers(self, spread: float, prox: np.ndarray, dist: np.ndarray) -> None:
        d = self.data
        d.qpos[self._qadr[0]] = spread
        d.qpos[self._f2_spread_q] = spread
        d.qpos[self._prox_q] = prox
        d.qpos[self._dist_q] = dist

    def _object_frame(self, pose: TablePose) -> tuple[np.ndarray, np.ndarray]:
        pos, _ = scene.table_to_world(pose, self.target, self.variant, self._height_scale(self.target))
        return pos, rot_z(pose.phi)

    def _height_scale(self, name: str) -> float:
        """The z factor of `name`'s geometry (object_scale applies to the grasp target only)."""
        return float(self.params.object_scale[2]) if name == self.target else 1.0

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
        if beyond_reach or start[2] < scene.TABLE_TOP_Z:
            d.mocap_pos[0] = start
            mujoco.mj_forward(self.model, d)
            if beyond_reach:
                return self._discard(DISCARDED_REACH, f"the arm would need to reach {distance:.3f} m from its "
                                                      f"shoulder, beyond its reach of {self.params.reach_m} m")
            return self._discard(DISCARDED_TABLE, f"the start is {scene.TABLE_TOP_Z - start[2]:.3f} m below "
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

    def target_speed(self) -> tuple[float, float]:
        """Linear [m/s] and angular [rad/s] speed of the grasp target (its free joint's velocity)."""
        dof = self.model.body_dofadr[self._target_body]
        v = self._qvel[dof:dof + 6]
        return float(np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])), float(np.sqrt(v[3] * v[3] + v[4] * v[4]
                                                                                     + v[5] * v[5]))

    def friction_usage(self) -> float:
        """The largest |tangential| / (mu x normal) force of the target's contacts (with the hand and
        the table) [-]: 1 = about to slide; 0 when it has no contact."""
        m, d = self.model, self.data
        ncon = d.ncon
        if not ncon:
            return 0.0
        con = d.contact
        g1, g2 = con.geom1[:ncon], con.geom2[:ncon]
        out = np.zeros(6)
        usage = 0.0
        for i in np.flatnonzero(self._target_geom[g1] | self._target_geom[g2]):
            mujoco.mj_contactForce(m, d, int(i), out)
            if out[0] > 1e-9:
                usage = max(usage, float(np.hypot(out[1], out[2]) / (con.friction[i, 0] * out[0])))
        return usage

    @property
    def proximal_limit_rad(self) -> float:
        """Upper limit of the fingers' proximal joints [rad]."""
        return float(self._prox_limit)

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Palm position (3,) [m] and quaternion (4,) (w, x, y, z) in the world."""
        return self.data.mocap_pos[0].copy(), self.data.mocap_quat[0].copy()

    def _check_preshape(self, preshape_rad) -> np.ndarray:
        """(4,) preshape; ValueError naming the angle outside its joint's range (pbd_grasp.robot.limits)."""
        pre = np.asarray(preshape_rad, dtype=float).reshape(-1)
        if pre.shape != (4,):
            raise ValueError(f"preshape must be 4 angles (spread, f1, f2, f3) [rad], got {pre}")
        return np.array(limits.preshape("preshape", tuple(pre.tolist())))

    # ------------------------------------------------------------------ dynamics
    def _release_breakaway(self) -> None:
        self.data.eq_active[self._eq_couple] = True
        self.data.eq_active[self._eq_lock] = False
        self._broken = [False, False, False]
        self._any_broken = False
        self._ctrl_view[4:] = 0.0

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

    # ------------------------------------------------------------------ grasping and quality
    def contacts(self) -> Contacts:
        """Contacts between the hand and the target object (world frame, normals into the object)."""
        m, d = self.model, self.data
        ncon = d.ncon
        con = d.contact
        g1, g2 = con.geom1[:ncon], con.geom2[:ncon]
        obj_second = self._hand_geom[g1] & self._target_geom[g2]
        obj_first = self._hand_geom[g2] & self._target_geom[g1]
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

    def kinematic_close(self, preshape_rad: np.ndarray) -> GraspOutcome:
        """GraspIt!'s auto-grasp: from the current hand pose, close every finger until its links touch
        something (the object stays fixed); a blocked proximal link lets the distal link close on, as
        GraspIt!'s model of the Barrett's finger DOFs does (its BreakAwayDOF), whatever
        SimParams.breakaway says (that switch is the dynamic TorqueSwitch's).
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

    # ------------------------------------------------------------------ rendering
    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        if key not in self._renderers:
            self._renderers[key] = mujoco.Renderer(self.model, height=height, width=width)
        return self._renderers[key]

    def render(self, camera: str = "table_cam", width: int = 640, height: int = 480) -> np.ndarray:
        """(height, width, 3) uint8 RGB image of a named camera."""
        self._camera_id(camera)
        renderer = self._renderer(width, height)
        renderer.update_scene(self.data, camera=camera)
        return renderer.render()

    def _camera_id(self, camera: str) -> int:
        cam = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam < 0:
            raise ValueError(f"unknown camera {camera!r}")
        return cam

    def camera_info(self, camera: str = "table_cam", width: int = 640, height: int = 480) -> dict:
        """Pinhole model of a camera: K (3, 3) [px], width, height, world_from_camera (4, 4) with the
        camera in the optical convention (x right, y down, z forward)."""
        cam = self._camera_id(camera)
        fy = 0.5 * height / np.tan(np.deg2rad(self.model.cam_fovy[cam]) / 2)
        k = np.array([[fy, 0.0, width / 2], [0.0, fy, height / 2], [0.0, 0.0, 1.0]])
        pose = np.eye(4)
        pose[:3, :3] = self.data.cam_xmat[cam].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
        pose[:3, 3] = self.data.cam_xpos[cam]
        return {"K": k, "width": width, "height": height, "world_from_camera": pose}

    def snapshot(self, width: int = 640, height: int = 480) -> np.ndarray:
        """(height, width, 3) uint8 RGB image of the hand and target from the side (like the paper's
        Fig. 6)."""
        cam = mujoco.MjvCamera()
        cam.lookat[:] = self.data.xpos[self._target_body]
        cam.distance, cam.azimuth, cam.elevation = 0.55, -60.0, -25.0
        renderer = self._renderer(width, height)
        renderer.update_scene(self.data, camera=cam)
        return renderer.render()

    def snapshot_png(self, path, width: int = 640, height: int = 480) -> None:
        """Write `snapshot` as a PNG file."""
        import cv2

        if not cv2.imwrite(str(path), cv2.cvtColor(self.snapshot(width, height), cv2.COLOR_RGB2BGR)):
            raise OSError(f"could not write {path}")
