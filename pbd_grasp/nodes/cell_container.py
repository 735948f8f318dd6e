"""Executable `cell_container`: several of the cell's nodes as nodes of one process, on one executor.

In the spirit of ROS 2's component_container: the parameter `nodes` names the nodes it hosts
(`cell_container --ros-args -p nodes:="[hand_sim,hybrid_controller]" --params-file ...`); each one is
the same node class its own executable runs, with its own name, parameters (its section of the
--params-file(s)), publishers, subscriptions and services. They still talk over ROS topics with
the same names, types and QoS, so a recorder, a viewer or `ros2 topic` sees the same graph; rclpy
has no intra-process transport like rclcpp's, but Fast DDS delivers a message to a reader of the
same process during the publish call, without a thread wake-up.

Hosting the lane (hand_sim and hybrid_controller): one FastLane (pbd_grasp.ros.lockstep_io) serves
the lane's subscriptions of both nodes (the controller's plan and state readers, hand_sim's command
reader), so a tick -- state out, the controller's callback, its command, hand_sim's step -- runs in
one thread without a wake-up or a context switch between processes; the lane hands the loop back to
the executor every few rounds (services, timers, the rest of both nodes) and to hand_sim's pacing.
Other hosted nodes run on the same executor.

Failures: a node whose constructor fails with a bad start value ends the process with exit code 2
naming it (like its own executable); an exception in a hosted node's callback ends the process with
exit code 1 and a last line `cell_container: node '<name>' failed: <error>` (the launcher names the
node from it). An unknown node name: exit code 2 listing the known ones.
"""
from __future__ import annotations

import importlib
import json
import os
import sys
import traceback

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from pbd_grasp.lane.lockstep import COMPOSED_ROUNDS, SLOW_PERIOD_S
from pbd_grasp.parameters.cell_container import FAILED_PREFIX, SCHEMA
from pbd_grasp.ros.cell_node import (
    ACK_WAIT_S,
    PUBLISHED_PREFIX,
    START_ERRORS,
    CellNode,
    enable_realtime,
    init_ros,
)
from pbd_grasp.ros.lockstep_io import FastLane
from pbd_grasp.ros.parameters import declare

# node name -> (module, class) of the node classes a container can host (parameters.cell_container.HOSTABLE)
NODE_CLASSES = {"hand_sim": ("pbd_grasp.nodes.hand_sim", "HandSimNode"),
                "hybrid_controller": ("pbd_grasp.nodes.hybrid_controller", "HybridControllerNode"),
                "glove": ("pbd_grasp.nodes.glove", "GloveNode"),
                "grasp_classifier": ("pbd_grasp.nodes.grasp_classifier", "GraspClassifierNode"),
                "object_recognizer": ("pbd_grasp.nodes.object_recognizer", "ObjectRecognizerNode"),
                "grasp_mapper": ("pbd_grasp.nodes.grasp_mapper", "GraspMapperNode")}
IDLE_WAIT_S = 0.05  # executor wait while no episode runs [s]
# Fast DDS transports of the container's participant (unless the environment sets them): UDP only.
# Its lane publishes as fast as it computes (~3,000-5,000 ticks/s, four messages a tick); through
# Fast DDS's shared-memory transport (512 KB per participant with localhost-only discovery) a
# reader in another process then stopped receiving (a recorder kept 879 of 2,000 states and missed
# /grasp/result), and the cell's graph client missed the hosted nodes' names for 60 s, 3 of 3
# times at load 13-16 here; over UDP loopback 3 of 3 ran whole. Messages between the hosted nodes
# never use a transport (Fast DDS delivers within the process).
TRANSPORTS_VARIABLE, TRANSPORTS = "FASTDDS_BUILTIN_TRANSPORTS", "UDPv4"


class ContainerNode(CellNode):
    """The container's own node: its `nodes` parameter (read-only, checked against the hostable ones)."""

    def __init__(self) -> None:
        super().__init__("cell_container")
        self.p = declare(self, SCHEMA)
        if len(set(self.p["nodes"])) != len(self.p["nodes"]):
            raise ValueError(f"parameter 'nodes' names a node twice: {self.p['nodes']}")


def node_class(name: str) -> type[CellNode]:
    """The class of hostable node `name`."""
    module, cls = NODE_CLASSES[name]
    return getattr(importlib.import_module(module), cls)


