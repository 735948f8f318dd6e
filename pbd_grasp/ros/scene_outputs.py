"""hand_sim's pictures of its scene: camera images, /scene/markers and a grasp's snapshot PNG.

- camera/image_raw + camera/camera_info (CAMERA QoS): the table camera rendered at camera_rate_hz
  (camera_width x camera_height) while no episode runs (rendering takes ~10-30 ms: never inside the
  lockstep loop); a failed render (no GL) is logged once in a while and the node keeps running.
- scene/markers (visualization_msgs/MarkerArray, frame world, pbd_grasp.viz.markers; MARKERS QoS) when
  pbd_grasp.viz.scene_feed says it is due: every 1 / markers_rate_hz of simulated time during an
  episode, on every change, once a second while idle; built after the next state went out (lockstep)
  or while the state is held for its release (real time), as CDR bytes (~0.2-0.4 ms for 45-75 markers;
  /diagnostics reports the mean and the largest).
- the snapshot of an episode's end (pbd_grasp.learning.sim_episodes.save_snapshot) into snapshot_dir
  ('': none); a failure is logged, never raised.
The parameters are read from the node's live parameter dict at each use (ros2 param set takes effect).
"""
from __future__ import annotations

from collections.abc import Callable

from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

from pbd_grasp.learning.sim_episodes import save_snapshot
from pbd_grasp.ros.messages import camera_msgs
from pbd_grasp.ros.qos import CAMERA, MARKERS
from pbd_grasp.viz.scene_feed import SceneFeed

CAMERA_NAME, CAMERA_FRAME = "table_cam", "table_cam_optical"


class SceneOutputs:
    """The publishers, the camera timer and the marker feed of one node's simulator.

    Args:
        node: the publishing node (a pbd_grasp.ros.cell_node.CellNode).
        sim: its pbd_grasp.sim.HandSimulator.
        params: the node's parameters (markers_rate_hz, camera_rate_hz, camera_width, camera_height,
            snapshot_dir), read at each use.
        busy: busy() is True while an episode runs (no camera image then).
    """

    def __init__(self, node, sim, params: dict, busy: Callable[[], bool]) -> None:
        self._node, self._sim, self._params, self._busy = node, sim, params, busy
        self.feed = SceneFeed(sim.model, params["markers_rate_hz"])
        self.image_pub = node.create_publisher(Image, "camera/image_raw", CAMERA)
        self.info_pub = node.create_publisher(CameraInfo, "camera/camera_info", CAMERA)
        self.markers_pub = node.create_publisher(MarkerArray, "scene/markers", MARKERS)
        self._camera_timer = None
        self.restart_camera()

    def restart_camera(self) -> None:
        """(Re)start the camera timer at camera_rate_hz (none at 0)."""
        self._camera_timer = self._node.retimer(self._camera_timer, self._params["camera_rate_hz"], self._camera)

    def markers_if_due(self, pacer) -> None:
        """Publish scene/markers when due (the running episode paced by `pacer`)."""
        tick = self._sim.tick
        payload = self.feed.message(self._sim.data, tick, self._busy(), pacer, self.markers_pub.get_subscription_count)
        if payload is not None:
            self.markers_pub.publish(payload)
            self.feed.sent(tick)

    def _camera(self) -> None:
        """Render and publish one camera image and its CameraInfo (not while an episode runs)."""
        if self._busy():
            return
        width, height = self._params["camera_width"], self._params["camera_height"]
        try:
            rgb = self._sim.render(CAMERA_NAME, width, height)
        except Exception as exc:  # noqa: BLE001 - no GL: keep the node alive, say why once in a while
            self._node.get_logger().error(f"camera rendering failed: {exc}", throttle_duration_sec=30.0)
            return
        image, info = camera_msgs(rgb, self._sim.camera_info(CAMERA_NAME, width, height)["K"],
                                  self._node.get_clock().now().to_msg(), CAMERA_FRAME)
        self.image_pub.publish(image)
        self.info_pub.publish(info)

    def snapshot(self, plan_id: str) -> None:
        """The episode's snapshot <snapshot_dir>/<plan_id>.png (none when snapshot_dir is '')."""
        try:
            if self._params["snapshot_dir"]:
                save_snapshot(self._sim, self._params["snapshot_dir"], plan_id)
        except Exception as exc:  # noqa: BLE001 - a failed snapshot must not stop the cell
            self._node.get_logger().error(f"snapshot failed: {exc}")
