"""ROS markers of the MuJoCo cell as plain specs (visualization_msgs/Marker semantics, frame `world`).

`SceneMarkers(model)` reads the model once: every visible geom (groups 0-2; planes are skipped) becomes
a marker in its body's namespace (`table`, `hand/<link>`, `object/<name>`) with an id that stays the same
for the life of the model: boxes are CUBEs, spheres and ellipsoids SPHEREs, cylinders CYLINDERs, capsules a
CYLINDER and two SPHEREs, meshes a TRIANGLE_LIST of their faces. The colour is the geom's material
colour times the mean colour of its texture (or the geom's rgba without a material).
`SceneMarkers.markers(data)` gives them at the data's current poses (geom_xpos, geom_xmat: valid after
mj_kinematics or a step) and `SceneMarkers.contacts(data)` the contacts: per contact a force ARROW
(length FORCE_SCALE_M_PER_N x the normal force [N], its head on the contact point, pushing along the
normal into the object), plus per class one SPHERE_LIST of the points and one LINE_LIST of the
normals; class `contacts/hand` (hand on an object) and `contacts/table` (anything on the table).
`plan_markers` draws a plan's approach vector and believed pose, `detection_markers` the recognized
object poses of a snapshot. `MarkerStream` adds a DELETE for every marker sent last time and not now,
so that a viewer updates rather than piles up. Units: [m], colours RGBA in [0, 1].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from pbd_grasp.sim import scene
from pbd_grasp.sim.placement import approach_frame, rot_z
from pbd_grasp.vocabulary import OBJECTS, TICK_S, Approach, TablePose

FRAME = "world"
HAND = "hand"  # namespace prefix of the hand's links
# visualization_msgs/Marker type and action codes.
ARROW, CUBE, SPHERE, CYLINDER, LINE_LIST, SPHERE_LIST, TEXT, TRIANGLE_LIST = 0, 1, 2, 3, 5, 7, 9, 11
ADD, DELETE = 0, 2
FORCE_SCALE_M_PER_N = 0.01  # force arrow length per newton of normal force [m/N]
NORMAL_LENGTH_M = 0.03  # length of a drawn contact normal [m]
HAND_CONTACT_RGBA = (1.0, 0.55, 0.0, 1.0)
TABLE_CONTACT_RGBA = (0.1, 0.45, 1.0, 1.0)
APPROACH_RGBA = (0.9, 0.1, 0.9, 1.0)
SNAPSHOT_RGBA = {"before": (0.2, 0.4, 1.0, 0.6), "after": (0.1, 0.8, 0.2, 0.8)}
VISIBLE_GROUPS = (0, 1, 2)  # geom groups MuJoCo's viewer shows by default (3 = collision-only planes)


@dataclass
class MarkerSpec:
    """One visualization_msgs/Marker in frame FRAME.

    pose: (7,) position x, y, z [m] and orientation quaternion x, y, z, w (ROS order); scale: (3,)
    [m] as Marker.scale means it for the type; rgba: (4,) in [0, 1]; points: (N, 3) [m] for
    ARROW (tail, head), lists and TRIANGLE_LIST, None for none; stamp_ns: header stamp [ns].
    """

    ns: str
    id: int
    type: int = CUBE
    pose: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    scale: tuple = (1.0, 1.0, 1.0)
    rgba: tuple = (1.0, 1.0, 1.0, 1.0)
    points: np.ndarray | None = None
    text: str = ""
    action: int = ADD
    stamp_ns: int = 0

    @property
    def key(self) -> tuple[str, int]:
        return self.ns, self.id


def quats_xyzw(mats: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions x, y, z, w of (N, 9) or (N, 3, 3) rotation matrices (row-major), by
    Shepperd's method (per matrix the branch of its largest of trace and diagonal: exact at 180 deg)."""
    r = np.asarray(mats, dtype=float).reshape(-1, 9)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r.T
    big = np.stack([r00 + r11 + r22, r00, r11, r22], axis=1).argmax(axis=1)
    s = 2.0 * np.sqrt(np.maximum(1e-300, np.stack(
        [1 + r00 + r11 + r22, 1 + r00 - r11 - r22, 1 - r00 + r11 - r22, 1 - r00 - r11 + r22], axis=1)))
    s = s[np.arange(len(r)), big]  # 4 x the chosen component
    q = np.empty((len(r), 4))  # x, y, z, w
    for branch, (x, y, z, w) in enumerate((
            ((r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s, s / 4),
            (s / 4, (r01 + r10) / s, (r02 + r20) / s, (r21 - r12) / s),
            ((r01 + r10) / s, s / 4, (r12 + r21) / s, (r02 - r20) / s),
            ((r02 + r20) / s, (r12 + r21) / s, s / 4, (r10 - r01) / s))):
        chosen = big == branch
        q[chosen] = np.stack([x, y, z, w], axis=1)[chosen]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _material_rgba(model: mujoco.MjModel, geom: int) -> tuple:
    mat = model.geom_matid[geom]
    if mat < 0:
        return tuple(float(v) for v in model.geom_rgba[geom])
    rgba = model.mat_rgba[mat].astype(float)
    textures = [t for t in np.atleast_1d(model.mat_texid[mat]) if t >= 0]
    if textures:
        t = textures[0]
        n = model.tex_width[t] * model.tex_height[t] * model.tex_nchannel[t]
        pixels = model.tex_data[model.tex_adr[t]:model.tex_adr[t] + n].reshape(-1, model.tex_nchannel[t])
        rgba[:3] *= pixels[:, :3].mean(axis=0) / 255.0
    return tuple(float(v) for v in rgba)


def _body_namespaces(model: mujoco.MjModel) -> list[str]:
    """Namespace of every body: 'hand/<body>' (the palm and below), 'object/<name>' (a root body
    other than the table), 'table' (the table and the world)."""
    palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "palm")
    out = []
    for b in range(model.nbody):
        chain, root = b, b
        while chain > 0:
            if chain == palm:
                break
            root, chain = chain, model.body_parentid[chain]
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, root) or ""
        link = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
        out.append(f"{HAND}/{link}" if chain == palm and palm >= 0 else "table" if b == 0 or name == "table"
                   else f"object/{name}")
    return out


