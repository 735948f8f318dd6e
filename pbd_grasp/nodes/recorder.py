"""Node ``recorder``: record the graph's topics into a rosbag2 MCAP bag, like ``ros2 bag record``.

Every ``polling_interval_s`` the graph is scanned; each new topic that passes the topic filter
and has a publisher is subscribed with serialized (raw) messages and a QoS matching its publishers
(:func:`pbd_grasp.ros.discovery.matching_qos`). Messages are stamped with their receive time (log time)
and source time (publish time) [ns since epoch], and written in receive order: whenever messages
arrive, every subscription is emptied into a reorder buffer, and what was received before that pass
began (less :data:`REORDER_MARGIN_NS`) is written, oldest first, so log times never decrease in a
file (``mcap doctor``). A chunk is written at least every ``flush_s``, so a SIGKILL loses at most
that much. SIGINT/SIGTERM: the messages already on their way are drained, the bag is finished and
the per-topic counts are logged; a second signal skips the drain. A full disk ends the recording
with a finished bag of what fit and exit code 1. Parameters: ``config/recorder.yaml``.
"""
from __future__ import annotations

import functools
import heapq
import itertools
import time
from datetime import datetime

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pbd_grasp.bag import BagWriter, RecordingStopped, TopicFilter, TopicInfo
from pbd_grasp.parameters import ParameterError
from pbd_grasp.parameters.recorder import SCHEMA
from pbd_grasp.ros import rcl
from pbd_grasp.ros.cell_node import StopRequest, init_ros
from pbd_grasp.ros.discovery import matching_qos, message_class, offered_qos
from pbd_grasp.ros.parameters import declare

DRAIN_QUIET_S = 0.3  # after a stop request, keep receiving until no message came for this long [s]
DRAIN_MAX_S = 3.0  # ... but never longer than this [s]
MAX_BURST = 2000  # most messages taken from one subscription per pass (twice the default queue depth)
# A message is in its subscription's queue a moment after DDS stamped its receive time; what was
# received this long before a pass began is surely taken by it, so it can be written in order [ns].
REORDER_MARGIN_NS = 5_000_000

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
        self.reordered = 0  # messages received later than one already written (log time raised to it)
        self._pending: list[tuple] = []  # heap of (receive time [ns], n, topic, data, publish time [ns])
        self._order = itertools.count()
        self._last_ns = 0
        self._recorded: dict[str, object] = {}
        self._skipped: set[str] = set()
        self.get_logger().info(f"Recording to '{self.bag.path}'")
        self.discover()
        self.create_timer(p["polling_interval_s"], self.discover)
        self.create_timer(p["flush_s"], self.flush)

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
        self._hold(topic, data, info)
        self.take_all()

    def take_all(self) -> None:
        """Empty every subscription into the reorder buffer and write what is surely complete.

        One pass per wake-up: an executor pass per message costs more than the write itself, and
        falling behind at 1 kHz overflows the publishers' queues.
        """
        horizon = time.time_ns() - REORDER_MARGIN_NS
        for topic, sub in self._recorded.items():
            received = None
            for _ in range(MAX_BURST):
                taken = rcl.take(sub)
                if taken is None:
                    break
                received = self._hold(topic, *taken)
            else:  # more is queued: it was received after what was taken
                horizon = min(horizon, received)
        self._write_until(horizon)

    def _hold(self, topic: str, data: bytes, info: dict) -> int:
        now = time.time_ns()
        received = min(info.get("received_timestamp") or now, now)  # never in the future: it would wait
        heapq.heappush(self._pending, (received, next(self._order), topic, data,
                                       info.get("source_timestamp") or received))
        self.received += 1
        return received

    def _write_until(self, horizon_ns: float) -> None:
        """Write the buffered messages received up to horizon_ns [ns since epoch], oldest first."""
        pending = self._pending
        while pending and pending[0][0] <= horizon_ns:
            received, _, topic, data, published = heapq.heappop(pending)
            if received < self._last_ns:
                self.reordered += 1
                received = self._last_ns
            self._last_ns = received
            self.bag.write(topic, data, received, published)

    def flush(self) -> None:
        """Timer: take what arrived, write what is complete, and write the chunk in progress."""
        self.take_all()
        self.bag.flush()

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

    def finish(self) -> int:
        """Write what is buffered, close the bag and log what it holds, per topic; 1 if that failed."""
        code = 0
        try:
            if not self.bag.closed:
                self._write_until(float("inf"))
                self.bag.close()
        except RecordingStopped as exc:
            self.get_logger().error(f"cannot record: {exc}")
            code = 1
        if self.reordered:
            self.get_logger().warning(f"{self.reordered} messages came later than newer ones had been written; "
                                      "their log time is that of the message before them")
        counts = ", ".join(f"{topic}: {n}" for topic, n in sorted(self.bag.counts.items()))
        self.get_logger().info(
            f"Recorded {sum(self.bag.counts.values())} messages to '{self.bag.path}' ({counts})")
        return code


def main(args=None) -> int:
    """Run the recorder until SIGINT/SIGTERM; returns 0, 1 if it could not record (a full disk: the bag
    holds what fit), 2 for a bad parameter."""
    stop = init_ros(args)
    node = None
    code = 0
    try:
        node = Recorder()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        node.drain(executor, stop)
    except ParameterError as exc:
        rclpy.logging.get_logger("recorder").fatal(f"cannot start: {exc}")
        code = 2
    except (ValueError, OSError) as exc:  # RecordingStopped (disk full) is an OSError
        rclpy.logging.get_logger("recorder").error(f"cannot record: {exc}")
        code = 1
    finally:
        if node is not None:
            code = node.finish() or code
            node.destroy_node()
        rclpy.try_shutdown()
    return code
