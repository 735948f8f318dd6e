"""Build the MuJoCo model of the cell: table + camera (models/scene), BarrettHand (models/barrett_hand)
and any subset of the five objects (models/objects) in one variant.

Table frame: origin at the centre of the table top, axes parallel to the world's, so a TablePose
(x, y, phi) is the world point (x, y, TABLE_TOP_Z) turned by phi about +z. Each object's body frame
sits at the centre of its primitive (its bottom rests on the table at REST_HEIGHT_M below it).

Only the grasp target gets a free joint; the other objects are static obstacles (cheaper to step) that
`move_object` moves by editing their body pose.
"""
from __future__ import annotations

import copy
import math
from functools import lru_cache

import mujoco
import numpy as np

from pbd_grasp.infra.resources import share_path
from pbd_grasp.robot import limits
from pbd_grasp.robot.sim_settings import NO_SCALE
from pbd_grasp.vocabulary import OBJECTS, VARIANTS, TablePose

TABLE_TOP_Z = 0.75  # [m] world height of the table top
FINGERS = ("f1", "f2", "f3")  # the BarrettHand's fingers (models/barrett_hand/bh280.xml)
DISTAL_RATIO = 1.0 / 3.0  # distal / proximal angle of a coupled finger (before breakaway)
# Height of each object's frame above the table top [m] when it rests upright, per variant.
REST_HEIGHT_M = {
    ("rice_box", "primitive"): 0.095, ("rice_box", "detailed"): 0.095,
    ("zip_disc_box", "primitive"): 0.0225, ("zip_disc_box", "detailed"): 0.0225,
    ("mug", "primitive"): 0.0475, ("mug", "detailed"): 0.0475,
    ("bottle", "primitive"): 0.115, ("bottle", "detailed"): 0.115,
    ("orange", "primitive"): 0.04, ("orange", "detailed"): 0.038,
}


def object_xml(name: str, variant: str) -> str:
    """Path of one object model file (models/objects/<name>_<variant>.xml)."""
    return str(share_path("models", "objects", f"{name}_{variant}.xml"))


def scene_xml(names: tuple[str, ...], variant: str) -> str:
    """MJCF text of the cell with the hand and the named objects (all with free joints)."""
    models = share_path("models")
    includes = [models / "scene" / "cell.xml", models / "barrett_hand" / "bh280.xml",
                models / "objects" / "assets.xml"] + [object_xml(n, variant) for n in names]
    body = "\n".join(f'  <include file="{path}"/>' for path in includes)
    return f'<mujoco model="pbd_cell">\n{body}\n</mujoco>\n'


def table_to_world(pose: TablePose, name: str, variant: str,
                   height_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) [m] and quaternion (4,) (w, x, y, z) of an object resting at `pose`
    (height_scale: its geometry scaled by this along z, see `build_model`)."""
    pos = np.array([pose.x, pose.y, TABLE_TOP_Z + height_scale * REST_HEIGHT_M[(name, variant)]])
    quat = np.array([np.cos(pose.phi / 2), 0.0, 0.0, np.sin(pose.phi / 2)])
    return pos, quat


def validate_scene(names, poses, variant: str, target: str | None) -> str:
    """Check a scene request; returns the target name. Raises ValueError naming what is wrong
    (unknown object or variant, a repeated object, a pose off the table, two objects inside one another)."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {VARIANTS}")
    if not names:
        raise ValueError("a scene needs at least one object")
    if len(set(names)) != len(names):
        raise ValueError(f"object names repeat: {list(names)}")
    if len(poses) != len(names):
        raise ValueError(f"{len(names)} objects but {len(poses)} poses")
    for name, pose in zip(names, poses):
        if name not in OBJECTS:
            raise ValueError(f"unknown object {name!r}; expected one of {OBJECTS}")
        limits.table_pose(f"pose of {name}", pose)
    target = target or names[0]
    if target not in names:
        raise ValueError(f"target {target!r} is not among the scene's objects {list(names)}")
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            reach = footprint_radius(names[i], variant) + footprint_radius(names[j], variant)
            if math.hypot(poses[i].x - poses[j].x, poses[i].y - poses[j].y) > reach:
                continue  # the bounding circles are apart
            depth = overlap_m(placed_footprint(names[i], variant, poses[i]),
                              placed_footprint(names[j], variant, poses[j]))
            if depth > OVERLAP_TOLERANCE_M:
                a, b = poses[i], poses[j]
                raise ValueError(f"{names[i]} at ({a.x:.3f}, {a.y:.3f}) m and {names[j]} at ({b.x:.3f}, {b.y:.3f}) m "
                                 f"overlap on the table by {depth * 1e3:.1f} mm")
    return target


