"""A user's grasp classifier in place of the cell's `grasp_classifier` (plain rclpy, ~60 lines).

It takes the role by its contract (docs/contracts.md, `grasp_classifier`): it reads /glove/joint_states
and publishes one HumanGrasp on /grasp/human per demonstration, transient-local. Its "model" is the
simplest there is: every demonstration is parameter `grasp_type` (a name of config/grasp_mapping.yaml).
A grasp is where the glove's readings move away from their resting values (RMS over the sensors above
`on_deg`); it has ended once that RMS has dropped `drop_deg` below its peak (the hand lets go); the next
50 samples are the new resting values.

    python examples/my_grasp_classifier.py --ros-args -p grasp_type:=small_diameter
    pbd-grasp demo --external grasp_classifier      # in another shell, same ROS_DOMAIN_ID
"""
import math

import rclpy
from pbd_grasp_msgs.msg import HumanGrasp
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

REST_SAMPLES = 50  # the first samples (the glove streams the resting hand before a demonstration)


class MyGraspClassifier(Node):
    def __init__(self):
        super().__init__("my_grasp_classifier")
        self.grasp_type = self.declare_parameter("grasp_type", "small_diameter").value
        self.on_deg = self.declare_parameter("on_deg", 15.0).value
        self.drop_deg = self.declare_parameter("drop_deg", 7.0).value
        self.rest: list[list[float]] = []
        self.peak_deg = 0.0  # of the grasp under way (0: none)
        self.count = 0
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub = self.create_publisher(HumanGrasp, "/grasp/human", latched)
        stream = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(JointState, "/glove/joint_states", self.on_glove, stream)

    def on_glove(self, msg: JointState):
        if len(self.rest) < REST_SAMPLES:
            self.rest.append(list(msg.position))
            return
        baseline = [sum(column) / len(column) for column in zip(*self.rest)]
        rms = math.sqrt(sum((p - b) ** 2 for p, b in zip(msg.position, baseline)) / len(baseline))
        activation_deg = math.degrees(rms)
        if not self.peak_deg and activation_deg > self.on_deg:
            self.start = msg.header.stamp
        if self.peak_deg or activation_deg > self.on_deg:
            self.peak_deg = max(self.peak_deg, activation_deg)
        if self.peak_deg and activation_deg < self.peak_deg - self.drop_deg:
            self.peak_deg, self.rest = 0.0, []
            self.count += 1
            out = HumanGrasp(demonstration_id=f"my_grasp_classifier-{self.count}", grasp_type=self.grasp_type,
                             confidence=1.0, class_names=[self.grasp_type], class_scores=[1.0],
                             grasp_start=self.start, grasp_end=msg.header.stamp)
            out.header = msg.header
            self.pub.publish(out)
            self.get_logger().info(f"demonstration {self.count}: {self.grasp_type}")


def main():
    rclpy.init()
    try:
        rclpy.spin(MyGraspClassifier())
    except (KeyboardInterrupt, ExternalShutdownException):  # Ctrl-C (rclpy shuts the context down)
        pass


if __name__ == "__main__":
    main()
