"""Node `foxglove_bridge`: every topic of the graph, live, over the Foxglove WebSocket protocol.

The Foxglove app (Open connection -> Foxglove WebSocket -> ws://localhost:8765) then shows the running
cell with config/foxglove_layout.json. The C++ foxglove_bridge of ROS is not installable from the PyPI
wheels; this node serves the same protocol with the Foxglove SDK for Python
(pbd_grasp.viz.foxglove_server): one channel per topic with its ros2msg schema, the CDR bytes as
received (raw subscriptions: nothing is decoded), log time = receive time. The graph is scanned every
discover_s; a ROS subscription exists only while some client subscribes to its channel. It never
slows the cell down: best-effort readers (a reliable writer never waits for or re-sends to the
bridge), except on topics whose every publisher is reliable transient-local (plans, detections,
episodes: the latest ones reach a viewer that joins late), messages taken from one rcl wait set
(pbd_grasp.ros.lockstep_io.FastLane, not the executor's per-message wait-set rebuild), and at most
max_rate_hz messages per topic forwarded. With a max rate the bridge does not wake per message: every
1/max_rate_hz it takes the newest message of each topic from depth-1 readers (DDS drops the older ones
without Python seeing them: taking every message of the four 1 kHz streams cost the bridge ~36 % of a
core, which the 1 kHz lane lost on a 2-core machine). The 1 kHz lane topics themselves are read
from their viewer mirrors (pbd_grasp.lane.lockstep.viewer_topic: every 33rd tick, published only while
the bridge subscribes) and served under their own names; from the topic itself only where nothing
publishes its mirror (a player replaying a bag). Parameters: config/foxglove_bridge.yaml.
"""
from __future__ import annotations

import re
import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from pbd_grasp.bag.definitions import DefinitionNotFound
from pbd_grasp.lane.lockstep import MIRRORED_TOPICS, VIEWER_PREFIX, viewer_topic
from pbd_grasp.parameters.foxglove_bridge import SCHEMA
from pbd_grasp.ros.cell_node import CellNode, run_node
from pbd_grasp.ros.discovery import message_class
from pbd_grasp.ros.lockstep_io import FastLane
from pbd_grasp.ros.parameters import declare
from pbd_grasp.viz.foxglove_server import FoxgloveServer

IDLE_WAIT_S = 0.05  # no subscription: the executor's wait [s]
LANE_WAIT_S = 0.01  # with subscriptions: the longest wait on them [s]