def lane_spin(nodes: dict[str, CellNode], executor):
    """The loop body of a container: the lane's subscriptions of the hosted lane nodes through one
    FastLane, hand_sim's time-driven part (pacing, re-sends, timeouts) after every wake-up, the rest
    through the executor (at the lane's slow period during an episode)."""
    hand, controller = nodes.get("hand_sim"), nodes.get("hybrid_controller")
    subs = ([controller.plan_sub, *controller.state_subs] if controller else []) + ([hand.cmd_sub] if hand else [])
    for node in (hand, controller):
        if node is not None:
            enable_realtime(node, node.p["rt_priority"], node.p["lock_memory"])
    if not subs:
        return lambda: executor.spin_once(timeout_sec=IDLE_WAIT_S)
    spin_node = hand or controller
    lane = FastLane(subs, executor, spin_s=spin_node.p["spin_s"], logger=spin_node.get_logger(),
                    max_rounds=COMPOSED_ROUNDS)

    def spin() -> None:
        lane.spin_s = spin_node.p["spin_s"]
        if hand is not None and hand.cell.running:
            lane.spin_once(hand.cell.pacer.wait_s(), paced=hand.cell.pacer.holding)
            hand.cell.poll()
        elif controller is not None and controller.loop.episode_active:
            lane.spin_once(SLOW_PERIOD_S)
        elif not lane.drain():
            executor.spin_once(timeout_sec=IDLE_WAIT_S)
        if hand is not None:
            hand.markers_if_due()

    return spin


def failed_node(exc: BaseException, nodes: dict[str, CellNode]) -> str:
    """The name of the hosted node in whose code `exc` was raised (its innermost frame of a hosted
    node's method), else 'cell_container'."""
    hosted = {id(node): name for name, node in nodes.items()}
    name = "cell_container"
    for frame, _ in traceback.walk_tb(exc.__traceback__):
        owner = frame.f_locals.get("self")
        if id(owner) in hosted:
            name = hosted[id(owner)]
    return name


def _stop(nodes: dict[str, CellNode], executor) -> None:
    """Acknowledgements, then every node destroyed (each prints its PUBLISHED line) and one PUBLISHED
    line of all hosted nodes together (what a launcher reads from the process's log)."""
    total: dict[str, int] = {}
    for name, node in nodes.items():
        if rclpy.ok() and not node.wait_for_acknowledgements():
            node.get_logger().warning(f"stopping before every subscriber acknowledged the last messages "
                                      f"(waited {ACK_WAIT_S} s)")
        for topic, count in node.published_counts().items():
            total[topic] = total.get(topic, 0) + count
        executor.remove_node(node)
        node.destroy_node()
    print(PUBLISHED_PREFIX + json.dumps(total, sort_keys=True), flush=True)


def main(args=None) -> int:
    """Host the `nodes` until Ctrl-C, SIGTERM or external shutdown (exit 0); 2 for a bad start, 1 when
    a hosted node raised."""
    os.environ.setdefault(TRANSPORTS_VARIABLE, TRANSPORTS)
    stop = init_ros(args)
    executor = SingleThreadedExecutor()
    nodes: dict[str, CellNode] = {}
    name = "cell_container"
    try:
        container = ContainerNode()
        nodes[name] = container
        for name in container.p["nodes"]:
            nodes[name] = node_class(name)()
        for node in nodes.values():
            executor.add_node(node)
        name = "cell_container"
        spin = lane_spin(nodes, executor)
    except START_ERRORS as exc:
        rclpy.logging.get_logger(name).fatal(f"cannot start: {exc}")
        _stop(nodes, executor)
        rclpy.try_shutdown()
        return 2
    failure = ""
    try:
        while not stop and rclpy.ok():
            spin()
    except ExternalShutdownException:
        pass
    except Exception as exc:  # noqa: BLE001 - a hosted node failed: name it, stop the others, exit 1
        traceback.print_exc()
        failure = f"{FAILED_PREFIX}'{failed_node(exc, nodes)}' failed: {type(exc).__name__}: {exc}"
    finally:
        _stop(nodes, executor)
        rclpy.try_shutdown()
    if failure:  # the last line of the process's output
        print(failure, file=sys.stderr, flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
