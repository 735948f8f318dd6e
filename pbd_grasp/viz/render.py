"""Draw a visualization_msgs/MarkerArray with MuJoCo's renderer: the 3-D view of `pbd-grasp view`,
made from the markers of a bag (what Foxglove's 3-D panel shows), without Foxglove.

`render_markers(markers)` takes decoded markers (rclpy, rosbags or mcap_ros2 messages: anything with
the Marker fields) in frame world and returns an RGB image: CUBE, SPHERE, CYLINDER as MuJoCo
geoms of the marker's pose and scale, ARROW (with two points) and LINE_LIST as connectors,
SPHERE_LIST as spheres; TEXT and TRIANGLE_LIST are not drawn. The camera looks at `lookat` [m] from
`distance` [m], `azimuth` and `elevation` [deg] (MuJoCo's free camera).
"""
from __future__ import annotations

import mujoco
import numpy as np

from pbd_grasp.viz.markers import ADD, ARROW, CUBE, CYLINDER, LINE_LIST, SPHERE, SPHERE_LIST

_WORLD = """<mujoco><visual><global offwidth="1920" offheight="1440"/><quality shadowsize="4096"/>
<headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/></visual>
<worldbody><light pos="0.5 -0.5 2.5" dir="-0.2 0.2 -1" diffuse="0.6 0.6 0.6"/></worldbody></mujoco>"""


def _xyz(p) -> np.ndarray:
    return np.array([p.x, p.y, p.z], dtype=float)


def _mat(q) -> np.ndarray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.array([q.w, q.x, q.y, q.z], dtype=float))
    return mat


def _rgba(c) -> np.ndarray:
    return np.array([c.r, c.g, c.b, c.a], dtype=np.float32)


def _add(scene: mujoco.MjvScene, kind: int, size, pos, mat, rgba) -> mujoco.MjvGeom | None:
    if scene.ngeom >= scene.maxgeom:
        return None
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, kind, np.asarray(size, float), np.asarray(pos, float), np.asarray(mat, float), rgba)
    scene.ngeom += 1
    return geom


def _connect(scene: mujoco.MjvScene, kind: int, width: float, start, end, rgba) -> None:
    geom = _add(scene, kind, np.zeros(3), np.zeros(3), np.eye(3).reshape(-1), rgba)
    if geom is not None:
        mujoco.mjv_connector(geom, kind, width, np.asarray(start, float), np.asarray(end, float))


def add_markers(scene: mujoco.MjvScene, markers) -> int:
    """Append the drawable markers to a MuJoCo scene; returns how many geoms were added."""
    g, before = mujoco.mjtGeom, scene.ngeom
    for m in markers:
        if m.action != ADD:
            continue
        pos, mat, rgba, s = _xyz(m.pose.position), _mat(m.pose.orientation), _rgba(m.color), m.scale
        if m.type == CUBE:
            _add(scene, g.mjGEOM_BOX, (s.x / 2, s.y / 2, s.z / 2), pos, mat, rgba)
        elif m.type == SPHERE:
            _add(scene, g.mjGEOM_ELLIPSOID, (s.x / 2, s.y / 2, s.z / 2), pos, mat, rgba)
        elif m.type == CYLINDER:
            _add(scene, g.mjGEOM_CYLINDER, (s.x / 2, s.z / 2, 0.0), pos, mat, rgba)  # radius, half height
        elif m.type == ARROW and len(m.points) == 2:
            _connect(scene, g.mjGEOM_ARROW, s.x, _xyz(m.points[0]), _xyz(m.points[1]), rgba)
        elif m.type == LINE_LIST:
            for a, b in zip(m.points[0::2], m.points[1::2]):
                _connect(scene, g.mjGEOM_CAPSULE, max(s.x, 1e-4) / 2, _xyz(a), _xyz(b), rgba)
        elif m.type == SPHERE_LIST:
            for p in m.points:
                _add(scene, g.mjGEOM_SPHERE, (s.x / 2, 0.0, 0.0), _xyz(p), np.eye(3).reshape(-1), rgba)
    return scene.ngeom - before


def render_markers(markers, width: int = 960, height: int = 720, lookat=(0.0, 0.0, 0.8), distance: float = 0.9,
                   azimuth: float = -60.0, elevation: float = -25.0) -> np.ndarray:
    """(height, width, 3) uint8 RGB image of `markers` (see the module docstring)."""
    model = mujoco.MjModel.from_xml_string(_WORLD)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    camera = mujoco.MjvCamera()
    camera.lookat[:], camera.distance, camera.azimuth, camera.elevation = lookat, distance, azimuth, elevation
    with mujoco.Renderer(model, height=height, width=width, max_geom=10000) as renderer:
        renderer.update_scene(data, camera=camera)
        add_markers(renderer.scene, markers)
        return renderer.render()