def bridge_qos(publishers, depth: int = 10) -> QoSProfile:
    """The reader for a topic's publishers (rclpy TopicEndpointInfo): reliable transient-local depth 1
    if every one is reliable transient-local (the latest message reaches a late viewer), else
    best-effort volatile of `depth` (the writers never wait for the bridge)."""
    latched = bool(publishers) and all(
        p.qos_profile.reliability == ReliabilityPolicy.RELIABLE
        and p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1 if latched else depth,
                      reliability=ReliabilityPolicy.RELIABLE if latched else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class FoxgloveBridgeNode(CellNode):
    """Thin wrapper: graph discovery and raw ROS subscriptions around one FoxgloveServer."""

    def __init__(self) -> None:
        super().__init__("foxglove_bridge")
        self.p = declare(self, SCHEMA)
        self._exclude = re.compile(self.p["exclude_regex"]) if self.p["exclude_regex"] else None
        self._wake = self.create_guard_condition(self._apply_subscriptions)
        self.server = FoxgloveServer(self.p["host"], self.p["port"], self.p["max_rate_hz"], self._wake.trigger)
        self.subscriptions_by_topic: dict[str, object] = {}
        self.sources: dict[str, str] = {}  # served topic -> the topic its subscription reads
        self.types: dict[str, str] = {}
        self.lane_changed = True
        self.discover()
        self.create_timer(self.p["discover_s"], self.discover)
        self.get_logger().info(f"Foxglove WebSocket server on ws://{self.p['host']}:{self.server.port}")

    def discover(self) -> None:
        """Advertise topics that appeared, withdraw those whose publishers are gone."""
        present = set()
        for name, types in self.get_topic_names_and_types():
            if name.startswith(VIEWER_PREFIX + "/") or self._exclude is not None and self._exclude.fullmatch(name):
                continue
            if not self.count_publishers(name):
                continue
            present.add(name)
            if name in self.types:
                continue
            try:
                message_class(types[0])
                self.server.advertise(name, types[0])
            except (ImportError, DefinitionNotFound, ValueError) as exc:
                self.get_logger().warning(f"not serving {name}: {exc}", once=True)
                continue
            self.types[name] = types[0]
        for name in set(self.types) - present:
            self._unsubscribe(name)
            self.server.unadvertise(name)
            del self.types[name]
        for topic in [t for t, source in self.sources.items() if source != self._source(t)]:
            self._unsubscribe(topic)  # a mirror came or went: read from the other one
            self._subscribe(topic)

    def _source(self, topic: str) -> str:
        """The topic that feeds `topic`: its viewer mirror if it has one with a publisher, else itself."""
        if topic in MIRRORED_TOPICS and self.count_publishers(viewer_topic(topic)):
            return viewer_topic(topic)
        return topic

    def _subscribe(self, topic: str) -> None:
        source = self._source(topic)
        self.subscriptions_by_topic[topic] = self.create_subscription(
            message_class(self.types[topic]), source, self._forwarder(topic),
            bridge_qos(self.get_publishers_info_by_topic(source), 1 if self.p["max_rate_hz"] else 10), raw=True)
        self.sources[topic] = source
        self.lane_changed = True

    def _apply_subscriptions(self) -> None:
        """Subscribe to ROS for topics a client now watches; drop those nobody watches."""
        for topic, wanted in self.server.changes():
            if wanted and topic in self.types and topic not in self.subscriptions_by_topic:
                self._subscribe(topic)
            elif not wanted:
                self._unsubscribe(topic)

    def _forwarder(self, topic: str):
        log = self.server.log

        def forward(data: bytes) -> None:
            log(topic, data, time.time_ns())

        return forward

    def _unsubscribe(self, topic: str) -> None:
        sub = self.subscriptions_by_topic.pop(topic, None)
        self.sources.pop(topic, None)
        if sub is not None:
            self.destroy_subscription(sub)
            self.lane_changed = True

    def destroy_node(self) -> None:
        self.server.stop()
        self.get_logger().info(f"forwarded {dict(sorted(self.server.forwarded.items()))}")
        super().destroy_node()


def _lane_spin(node: FoxgloveBridgeNode, executor):
    """With no subscription the executor waits; with some, a FastLane (no busy polling) takes their
    messages from one wait set and polls the executor (timers, subscription changes) every 10 ms:
    as they come without a max rate, else once every 1/max_rate_hz (the newest of each topic)."""
    lane = None
    period_s = 1.0 / node.p["max_rate_hz"] if node.p["max_rate_hz"] else 0.0
    next_take = time.monotonic()

    def spin() -> None:
        nonlocal lane, next_take
        if node.lane_changed:
            subs = list(node.subscriptions_by_topic.values())
            lane = FastLane(subs, executor, spin_s=0.0) if subs else None
            node.lane_changed = False
        if lane is None:
            executor.spin_once(timeout_sec=IDLE_WAIT_S)
        elif not period_s:
            lane.spin_once(LANE_WAIT_S)
        elif (left := next_take - time.monotonic()) > 0.0:
            time.sleep(min(left, IDLE_WAIT_S))
        else:
            next_take = max(next_take + period_s, time.monotonic())
            lane.spin_once(0.0)  # and the executor, every 10 ms at most

    return spin


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(FoxgloveBridgeNode, "foxglove_bridge", args, _lane_spin)


if __name__ == "__main__":
    main()
