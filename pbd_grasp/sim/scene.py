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


def table_to_world(pose: TablePose, name: str, variant: str) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) [m] and quaternion (4,) (w, x, y, z) of an object resting at `pose`."""
    pos = np.array([pose.x, pose.y, TABLE_TOP_Z + REST_HEIGHT_M[(name, variant)]])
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


@lru_cache(maxsize=32)
def _compiled(names: tuple[str, ...], variant: str, target: str) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_string(scene_xml(names, variant))
    for name in names:
        if name != target:
            spec.delete(spec.joint(name))
    return spec.compile()


def build_model(names: tuple[str, ...], variant: str, target: str) -> mujoco.MjModel:
    """A fresh (caller-owned) model of the scene; compiled models are cached per (names, variant, target)."""
    return copy.copy(_compiled(tuple(names), variant, target))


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
