"""Table-camera images of any subset of the objects, rendered by the cell's HandSimulator.

One simulator holds all five objects; objects not asked for are parked below the floor, out of
the camera's view. Used by training, the benchmark and the tests.
"""
from __future__ import annotations

import mujoco
import numpy as np

from pbd_grasp.sim import HandSimulator
from pbd_grasp.sim.scene import REST_HEIGHT_M, TABLE_TOP_Z
from pbd_grasp.vision.camera import CameraModel
from pbd_grasp.vocabulary import OBJECTS, ObjectPlacement, TablePose

_PARKED_Z_M = -5.0  # [m] world height of objects that are not in the scene
_RING_POINTS = 16   # points per circle of a cylinder's rims and a sphere's parallels


class SceneRenderer:
    """Renders `camera` at width x height with exactly the given objects on the table."""

    def __init__(self, variant: str = "primitive", camera: str = "table_cam", width: int = 640,
                 height: int = 480):
        parked = [ObjectPlacement(n, TablePose(-0.5 + 0.25 * i, 0.3)) for i, n in enumerate(OBJECTS)]
        self.sim = HandSimulator(parked, variant)
        self.camera, self.width, self.height = camera, width, height
        self._light_diffuse = self.sim.model.light_diffuse.copy()
        self._headlight = self.sim.model.vis.headlight.diffuse.copy()
        self._segmentation: mujoco.Renderer | None = None  # created on first use

    def camera_model(self) -> CameraModel:
        """The camera's pinhole model in the table frame.

        MuJoCo (OpenGL) centres its projection on the middle of the image, which in the convention
        of CameraModel (origin at the top-left pixel's centre) is pixel ((W - 1) / 2, (H - 1) / 2);
        HandSimulator.camera_info reports (W / 2, H / 2), half a pixel off (~2 mm on the table).
        """
        world_from_table = np.eye(4)
        world_from_table[2, 3] = TABLE_TOP_Z
        info = dict(self.sim.camera_info(self.camera, self.width, self.height))
        info["K"] = np.array(info["K"], float)
        info["K"][:2, 2] = (self.width - 1) / 2, (self.height - 1) / 2
        return CameraModel.from_camera_info(info, world_from_table)

    def shape_points(self, name: str) -> np.ndarray:
        """(K, 3) surface points [m] of the object's geoms in its table-pose frame (origin on the
        table below its axis, z up), dense enough that their convex hull is its convex shape to
        within a few tenths of a millimetre: box corners, cylinder rims, sphere parallels, capsule
        end spheres, ellipsoid parallels, mesh vertices."""
        m = self.sim.model
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        ring = np.linspace(0, 2 * np.pi, _RING_POINTS, endpoint=False)
        circle = np.c_[np.cos(ring), np.sin(ring), np.zeros_like(ring)]
        lat = np.linspace(-np.pi / 2, np.pi / 2, _RING_POINTS // 2 + 1)
        sphere = np.vstack([np.c_[circle[:, :2] * np.cos(a), np.full(len(ring), np.sin(a))] for a in lat])
        points = []
        for g in np.flatnonzero(m.geom_bodyid == body):
            size, kind = m.geom_size[g], m.geom_type[g]
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                local = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * size
            elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
                local = np.vstack([circle * size[0] + (0, 0, h) for h in (-size[1], size[1])])
            elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                local = sphere * size[0]
            elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
                local = sphere * size
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                local = np.vstack([sphere * size[0] + (0, 0, h) for h in (-size[1], size[1])])
            elif kind == mujoco.mjtGeom.mjGEOM_MESH:
                mesh = m.geom_dataid[g]
                start = m.mesh_vertadr[mesh]
                local = m.mesh_vert[start:start + m.mesh_vertnum[mesh]]
            else:
                raise ValueError(f"object {name}: geom type {kind} has no shape points")
            rotation = np.zeros(9)
            mujoco.mju_quat2Mat(rotation, m.geom_quat[g])
            points.append(local @ rotation.reshape(3, 3).T + m.geom_pos[g])
        return np.vstack(points) + (0.0, 0.0, REST_HEIGHT_M[(name, self.sim.variant)])

    def set_light(self, gain: float) -> None:
        """Scale the diffuse light of the scene lights and the headlight by gain (1 = as modelled)."""
        self.sim.model.light_diffuse[:] = self._light_diffuse * gain
        self.sim.model.vis.headlight.diffuse[:] = self._headlight * gain

    def render(self, placements: list[ObjectPlacement]) -> np.ndarray:
        """(height, width, 3) uint8 RGB image with exactly these objects (others parked)."""
        self._place(placements)
        return self.sim.render(self.camera, self.width, self.height).copy()

    def visible_fractions(self, placements: list[ObjectPlacement]) -> dict[str, float]:
        """Share of each object's camera pixels (alone on the table) that the others leave visible,
        from segmentation renders: name -> fraction in [0, 1]."""
        if self._segmentation is None:
            self._segmentation = mujoco.Renderer(self.sim.model, height=self.height, width=self.width)
            self._segmentation.enable_segmentation_rendering()
        bodies = {p.name: mujoco.mj_name2id(self.sim.model, mujoco.mjtObj.mjOBJ_BODY, p.name) for p in placements}

        def pixels(scene: list[ObjectPlacement]) -> dict[str, int]:
            self._place(scene)
            self._segmentation.update_scene(self.sim.data, camera=self.camera)
            ids = self._segmentation.render()
            geoms = ids[..., 0][ids[..., 1] == mujoco.mjtObj.mjOBJ_GEOM]
            owner = np.bincount(self.sim.model.geom_bodyid[geoms], minlength=self.sim.model.nbody)
            return {name: int(owner[body]) for name, body in bodies.items()}

        together = pixels(placements)
        return {p.name: together[p.name] / max(1, pixels([p])[p.name]) for p in placements}

    def _place(self, placements: list[ObjectPlacement]) -> None:
        """Put exactly these objects on the table (the others parked below the floor)."""
        sim = self.sim
        wanted = {p.name: p.pose for p in placements}
        for name in OBJECTS:
            if name in wanted:
                sim.move_object(name, wanted[name])
                continue
            body = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, name)
            joint = sim.model.body_jntadr[body]
            if joint >= 0:
                sim.data.qpos[sim.model.jnt_qposadr[joint] + 2] = _PARKED_Z_M
            else:
                sim.model.body_pos[body, 2] = _PARKED_Z_M
        mujoco.mj_forward(sim.model, sim.data)


def random_scene(rng: np.random.Generator, x_range_m, y_range_m, min_objects: int = 2,
                 min_gap_m: float = 0.12) -> list[ObjectPlacement]:
    """A random subset (min_objects..5) of the objects at random poses in the workspace, centres
    at least min_gap_m apart (close neighbours partly occlude each other in the camera view)."""
    count = int(rng.integers(min_objects, len(OBJECTS) + 1))
    placements: list[ObjectPlacement] = []
    for name in rng.choice(OBJECTS, count, replace=False):
        for _ in range(1000):
            pose = TablePose(float(rng.uniform(*x_range_m)), float(rng.uniform(*y_range_m)),
                             float(rng.uniform(-np.pi, np.pi)))
            if all(np.hypot(pose.x - p.pose.x, pose.y - p.pose.y) >= min_gap_m for p in placements):
                break
        else:
            raise ValueError(f"no room for {count} objects {min_gap_m} m apart in x {x_range_m}, y {y_range_m}")
        placements.append(ObjectPlacement(str(name), pose))
    return placements
