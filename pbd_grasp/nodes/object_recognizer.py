"""Node `object_recognizer`: which objects lie where on the table, and which one the teacher moved.

Subscribes /camera/image_raw (sensor_msgs/Image, rgb8), /camera/camera_info, /demo/phase
(pbd_grasp_msgs/DemoPhase 'before' | 'after') and /grasp/human (latest HumanGrasp). On a phase it recognizes
the first image stamped at or after the phase's stamp (pbd_grasp.vision, RFCH) and publishes /objects/detections
(ObjectDetectionArray, transient-local); on 'after' it compares with the 'before' snapshot and
publishes /demo/event (DemonstrationEvent with the latest human grasp). The service
/object_recognizer/recognize (RecognizeObjects) does the same on the latest image. Bad images
(wrong encoding, size, empty) are logged and dropped; the node keeps running. The recognized poses
of the 'before' and 'after' snapshots also go out as markers on /scene/markers (namespaces
recognized/before, recognized/after; pbd_grasp.viz.markers.detection_markers), the 'after' message
with the 'before' poses beside it.
"""
from __future__ import annotations

import time

import numpy as np
from pbd_grasp_msgs.msg import DemonstrationEvent, DemoPhase, HumanGrasp, ObjectDetection, ObjectDetectionArray
from pbd_grasp_msgs.srv import RecognizeObjects
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

from pbd_grasp.infra.resources import share_path
from pbd_grasp.parameters.object_recognizer import SCHEMA
from pbd_grasp.robot import limits
from pbd_grasp.ros.cell_node import CellNode, RateLimitedLog, run_node
from pbd_grasp.ros.messages import table_pose_msg
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import CAMERA, EVENTS, LATCHED, MARKERS, reader
from pbd_grasp.vision import Recognizer, RfchModel, which_moved
from pbd_grasp.viz.cdr import encode_marker_array
from pbd_grasp.viz.markers import MarkerStream, detection_markers
from pbd_grasp.vocabulary import S_PER_NS, stamp_ns

SNAPSHOTS = (DemoPhase.BEFORE, DemoPhase.AFTER, "")


def image_to_array(msg: Image) -> np.ndarray:
    """(height, width, 3) uint8 RGB view of an rgb8 Image. Raises ValueError naming what is wrong."""
    if msg.encoding != "rgb8":
        raise ValueError(f"image encoding {msg.encoding!r}, expected 'rgb8'")
    if msg.width == 0 or msg.height == 0 or len(msg.data) == 0:
        raise ValueError(f"empty image ({msg.width} x {msg.height}, {len(msg.data)} bytes)")
    if msg.step < 3 * msg.width or len(msg.data) != msg.step * msg.height:
        raise ValueError(f"image data is {len(msg.data)} bytes with step {msg.step}, expected "
                         f"{msg.height} rows of >= {3 * msg.width} bytes")
    rows = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.step)
    return np.ascontiguousarray(rows[:, :3 * msg.width].reshape(msg.height, msg.width, 3))