@dataclass
class _Part:
    """One drawn piece of a geom: its marker type, scale, offset along the geom's z axis [m]."""

    geom: int
    type: int
    scale: tuple
    offset_z: float = 0.0
    points: np.ndarray | None = None


class SceneMarkers:
    """The markers of one compiled cell model (rebuild after the model changes).

    Args:
        model: the MuJoCo model (pbd_grasp.sim.scene.build_model).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        namespaces = _body_namespaces(model)
        self._parts: list[_Part] = []
        for g in range(model.ngeom):
            if model.geom_group[g] not in VISIBLE_GROUPS:
                continue
            self._parts += self._geom_parts(g)
        geoms = np.array([p.geom for p in self._parts], dtype=np.intp)
        self._geoms = geoms
        self._offsets = np.array([p.offset_z for p in self._parts])
        self._ns = [namespaces[model.geom_bodyid[g]] for g in geoms]
        counters: dict[str, int] = {}
        self._ids = []
        for ns in self._ns:
            self._ids.append(counters.get(ns, 0))
            counters[ns] = self._ids[-1] + 1
        self._rgba = [_material_rgba(model, g) for g in geoms]
        body_ns = np.array(namespaces)[model.geom_bodyid]
        self.hand_geom = np.char.startswith(body_ns.astype(str), HAND + "/")
        self.table_geom = body_ns == "table"
        self._out = np.zeros(6)

    def _geom_parts(self, g: int) -> list[_Part]:
        m = self.model
        kind, size = m.geom_type[g], m.geom_size[g]
        t = mujoco.mjtGeom
        if kind == t.mjGEOM_BOX:
            return [_Part(g, CUBE, tuple(2.0 * size))]
        if kind == t.mjGEOM_SPHERE:
            return [_Part(g, SPHERE, (2.0 * size[0],) * 3)]
        if kind == t.mjGEOM_ELLIPSOID:
            return [_Part(g, SPHERE, tuple(2.0 * size))]
        if kind == t.mjGEOM_CYLINDER:
            return [_Part(g, CYLINDER, (2.0 * size[0], 2.0 * size[0], 2.0 * size[1]))]
        if kind == t.mjGEOM_CAPSULE:
            ball = (2.0 * size[0],) * 3
            return [_Part(g, CYLINDER, (2.0 * size[0], 2.0 * size[0], 2.0 * size[1])),
                    _Part(g, SPHERE, ball, size[1]), _Part(g, SPHERE, ball, -size[1])]
        if kind == t.mjGEOM_MESH:
            mesh = m.geom_dataid[g]
            verts = m.mesh_vert[m.mesh_vertadr[mesh]:m.mesh_vertadr[mesh] + m.mesh_vertnum[mesh]]
            faces = m.mesh_face[m.mesh_faceadr[mesh]:m.mesh_faceadr[mesh] + m.mesh_facenum[mesh]]
            return [_Part(g, TRIANGLE_LIST, (1.0, 1.0, 1.0), points=np.asarray(verts, float)[faces.reshape(-1)])]
        return []  # planes, height fields, SDFs: not drawn

    @property
    def count(self) -> int:
        """Number of geometry markers."""
        return len(self._parts)

    def poses(self, data: mujoco.MjData) -> np.ndarray:
        """(count, 7) marker poses: position [m] and quaternion x, y, z, w in the world."""
        mats = data.geom_xmat[self._geoms]
        pos = data.geom_xpos[self._geoms]  # a copy (fancy index)
        if self._offsets.any():
            pos += mats.reshape(-1, 3, 3)[:, :, 2] * self._offsets[:, None]
        return np.hstack([pos, quats_xyzw(mats)])

    def markers(self, data: mujoco.MjData, stamp_ns: int = 0) -> list[MarkerSpec]:
        """The geometry markers at the data's current geom poses."""
        poses = self.poses(data).tolist()
        return [MarkerSpec(ns, i, p.type, tuple(pose), p.scale, rgba, p.points, stamp_ns=stamp_ns)
                for ns, i, p, pose, rgba in zip(self._ns, self._ids, self._parts, poses, self._rgba)]

    def contacts(self, data: mujoco.MjData, stamp_ns: int = 0) -> list[MarkerSpec]:
        """The current contacts (after a step or mj_collision): force arrows, points and normals."""
        m, con, n = self.model, data.contact, data.ncon
        out: list[MarkerSpec] = []
        if n == 0:
            return out
        g1, g2 = con.geom1[:n], con.geom2[:n]
        hand1, hand2 = self.hand_geom[g1], self.hand_geom[g2]
        table1, table2 = self.table_geom[g1], self.table_geom[g2]
        on_table = table1 | table2
        on_object = (hand1 ^ hand2) & ~on_table
        # into the object: from the hand (hand contacts) or from the table (table contacts)
        sign = np.where(on_table, np.where(table1, 1.0, -1.0), np.where(hand1, 1.0, -1.0))
        normals = con.frame[:n, :3] * sign[:, None]
        points = con.pos[:n]
        for cls, chosen, rgba in (("contacts/hand", on_object, HAND_CONTACT_RGBA),
                                  ("contacts/table", on_table, TABLE_CONTACT_RGBA)):
            idx = np.flatnonzero(chosen)
            if not len(idx):
                continue
            for k, i in enumerate(idx.tolist()):
                mujoco.mj_contactForce(m, data, i, self._out)
                length = max(float(self._out[0]), 0.0) * FORCE_SCALE_M_PER_N
                head = points[i]
                arrow = np.vstack([head - length * normals[i], head])
                out.append(MarkerSpec(f"{cls}/force", k, ARROW, scale=(0.003, 0.007, 0.008), rgba=rgba,
                                      points=arrow, stamp_ns=stamp_ns))
            out.append(MarkerSpec(f"{cls}/points", 0, SPHERE_LIST, scale=(0.008, 0.008, 0.008), rgba=rgba,
                                  points=points[idx].copy(), stamp_ns=stamp_ns))
            ends = np.empty((2 * len(idx), 3))
            ends[0::2], ends[1::2] = points[idx], points[idx] - NORMAL_LENGTH_M * normals[idx]
            out.append(MarkerSpec(f"{cls}/normals", 0, LINE_LIST, scale=(0.0015, 0.0, 0.0), rgba=rgba,
                                  points=ends, stamp_ns=stamp_ns))
        return out


