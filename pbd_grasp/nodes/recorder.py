"""Node ``recorder``: record the graph's topics into a rosbag2 MCAP bag, like ``ros2 bag record``.

Every ``polling_interval_s`` the graph is scanned; each new topic that passes the topic filter
and has a publisher is subscribed with serialized (raw) messages and a QoS matching its publishers
(:func:`pbd_grasp.ros.discovery.matching_qos`). Messages are stamped with their receive time (log time)
and source time (publish time) [ns since epoch]. SIGINT/SIGTERM: the messages already on their way
are drained, the bag is finished and the per-topic counts are logged; a second signal skips the
drain. Parameters: ``config/recorder.yaml``.
"""
from __future__ import annotations

import functools
import time
from datetime import datetime

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pbd_grasp.bag import BagWriter, TopicFilter, TopicInfo
from pbd_grasp.nodes.cell_node import StopRequest, init_ros
from pbd_grasp.parameters.recorder import SCHEMA
from pbd_grasp.ros import rcl
from pbd_grasp.ros.discovery import matching_qos, message_class, offered_qos
from pbd_grasp.ros.parameters import declare

DRAIN_QUIET_S = 0.3  # after a stop request, keep receiving until no message came for this long [s]
DRAIN_MAX_S = 3.0  # ... but never longer than this [s]
MAX_BURST = 1000  # most messages taken from one subscription per callback, then others get a turn

class Recorder(Node):
    """Subscribes to every matching topic and writes each message to a :class:`BagWriter`."""

    def __init__(self, **kwargs):
        super().__init__("recorder", start_parameter_services=False, **kwargs)
        p = declare(self, SCHEMA)
        self._filter = TopicFilter.create(p["topics"], p["include_regex"], p["exclude_regex"])
        self._depth = int(p["queue_depth"])
        output = p["output"] or datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
        self.bag = BagWriter(output, max_bag_size=p["max_bag_size"], chunk_size=p["chunk_size"],
                             compression=p["compression"])
        self.received = 0
        self._recorded: dict[str, object] = {}
        self._skipped: set[str] = set()
        self.get_logger().info(f"Recording to '{self.bag.path}'")
        self.discover()
        self.create_timer(p["polling_interval_s"], self.discover)
        self.create_timer(p["flush_s"], self.bag.flush)

    def discover(self) -> None:
        """Subscribe to topics that appeared since the last scan."""
        for name, types in self.get_topic_names_and_types():
            if name in self._recorded or name in self._skipped or not self._filter(name):
                continue
            publishers = self.get_publishers_info_by_topic(name)
            if not publishers:
                continue
            if len(types) > 1:
                self.get_logger().warning(f"{name} has several types {types}; recording {types[0]}")
            try:
                msg_class = message_class(types[0])
            except ImportError as exc:
                self._skipped.add(name)
                self.get_logger().warning(f"not recording {name}: {exc}")
                continue
            offered = [offered_qos(pub.qos_profile) for pub in publishers]
            digest = str(publishers[0].topic_type_hash)
            for warning in self.bag.add_topic(
                    TopicInfo(name, types[0], offered, "" if digest == "INVALID" else digest)):
                self.get_logger().warning(warning)
            self._recorded[name] = self.create_subscription(
                msg_class, name, functools.partial(self._on_message, name),
                matching_qos(offered, self._depth), raw=True)
            self.get_logger().info(f"Subscribed to topic '{name}'")

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        self._write(topic, data, info)
        # Take what else has arrived on this topic right away: one executor pass per message costs
        # more than the write itself, and falling behind at 1 kHz overflows the publishers' queues.
        sub = self._recorded[topic]
        for _ in range(MAX_BURST):
            taken = rcl.take(sub)
            if taken is None:
                break
            self._write(topic, *taken)

    def _write(self, topic: str, data: bytes, info: dict) -> None:
        received = info.get("received_timestamp") or time.time_ns()
        self.bag.write(topic, data, received, info.get("source_timestamp") or received)
        self.received += 1

    def drain(self, executor: SingleThreadedExecutor, stop: StopRequest) -> None:
        """Keep taking messages until none arrived for :data:`DRAIN_QUIET_S` (or a 2nd signal)."""
        start = last_change = time.monotonic()
        seen = self.received
        while stop.count < 2 and rclpy.ok() and time.monotonic() - start < DRAIN_MAX_S:
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if self.received != seen:
                seen, last_change = self.received, now
            elif now - last_change > DRAIN_QUIET_S:
                return

    def finish(self) -> None:
        """Close the bag and log what it holds, per topic."""
        self.bag.close()
        counts = ", ".join(f"{topic}: {n}" for topic, n in sorted(self.bag.counts.items()))
        self.get_logger().info(
            f"Recorded {sum(self.bag.counts.values())} messages to '{self.bag.path}' ({counts})")


def main(args=None) -> int:
    """Run the recorder until SIGINT/SIGTERM; returns 0, or 1 if it could not record."""
    stop = init_ros(args)
    node = None
    try:
        node = Recorder()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        node.drain(executor, stop)
        return 0
    except (ValueError, OSError) as exc:
        rclpy.logging.get_logger("recorder").error(f"cannot record: {exc}")
        return 1
    finally:
        if node is not None:
            node.finish()
            node.destroy_node()
        rclpy.try_shutdown()
