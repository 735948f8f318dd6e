"""Node `grasp_classifier`: recognizes the human grasp of each demonstration in the live glove stream.

Subscribes /glove/joint_states (JointState, 18 named sensors) and /glove/tracker/wrist (PoseStamped);
segments the stream (pbd_grasp.grasp_recognition.segmentation) and, once per demonstration, publishes
/grasp/human (HumanGrasp: type, Cutkosky number, confidence, per-class scores, grasp phase times),
transient-local so late joiners get the latest. Bad samples (NaN, angles beyond limits.MAX_ANGLE_RAD,
wrong names or count, a non-unit wrist quaternion, malformed stamps or stamps out of order or far off,
on either stream: pbd_grasp.infra.streams) are dropped, counted and logged at most once a second per kind;
the node keeps running. Never subscribes to /glove/ground_truth.
"""
from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from pbd_grasp_msgs.msg import HumanGrasp
from sensor_msgs.msg import JointState

from pbd_grasp.grasp_recognition import models
from pbd_grasp.grasp_recognition.features import glove_vector, quaternion_xyzw
from pbd_grasp.grasp_recognition.segmentation import GraspSegmenter, SegmenterConfig
from pbd_grasp.infra.plugins import PluginNotFound
from pbd_grasp.infra.streams import StampGuard
from pbd_grasp.parameters import ParameterError, section
from pbd_grasp.parameters.grasp_classifier import SCHEMA
from pbd_grasp.robot import limits
from pbd_grasp.ros.cell_node import CellNode, RateLimitedLog, run_node
from pbd_grasp.ros.messages import time_msg
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import LATCHED, STREAM, reader
from pbd_grasp.vocabulary import ns_of_s, stamp_s

_NO_POSE = np.full(4, np.nan)


class GraspClassifierNode(CellNode):
    """Thin wrapper: messages -> arrays -> GraspSegmenter -> the classifier model (parameter classifier,
    pbd_grasp.grasp_recognition.models) -> HumanGrasp."""

    def __init__(self) -> None:
        super().__init__("grasp_classifier")
        self.p = declare(self, SCHEMA, self._apply)
        self.segmenter = GraspSegmenter(SegmenterConfig.from_params(section(self.p, "segmentation")),
                                        self.p["max_stamp_jump_s"])
        try:
            self.classifier = models.load(self.p["classifier"], self.p["model_path"] or None)
        except PluginNotFound as exc:
            raise ParameterError(f"parameter 'classifier': {exc}") from None
        self._wrist = _NO_POSE
        self._wrist_s = -np.inf
        self._wrist_stamps = StampGuard(self.p["max_stamp_jump_s"])  # the tracker's stream, like the glove's
        self._count = 0
        self._errors = RateLimitedLog(self.get_logger())
        self.pub = self.create_publisher(HumanGrasp, "grasp/human", LATCHED)
        self.create_subscription(JointState, "glove/joint_states", self._on_joints, reader(STREAM))
        self.create_subscription(PoseStamped, "glove/tracker/wrist", self._on_wrist, reader(STREAM))

    def _apply(self, name: str, value) -> None:
        if name == "max_stamp_jump_s":
            self.segmenter.stamps.max_jump_s = self._wrist_stamps.max_jump_s = value

    def _error(self, text: str) -> None:
        self._errors.error(text)

    def _on_wrist(self, msg: PoseStamped) -> None:
        o = msg.pose.orientation
        try:
            wrist = quaternion_xyzw([o.x, o.y, o.z, o.w])
            why = limits.stamp(msg.header.stamp) or self._wrist_stamps.check(stamp_s(msg.header.stamp))
            if why:
                raise ValueError(why)
        except ValueError as exc:
            self._error(f"wrist pose dropped: {exc}")
            return
        self._wrist, self._wrist_s = wrist, stamp_s(msg.header.stamp)

    def _on_joints(self, msg: JointState) -> None:
        stamp = stamp_s(msg.header.stamp)
        try:
            malformed = limits.stamp(msg.header.stamp)
            if malformed:
                raise ValueError(f"glove {malformed}")
            joints = glove_vector(msg.name, msg.position)
            fresh = abs(stamp - self._wrist_s) <= self.p["max_wrist_age_s"]
            start = time.perf_counter()
            segment = self.segmenter.push(stamp, joints, self._wrist if fresh else _NO_POSE)
            if segment is None:
                return
            prediction = self.classifier.predict(segment.features)
            latency_ms = (time.perf_counter() - start) * 1e3
        except ValueError as exc:  # bad sample, or a demonstration without a usable grasp phase
            self._error(f"glove sample dropped: {exc}")
            return
        self._count += 1
        out = HumanGrasp(
            demonstration_id=f"grasp-{ns_of_s(segment.start_s)}",
            grasp_type=prediction.grasp_type, cutkosky_number=prediction.cutkosky_number,
            confidence=prediction.confidence, class_names=list(prediction.class_names),
            class_scores=prediction.scores.tolist(), grasp_start=time_msg(ns_of_s(segment.grasp_start_s)),
            grasp_end=time_msg(ns_of_s(segment.grasp_end_s)))
        out.header.stamp = msg.header.stamp
        out.header.frame_id = msg.header.frame_id
        self.pub.publish(out)
        self.get_logger().info(
            f"demonstration {self._count}: {prediction.grasp_type} (Cutkosky "
            f"{prediction.cutkosky_number}, confidence {prediction.confidence:.3f}), grasp phase "
            f"{segment.grasp_start_s:.2f}-{segment.grasp_end_s:.2f} s, {segment.n_hold} of "
            f"{segment.n_samples} samples, classified in {latency_ms:.2f} ms")


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(GraspClassifierNode, "grasp_classifier", args)