def _yaw_quat(phi: float) -> tuple:
    return (0.0, 0.0, math.sin(phi / 2), math.cos(phi / 2))


def plan_markers(object_name: str, variant: str, approach: Approach, believed: TablePose, label: str,
                 stamp_ns: int = 0) -> list[MarkerSpec]:
    """The approach vector of a plan (an ARROW from the palm's start, standoff [m] out along the
    approach, to the believed centre of the object) and the believed pose (a disc and a label)."""
    centre, _ = scene.table_to_world(believed, object_name, variant)
    u, _ = approach_frame(approach, rot_z(believed.phi))
    start = centre + approach.standoff * u
    top = scene.TABLE_TOP_Z + 0.001
    return [
        MarkerSpec("plan/approach", 0, ARROW, scale=(0.006, 0.014, 0.03), rgba=APPROACH_RGBA,
                   points=np.vstack([start, centre]), stamp_ns=stamp_ns),
        MarkerSpec("plan/believed_pose", 0, CYLINDER, (believed.x, believed.y, top) + _yaw_quat(believed.phi),
                   (0.09, 0.09, 0.002), APPROACH_RGBA[:3] + (0.5,), stamp_ns=stamp_ns),
        MarkerSpec("plan/label", 0, TEXT, (*start, 0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.025),
                   APPROACH_RGBA, text=label, stamp_ns=stamp_ns),
    ]