# Footprints may overlap this much [m]: objects resting against each other touch, and circles are polygons.
OVERLAP_TOLERANCE_M = 0.0005
_CIRCLE_POINTS = 32  # vertices of a circle's footprint


@lru_cache(maxsize=None)
def footprint(name: str, variant: str) -> np.ndarray:
    """(K, 2) convex polygon, counter-clockwise, of the object's outline on the table in its body frame [m]:
    the convex hull of every geom of the object model (models/objects) projected onto the table plane."""
    models = share_path("models")
    xml = (f'<mujoco model="{name}">\n  <include file="{models / "objects" / "assets.xml"}"/>\n'
           f'  <include file="{object_xml(name, variant)}"/>\n</mujoco>\n')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    origin, frame = d.xpos[body], d.xmat[body].reshape(3, 3)
    ring = np.linspace(0.0, 2 * np.pi, _CIRCLE_POINTS, endpoint=False)
    circle = np.stack([np.cos(ring), np.sin(ring), np.zeros_like(ring)], 1)
    points = []
    for g in np.flatnonzero(m.geom_bodyid == body):
        size, kind = m.geom_size[g], m.geom_type[g]
        rot = d.geom_xmat[g].reshape(3, 3)
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            local = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * size
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            local = circle * size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            local = np.vstack([circle * size[0] + [0, 0, h] for h in (-size[1], size[1])])
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:  # the end spheres' world-horizontal circles
            ends = np.array([[0, 0, -size[1]], [0, 0, size[1]]])
            world = d.geom_xpos[g] + ends @ rot.T
            points += [e + circle * size[0] for e in world]
            continue
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            local = np.vstack([circle * size, np.diag(size), -np.diag(size)])
        elif kind == mujoco.mjtGeom.mjGEOM_MESH:
            adr, n = m.mesh_vertadr[m.geom_dataid[g]], m.mesh_vertnum[m.geom_dataid[g]]
            local = m.mesh_vert[adr:adr + n]
        else:
            raise ValueError(f"object {name!r} ({variant}): no footprint for geom type {kind}")
        points.append(d.geom_xpos[g] + local @ rot.T)
    xy = ((np.vstack(points) - origin) @ frame)[:, :2]
    return _convex_hull(xy)