class ObjectRecognizerNode(CellNode):
    """Thin wrapper: Image -> Recognizer -> ObjectDetectionArray; before/after -> DemonstrationEvent."""

    def __init__(self) -> None:
        super().__init__("object_recognizer")
        self.p = declare(self, SCHEMA)
        model_file = self.p["model_file"]
        self.recognizer = Recognizer(RfchModel.load(share_path(model_file)))
        self._errors = RateLimitedLog(self.get_logger())
        self._latest: Image | None = None
        self._pending: tuple[str, int] | None = None  # (phase, its stamp [ns])
        self._before = None
        self._human = HumanGrasp()
        self.detections_pub = self.create_publisher(ObjectDetectionArray, "objects/detections", LATCHED)
        self.event_pub = self.create_publisher(DemonstrationEvent, "demo/event", EVENTS)
        self.markers_pub = self.create_publisher(MarkerArray, "scene/markers", MARKERS)
        self._marker_stream = MarkerStream()
        self._before_markers: list = []
        self.create_subscription(Image, "camera/image_raw", self._on_image, reader(CAMERA))
        self.create_subscription(CameraInfo, "camera/camera_info", self._on_info, reader(CAMERA))
        self.create_subscription(DemoPhase, "demo/phase", self._on_phase, EVENTS)
        self.create_subscription(HumanGrasp, "grasp/human", self._on_human, LATCHED)
        self.create_service(RecognizeObjects, "~/recognize", self._on_recognize)
        self._info_checked = False
        self.get_logger().info(f"RFCH model {model_file}: {[o.name for o in self.recognizer.model.objects]}")

    def _on_info(self, msg: CameraInfo) -> None:
        if self._info_checked:
            return
        self._info_checked = True
        camera = self.recognizer.model.camera
        if (msg.width, msg.height) != (camera.width, camera.height) or not np.allclose(
                np.reshape(msg.k, (3, 3)), camera.K, rtol=1e-3, atol=0.5):
            self.get_logger().error(f"camera_info ({msg.width} x {msg.height}, K {list(msg.k)}) differs from "
                                    f"the trained camera ({camera.width} x {camera.height}); retrain")

    def _on_human(self, msg: HumanGrasp) -> None:
        self._human = msg

    def _on_phase(self, msg: DemoPhase) -> None:
        if msg.phase not in (DemoPhase.BEFORE, DemoPhase.AFTER):
            self._errors.error(f"demonstration phase {msg.phase!r} dropped: expected "
                               f"{DemoPhase.BEFORE!r} or {DemoPhase.AFTER!r}")
            return
        malformed = limits.stamp(msg.header.stamp)
        if malformed:
            self._errors.error(f"demonstration phase {msg.phase!r} dropped: {malformed}")
            return
        ahead_s = (stamp_ns(msg.header.stamp) - self.get_clock().now().nanoseconds) * S_PER_NS
        if ahead_s > self.p["max_phase_ahead_s"]:
            self._errors.error(f"demonstration phase {msg.phase!r} dropped: stamped {ahead_s:.1f} s in the "
                               f"future (more than max_phase_ahead_s = {self.p['max_phase_ahead_s']} s), so no "
                               "image would ever be stamped after it")
            return
        self._pending = (msg.phase, stamp_ns(msg.header.stamp))

    def _on_image(self, msg: Image) -> None:
        self._latest = msg
        # An image rendered before the phase (still in flight when it arrived) shows the old scene.
        if self._pending is not None and stamp_ns(msg.header.stamp) >= self._pending[1]:
            snapshot, self._pending = self._pending[0], None
            self._process(msg, snapshot)

    def _on_recognize(self, request, response):
        if request.snapshot not in SNAPSHOTS:
            response.success, response.message = False, f"snapshot {request.snapshot!r} not in {SNAPSHOTS}"
        elif self._latest is None:
            response.success, response.message = False, "no camera image received yet"
        else:
            detections, response.message = self._process(self._latest, request.snapshot)
            response.success = detections is not None
            if detections is not None:
                response.detections = detections
        if not response.success:
            self.get_logger().warning(f"recognize refused: {response.message}")
        return response

    def _process(self, msg: Image, snapshot: str):
        """Recognize one image as `snapshot`; returns (ObjectDetectionArray or None, message)."""
        start = time.perf_counter()
        try:
            detections = self.recognizer.recognize(image_to_array(msg))
        except ValueError as exc:
            self._errors.error(f"camera image dropped: {exc}")
            return None, f"bad image: {exc}"
        out = ObjectDetectionArray(processing_time=time.perf_counter() - start)
        out.header = msg.header
        out.detections = [ObjectDetection(name=d.name, x=d.pose.x, y=d.pose.y, phi=d.pose.phi,
                                          phi_defined=d.phi_defined, score=d.score) for d in detections]
        self.detections_pub.publish(out)
        message = f"{len(detections)} objects: {', '.join(d.name for d in detections)}"
        if snapshot in (DemoPhase.BEFORE, DemoPhase.AFTER):
            self._publish_markers(snapshot, detections, stamp_ns(msg.header.stamp))
        if snapshot == DemoPhase.BEFORE:
            self._before = detections
        elif snapshot == DemoPhase.AFTER:
            message += "; " + self._publish_event(msg, detections)
        self.get_logger().info(f"{snapshot or 'snapshot'}: {message} ({out.processing_time * 1e3:.1f} ms)")
        return out, message

    def _publish_markers(self, snapshot: str, detections, stamp: int) -> None:
        """The recognized poses of `snapshot` (and, after, the 'before' ones) on /scene/markers."""
        markers = detection_markers(snapshot, detections, stamp)
        if snapshot == DemoPhase.BEFORE:
            self._before_markers = markers
        else:
            for m in self._before_markers:
                m.stamp_ns = stamp
            markers = self._before_markers + markers
        self.markers_pub.publish(encode_marker_array(self._marker_stream.update(markers)))

    def _publish_event(self, msg: Image, after) -> str:
        if self._before is None:
            return "no 'before' snapshot to compare with"
        event = which_moved(self._before, after, self.p["min_move_m"], np.radians(self.p["min_turn_deg"]))
        if event is None:
            return "no object moved"
        out = DemonstrationEvent(
            demonstration_id=self._human.demonstration_id, object_name=event.object_name,
            from_pose=table_pose_msg(event.from_pose), to_pose=table_pose_msg(event.to_pose),
            phi_defined=event.phi_defined, grasp=self._human)
        out.header = msg.header
        self.event_pub.publish(out)
        return (f"{event.object_name} moved ({event.from_pose.x:.3f}, {event.from_pose.y:.3f}) -> "
                f"({event.to_pose.x:.3f}, {event.to_pose.y:.3f}) m")


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(ObjectRecognizerNode, "object_recognizer", args)