def detection_markers(snapshot: str, detections, stamp_ns: int = 0) -> list[MarkerSpec]:
    """Recognized poses of one snapshot ('before' or 'after', namespace `recognized/<snapshot>`) of
    `detections` (pbd_grasp.vision.Detection or anything with name, pose, phi_defined and score):
    per object a disc on the table, an arrow along its phi (when defined) and a label; ids stable
    per object name (its index in the sorted names)."""
    rgba = SNAPSHOT_RGBA.get(snapshot, (0.7, 0.7, 0.7, 0.8))
    top = scene.TABLE_TOP_Z + 0.002
    out = []
    for d in sorted(detections, key=lambda d: d.name):
        i = 3 * _name_index(d.name)
        p = d.pose
        out.append(MarkerSpec(f"recognized/{snapshot}", i, CYLINDER, (p.x, p.y, top) + _yaw_quat(p.phi),
                              (0.07, 0.07, 0.003), rgba, stamp_ns=stamp_ns))
        if d.phi_defined:
            tip = (p.x + 0.06 * math.cos(p.phi), p.y + 0.06 * math.sin(p.phi), top)
            out.append(MarkerSpec(f"recognized/{snapshot}", i + 1, ARROW, scale=(0.005, 0.01, 0.015), rgba=rgba,
                                  points=np.array([(p.x, p.y, top), tip]), stamp_ns=stamp_ns))
        out.append(MarkerSpec(f"recognized/{snapshot}", i + 2, TEXT, (p.x, p.y, top + 0.03, 0.0, 0.0, 0.0, 1.0),
                              (0.0, 0.0, 0.02), rgba[:3] + (1.0,), text=f"{snapshot}: {d.name} {d.score:.2f}",
                              stamp_ns=stamp_ns))
    return out


def _name_index(name: str) -> int:
    return OBJECTS.index(name) if name in OBJECTS else len(OBJECTS)


@dataclass
class MarkerStream:
    """The markers of one publisher, message after message: `update(markers)` returns them plus a
    DELETE for each (ns, id) sent in the previous message and missing now."""

    sent: set = field(default_factory=set)

    def update(self, markers: list[MarkerSpec]) -> list[MarkerSpec]:
        now = {m.key for m in markers if m.action == ADD}
        stamp = markers[0].stamp_ns if markers else 0
        gone = [MarkerSpec(ns, i, action=DELETE, stamp_ns=stamp) for ns, i in sorted(self.sent - now)]
        self.sent = now
        return markers + gone


class MarkerClock:
    """When markers are due, in ticks of simulated time: every round(1 / (rate_hz x TICK_S)) ticks
    (rate_hz 0 = never), and whenever `request()` asked for them."""

    def __init__(self, rate_hz: float) -> None:
        self.period_ticks = int(round(1.0 / (rate_hz * TICK_S))) if rate_hz > 0 else 0
        self._next = 0
        self._requested = False

    def request(self) -> None:
        """The scene changed: markers are due now (when markers are on at all)."""
        self._requested = self.period_ticks > 0

    def restart(self, tick: int) -> None:
        """An episode begins at `tick`: the next periodic markers are due one period later."""
        self._next = tick + self.period_ticks

    def due(self, tick: int) -> bool:
        """Markers are due at `tick` (a period has passed or they were requested)."""
        return bool(self.period_ticks) and (self._requested or tick >= self._next)

    def skip(self, tick: int) -> None:
        """Nobody listens: the periodic markers of `tick` are skipped (a request stays pending)."""
        self._next = tick + self.period_ticks

    def sent(self, tick: int) -> None:
        """Markers went out at `tick`: the next are due one period later."""
        self._requested = False
        self._next = tick + self.period_ticks
