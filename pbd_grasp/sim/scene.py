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
from functools import lru_cache

import mujoco
import numpy as np

from pbd_grasp import limits
from pbd_grasp.resources import share_path
from pbd_grasp.sim_settings import NO_SCALE
from pbd_grasp.vocabulary import OBJECTS, VARIANTS, TablePose

TABLE_TOP_Z = 0.75  # [m] world height of the table top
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
    """Check a scene request; returns the target name. Raises ValueError naming what is wrong."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {VARIANTS}")
    if not names:
        raise ValueError("a scene needs at least one object")
    if len(set(names)) != len(names):
        raise ValueError(f"object names repeat: {list(names)}")
    for name, pose in zip(names, poses):
        if name not in OBJECTS:
            raise ValueError(f"unknown object {name!r}; expected one of {OBJECTS}")
        limits.table_pose(f"pose of {name}", pose)
    target = target or names[0]
    if target not in names:
        raise ValueError(f"target {target!r} is not among the scene's objects {list(names)}")
    return target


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
