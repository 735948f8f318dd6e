"""The far end of the loop benchmark's raw ping-pong: answers every /hand/tactile with a zero
/hand/effort_command for its tick, through the same QoS and FastLane as hybrid_controller, with no
control law and no pairing: the limit of the two-process loop on this machine.

Run by `pbd-grasp bench loop` as `python -m pbd_grasp.graph.bench_pong SPIN_S RT_PRIORITY`.
"""
from __future__ import annotations

import sys

from pbd_grasp_msgs.msg import HandCommand, TactileArray

from pbd_grasp.ros.cell_node import CellNode, enable_realtime, run_node
from pbd_grasp.ros.lockstep_io import FastLane
from pbd_grasp.ros.qos import LOCKSTEP
from pbd_grasp.vocabulary import HAND_DOF_NAMES


class Pong(CellNode):
    def __init__(self) -> None:
        super().__init__("bench_pong")
        self.command = HandCommand(joint_names=list(HAND_DOF_NAMES), effort=[0.0] * 4)
        self.pub = self.create_publisher(HandCommand, "/hand/effort_command", LOCKSTEP)
        self.sub = self.create_subscription(TactileArray, "/hand/tactile", self._on_tactile, LOCKSTEP)

    def _on_tactile(self, msg: TactileArray) -> None:
        self.command.tick = msg.tick
        self.pub.publish(self.command)


def main() -> int:
    spin_s, priority = float(sys.argv[1]), int(sys.argv[2])

    def make_spin(node: Pong, executor):
        enable_realtime(node, priority, True)
        lane = FastLane([node.sub], executor, spin_s=spin_s)
        return lambda: lane.spin_once(0.01)

    return run_node(Pong, "bench_pong", ["bench_pong"], make_spin)


if __name__ == "__main__":
    sys.exit(main())
