"""A user's controller in place of the cell's `hybrid_controller` (plain rclpy): the 1 kHz lane contract
(docs/contracts.md, `hybrid_controller` and the lockstep protocol) with a law of its own.

Each tick hand_sim publishes /hand/joint_states and /hand/tactile stamped k ms; this node pairs them by
stamp and answers /hand/effort_command for tick k (`tick`, the episode's `plan_id` from /hand/episode,
4 torques [N m] for spread, f1, f2, f3). A re-sent state is simply answered again. The law: PD on the
spread to the plan's preshape, and on each finger a closing torque that, once its pad touches, becomes
a hold torque plus a proportional pad-force term towards the plan's force set-point / 3 [N].

    python examples/my_controller.py
    pbd-grasp grasp --external hybrid_controller --plot grasp.png   # in another shell, same ROS_DOMAIN_ID
"""
import rclpy
from pbd_grasp_msgs.msg import GraspPlan, HandCommand, TactileArray
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

JOINTS = ("spread", "f1_proximal", "f2_proximal", "f3_proximal")
LIMITS_NM = (0.9, 1.4, 1.4, 1.4)  # inside the actuator limits (1.0, 1.5, 1.5, 1.5 N m): hand_sim drops beyond
KP, KD = 2.0, 0.05  # spread PD [N m/rad], [N m s/rad]
CLOSE_NM, HOLD_NM, KF = 0.5, 0.3, 0.08  # closing, hold torque [N m], pad force gain [N m/N]
CONTACT_N = 0.2  # a pad force above this is contact [N]


class MyController(Node):
    def __init__(self):
        super().__init__("my_controller")
        lane = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub = self.create_publisher(HandCommand, "/hand/effort_command", lane)
        self.create_subscription(JointState, "/hand/joint_states", self.on_joints, lane)
        self.create_subscription(TactileArray, "/hand/tactile", self.on_tactile, lane)
        self.create_subscription(GraspPlan, "/hand/episode", self.on_plan, latched)
        self.plan = None
        self.joints = {}  # stamp [ns] -> the 4 actuated joint angles [rad]
        self.pads = {}  # stamp [ns] -> the tactile half of that tick (whichever half comes second answers)
        self.last = None  # (time [s], spread [rad])
        self.touched = [False, False, False]

    def on_plan(self, plan: GraspPlan):
        self.plan, self.joints, self.pads, self.last, self.touched = plan, {}, {}, None, [False, False, False]
        self.get_logger().info(f"episode {plan.plan_id}: set-point {plan.force_setpoint or 5.0} N")

    def on_joints(self, msg: JointState):
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        self.joints[stamp] = [msg.position[list(msg.name).index(j)] for j in JOINTS]
        for old in [s for s in self.joints if s < stamp - 10**8]:  # keep 0.1 s
            del self.joints[old]
        if stamp in self.pads:
            self.answer(self.pads.pop(stamp), self.joints[stamp])

    def on_tactile(self, msg: TactileArray):
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        if stamp in self.joints:
            self.answer(msg, self.joints[stamp])
        else:
            self.pads = {stamp: msg}

    def answer(self, msg: TactileArray, q: list):
        """The command of tick msg.tick for its state: joint angles q (4,) [rad], pad forces [N]."""
        if self.plan is None:
            return
        t = msg.tick * 1e-3
        speed = 0.0 if self.last is None or t <= self.last[0] else (q[0] - self.last[1]) / (t - self.last[0])
        self.last = (t, q[0])
        torques = [KP * (self.plan.preshape[0] - q[0]) - KD * speed]
        pad_target_n = (self.plan.force_setpoint or 5.0) / 3.0
        for i, force in enumerate(msg.normal_force[:3]):
            self.touched[i] = self.touched[i] or force > CONTACT_N
            torques.append(HOLD_NM + KF * (pad_target_n - force) if self.touched[i] else CLOSE_NM)
        effort = [max(-limit, min(limit, tau)) for tau, limit in zip(torques, LIMITS_NM)]
        command = HandCommand(tick=msg.tick, plan_id=self.plan.plan_id, joint_names=["spread", "f1", "f2", "f3"],
                              effort=effort)
        command.header.stamp = msg.header.stamp
        self.pub.publish(command)


def main():
    rclpy.init()
    node = MyController()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
