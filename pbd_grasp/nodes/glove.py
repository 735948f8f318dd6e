"""Node `glove`: the simulated teacher's data glove and wrist tracker (pbd_grasp.glove).

Streams /glove/joint_states (sensor_msgs/JointState, 18 named sensors [rad]) and /glove/tracker/wrist
(geometry_msgs/PoseStamped, table frame) at rate_hz. Between demonstrations it streams the resting
hand; the service /glove/start_demonstration (StartDemonstration) generates a whole demonstration
(pbd_grasp.glove.demonstration) and streams it, and publishes the ground truth on /glove/ground_truth
(HumanGrasp, evaluation only). Samples are stamped on the node clock (wall or /clock with
use_sim_time) at their nominal times; a late timer catches up, so no sample is lost.
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from pbd_grasp_msgs.msg import HumanGrasp
from pbd_grasp_msgs.srv import StartDemonstration
from sensor_msgs.msg import JointState

from pbd_grasp.glove.demonstration import generate_demonstration, rest_samples
from pbd_grasp.glove.demonstrator import Variability
from pbd_grasp.glove.hand_model import GRASP_NAMES, SENSOR_NAMES
from pbd_grasp.parameters import section
from pbd_grasp.parameters.glove import SCHEMA
from pbd_grasp.robot import limits
from pbd_grasp.ros.cell_node import CellNode, run_node
from pbd_grasp.ros.messages import table_pose, time_msg
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import EVENTS, STREAM
from pbd_grasp.vocabulary import NS_PER_S, S_PER_NS, ns_of_s

_MAX_CATCH_UP = 50  # samples published per timer call at most (a stalled machine catches up gradually)


class GloveNode(CellNode):
    """Thin wrapper: timer -> next samples of the current demonstration (or rest) -> messages."""

    def __init__(self) -> None:
        super().__init__("glove")
        self.p = declare(self, SCHEMA, self._apply)
        self.variability = Variability.from_params(section(self.p, "variability"))
        self.rate_hz = self.p["rate_hz"]
        self.idle_demonstrator = self.p["demonstrator"]
        self._rng = np.random.default_rng()
        self._demo = None            # the demonstration being streamed
        self._demo_start_ns = 0
        self._next = 0               # index of its next sample
        self._last_ns = -1
        self._count = 0

        self.joint_pub = self.create_publisher(JointState, "glove/joint_states", STREAM)
        self.wrist_pub = self.create_publisher(PoseStamped, "glove/tracker/wrist", STREAM)
        self.truth_pub = self.create_publisher(HumanGrasp, "glove/ground_truth", EVENTS)
        self.create_service(StartDemonstration, "~/start_demonstration", self._on_start)
        self.create_timer(1.0 / self.rate_hz, self._on_timer)

    def _apply(self, name: str, value) -> None:
        """A dynamic parameter changed: it takes effect at the next sample or demonstration."""
        if name.startswith("variability."):
            self.variability = Variability.from_params(section(self.p, "variability"))
        elif name == "demonstrator":
            self.idle_demonstrator = value

    def _on_start(self, request, response):
        if self._demo is not None:
            response.accepted = False
            response.message = "a demonstration is already being streamed; try again when it ends"
            return response
        # demonstrator 0 in a request = this node's `demonstrator` parameter
        demonstrator = int(request.demonstrator) or self.idle_demonstrator
        try:
            from_pose = limits.table_pose("from_pose", table_pose(request.from_pose))
            to_pose = limits.table_pose("to_pose", table_pose(request.to_pose))
            demo = generate_demonstration(request.grasp_type, request.object_name, from_pose, to_pose,
                                          demonstrator, int(request.seed), self.variability, self.rate_hz)
        except ValueError as exc:
            self.get_logger().warning(f"StartDemonstration refused: {exc}")
            response.accepted, response.message = False, str(exc)
            return response
        self._count += 1
        self._demo, self._next = demo, 0
        # A new person puts the glove on: their resting hand streams for a while first.
        settle_ns = 0 if demonstrator == self.idle_demonstrator else int(self.p["settle_s"] * NS_PER_S)
        self.idle_demonstrator = demonstrator
        self._demo_start_ns = max(self.get_clock().now().nanoseconds, self._last_ns + 1) + settle_ns
        demo_id = f"glove-{self._count}-{demo.grasp_type}-{demo.object_name}-d{demonstrator}-s{demo.seed}"
        self.truth_pub.publish(HumanGrasp(
            demonstration_id=demo_id, grasp_type=demo.grasp_type, cutkosky_number=demo.cutkosky_number,
            confidence=1.0, class_names=list(GRASP_NAMES),
            class_scores=[float(g == demo.grasp_type) for g in GRASP_NAMES],
            grasp_start=time_msg(self._demo_start_ns + int(demo.grasp_start_s * NS_PER_S)),
            grasp_end=time_msg(self._demo_start_ns + int(demo.grasp_end_s * NS_PER_S))))
        self.get_logger().info(f"demonstration {demo_id}: {demo.duration_s:.2f} s, "
                               f"{len(demo.time_s)} samples")
        response.accepted, response.message = True, "streaming"
        response.demonstration_id = demo_id
        response.duration = demo.duration_s + settle_ns * S_PER_NS
        return response

    def _on_timer(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        demo = self._demo
        if demo is None or now_ns < self._demo_start_ns:  # resting (or a new wearer settling)
            if self.p["idle_publish"] and now_ns > self._last_ns:
                joints, pos, quat = rest_samples(self.idle_demonstrator, self.variability, 1, self._rng)
                self._publish(now_ns, joints[0], pos[0], quat[0])
            return
        for _ in range(_MAX_CATCH_UP):
            if self._next >= len(demo.time_s):
                self._demo = None
                return
            stamp_ns = self._demo_start_ns + ns_of_s(demo.time_s[self._next])
            if stamp_ns > now_ns:
                return
            i = self._next
            self._publish(stamp_ns, demo.joint_rad[i], demo.wrist_pos_m[i], demo.wrist_quat_xyzw[i])
            self._next += 1

    def _publish(self, stamp_ns: int, joints, pos, quat) -> None:
        stamp = time_msg(stamp_ns)
        js = JointState(name=list(SENSOR_NAMES), position=joints.tolist())
        js.header.stamp, js.header.frame_id = stamp, self.p["frame_id"]
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, self.p["frame_id"]
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in pos)
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in quat)
        self.wrist_pub.publish(pose)
        self.joint_pub.publish(js)
        self._last_ns = stamp_ns


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(GloveNode, "glove", args)