@lru_cache(maxsize=None)
def footprint_radius(name: str, variant: str) -> float:
    """Radius of the footprint's bounding circle about the body frame's origin [m]."""
    return float(np.linalg.norm(footprint(name, variant), axis=1).max())


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """(K, 2) counter-clockwise convex hull of (N, 2) points (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(points, 9))))
    if len(pts) < 3:
        return np.array(pts, dtype=float)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def placed_footprint(name: str, variant: str, pose: TablePose) -> np.ndarray:
    """(K, 2) footprint polygon of the object resting at `pose`, in the table frame [m]."""
    c, s = np.cos(pose.phi), np.sin(pose.phi)
    return footprint(name, variant) @ np.array([[c, s], [-s, c]]) + [pose.x, pose.y]


def overlap_m(a: np.ndarray, b: np.ndarray) -> float:
    """How deep two convex polygons (K, 2) overlap [m]: the smallest overlap of their projections on
    the edge normals of both (separating-axis test); <= 0 when they are apart (or just touch)."""
    depth = np.inf
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([edges[:, 1], -edges[:, 0]], 1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        pa, pb = a @ normals.T, b @ normals.T
        depth = min(depth, float(np.min(np.minimum(pa.max(0), pb.max(0)) - np.maximum(pa.min(0), pb.min(0)))))
    return depth
def scale_body(spec: mujoco.MjSpec, name: str, scale: tuple[float, float, float]) -> None:
    """Scale the geometry of body `name` by (sx, sy, sz) along its own axes, in place.

    Every geom's position and size are scaled; its mass attribute is kept (a bigger box of the same
    contents), so MuJoCo recomputes the inertia from the new shape. Exact for axis-aligned boxes;
    any other geom (sphere, cylinder, capsule, ellipsoid or a turned box) only takes a uniform scale.
    Raises ValueError for factors that are not positive and finite or that a geom cannot take.
    """
    sx, sy, sz = (float(v) for v in scale)
    if not all(np.isfinite(v) and v > 0 for v in (sx, sy, sz)):
        raise ValueError(f"object scale must be three positive finite factors, got {scale!r}")
    uniform = sx == sy == sz
    compiled = spec.compile()  # orientations given as euler angles are resolved here
    body_id = mujoco.mj_name2id(compiled, mujoco.mjtObj.mjOBJ_BODY, name)
    geoms = np.flatnonzero(compiled.geom_bodyid == body_id)
    for geom, g in zip(spec.body(name).geoms, geoms):
        aligned = (compiled.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
                   and np.allclose(compiled.geom_quat[g], [1.0, 0.0, 0.0, 0.0]))
        if not np.isnan(geom.fromto[0]):  # MuJoCo marks an unset fromto by a NaN first element
            raise ValueError(f"object scale: geom {geom.name!r} of {name} is given by fromto (not supported)")
        if not (aligned or uniform):
            raise ValueError(f"object scale {scale!r}: geom {geom.name!r} of {name} is not an axis-aligned "
                             "box, so only a uniform scale keeps its shape")
        geom.pos = np.asarray(geom.pos) * (sx, sy, sz)
        geom.size = np.asarray(geom.size) * ((sx, sy, sz) if aligned else sx)


@lru_cache(maxsize=32)
def _compiled(names: tuple[str, ...], variant: str, target: str,
              target_scale: tuple[float, float, float]) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_string(scene_xml(names, variant))
    for name in names:
        if name != target:
            spec.delete(spec.joint(name))
    if tuple(target_scale) != NO_SCALE:
        scale_body(spec, target, target_scale)
    return spec.compile()


def build_model(names: tuple[str, ...], variant: str, target: str,
                target_scale: tuple[float, float, float] = NO_SCALE) -> mujoco.MjModel:
    """A fresh (caller-owned) model of the scene; compiled models are cached per (names, variant,
    target, target_scale). target_scale: (3,) factors on the target's geometry (`scale_body`); its
    resting height scales with the z factor (`table_to_world(..., height_scale)`)."""
    return copy.copy(_compiled(tuple(names), variant, target, tuple(float(v) for v in target_scale)))


def max_radius(model: mujoco.MjModel, data: mujoco.MjData, body_id: int) -> float:
    """Largest distance [m] from the body's centre of mass to its surface (GraspIt!'s maxRadius).

    Exact for boxes, spheres and capsules; cylinders and ellipsoids use their bounding corners and
    principal points (an upper bound within a few per cent). Needs mj_kinematics on `data`.
    """
    com = data.xipos[body_id]
    radius = 0.0
    for g in np.flatnonzero(model.geom_bodyid == body_id):
        size, centre = model.geom_size[g], data.geom_xpos[g]
        rot = data.geom_xmat[g].reshape(3, 3)
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            radius = max(radius, np.linalg.norm(centre - com) + size[0])
            continue
        if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            ends = centre + np.outer([-1, 1], rot[:, 2] * size[1])
            radius = max(radius, np.linalg.norm(ends - com, axis=1).max() + size[0])
            continue
        if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            half = np.array([size[0], size[0], size[1]])
        else:  # box, ellipsoid
            half = size[:3]
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            points = signs * half
        else:
            angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
            ring = np.stack([np.cos(angles) * half[0], np.sin(angles) * half[1], np.zeros(24)], 1)
            points = np.vstack([ring + [0, 0, half[2]], ring - [0, 0, half[2]]]) \
                if kind == mujoco.mjtGeom.mjGEOM_CYLINDER else np.vstack([ring, np.diag(half), -np.diag(half)])
        world = centre + points @ rot.T
        radius = max(radius, np.linalg.norm(world - com, axis=1).max())
    return float(radius)
