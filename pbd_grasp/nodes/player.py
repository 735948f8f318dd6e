"""Node ``player``: publish a bag's messages with their original timing, like ``ros2 bag play``.

The bag is validated completely before anything is published (a truncated or damaged bag is an
error naming the file and byte offset, exit code 1). Topics whose message type cannot be imported
here are skipped with a warning. Messages are published as serialized bytes with the QoS their
publishers offered (transient-local topics keep depth 1, so late joiners get the last message),
at ``log time / rate`` after the start (catching up when late, never skipping). Optional ``/clock``
(rosgraph_msgs/Clock) carries the bag time. Exit 0 when done (or on SIGINT/SIGTERM).
Parameters: ``config/player.yaml``.
"""
from __future__ import annotations

import time

import rclpy
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock

from pbd_grasp.bag import BagError, MetadataError, TopicFilter, open_checked
from pbd_grasp.parameters import ParameterError
from pbd_grasp.parameters.player import SCHEMA
from pbd_grasp.ros.cell_node import CellNode, StopRequest, init_ros
from pbd_grasp.ros.discovery import matching_qos, message_class
from pbd_grasp.ros.matching import wait_acked, wait_matched
from pbd_grasp.ros.parameters import declare
from pbd_grasp.vocabulary import NS_PER_S, set_stamp

MAX_SLEEP_S = 0.05  # longest single sleep while waiting, so that a stop request is seen quickly [s]
# A publisher sees its subscriber a moment before the subscriber has matched the publisher; a reliable
# publisher keeps what it publishes in between, so the first message on each topic is confirmed by its
# readers' acknowledgement (pbd_grasp.ros.matching) before the next is played, all topics within this [s]
# (a reader that never acknowledges, e.g. one of a process that died, delays the start at most this much).
CONFIRM_S = 2.0
ACK_TIMEOUT_S = 10.0  # at the end, wait at most this for subscribers to acknowledge [s]: longer than
# Fast DDS's 3-s heartbeat period, so that a reader that matched late still gets everything resent

class Player(CellNode):
    """Opens and validates a bag, creates a publisher per playable topic; :meth:`play` plays it."""

    def __init__(self, **kwargs):
        super().__init__("player", **kwargs)
        p = declare(self, SCHEMA)
        if not p["bag"]:
            raise ValueError("no bag given (parameter 'bag')")
        self.params = p
        self.reader = open_checked(p["bag"])
        wanted = TopicFilter.create(p["topics"], p["include_regex"], p["exclude_regex"])
        self.publishers_by_topic = {}
        self._unconfirmed: set[str] = set()  # topics whose first message waits for its readers' acknowledgement
        self._confirm_by = 0.0  # ... until this time.monotonic() [s]
        for topic in self.reader.metadata.topics:
            if not wanted(topic.name):
                continue
            if p["clock_hz"] > 0 and topic.name == "/clock":
                self.get_logger().warning("not playing the bag's /clock: clock_hz publishes /clock")
                continue
            try:
                msg_class = message_class(topic.type)
            except ImportError as exc:
                self.get_logger().warning(f"skipping {topic.name}: {exc}")
                continue
            qos = matching_qos(topic.offered_qos_profiles, p["queue_depth"])
            if qos.durability.name == "TRANSIENT_LOCAL":
                qos.depth = 1
            self.publishers_by_topic[topic.name] = self.create_publisher(msg_class, topic.name, qos)
        self.clock_pub = self.create_publisher(Clock, "/clock", 10) if p["clock_hz"] > 0 else None

    def _wait_for_subscribers(self, stop: StopRequest) -> None:
        """Until every played topic's publisher has matched a reader (wait_for_subscribers_s at most);
        the first message of each topic that has is then confirmed (self._unconfirmed)."""
        if self.params["wait_for_subscribers_s"] <= 0:
            return
        missing = wait_matched(self.publishers_by_topic.values(), self.params["wait_for_subscribers_s"],
                               stop=lambda: bool(stop))
        self._unconfirmed = set(self.publishers_by_topic) - set(missing)
        self._confirm_by = time.monotonic() + CONFIRM_S
        if missing and not stop:
            self.get_logger().warning(f"playing although these topics have no subscriber: {missing}")

    def play(self, stop: StopRequest) -> None:
        """Play once (or until stopped with ``loop``); returns when done or stopped."""
        deadline = time.monotonic() + self.params["delay_s"]
        while not stop and time.monotonic() < deadline:
            time.sleep(min(MAX_SLEEP_S, max(0.0, deadline - time.monotonic())))
        self._wait_for_subscribers(stop)
        start_ns = self.reader.metadata.starting_time_ns + int(self.params["start_offset_s"] * NS_PER_S)
        self.get_logger().info(f"Playing {self.reader.path} ({len(self.publishers_by_topic)} topics, "
                               f"rate {self.params['rate']})")
        while not stop:
            self._play_once(start_ns, stop)
            if not self.params["loop"]:
                break
        for pub in self.publishers_by_topic.values():
            pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        played = {t: n for t, n in self.published_counts().items() if t in self.publishers_by_topic}
        counts = ", ".join(f"{t}: {n}" for t, n in sorted(played.items()))
        self.get_logger().info(f"Played {sum(played.values())} messages ({counts})")

    def _play_once(self, start_ns: int, stop: StopRequest) -> None:
        rate = self.params["rate"]
        wall0 = time.monotonic_ns()
        clock_period_ns = int(NS_PER_S / self.params["clock_hz"]) if self.clock_pub else 0
        next_clock = wall0
        for msg in self.reader.messages(set(self.publishers_by_topic), start_ns):
            due = wall0 + int((msg.log_time_ns - start_ns) / rate)
            while not stop:
                now = time.monotonic_ns()
                if self.clock_pub and now >= next_clock:
                    self._publish_clock(start_ns + int((now - wall0) * rate))
                    next_clock += clock_period_ns
                if now >= due:
                    break
                wake = min(due, next_clock) if self.clock_pub else due
                time.sleep(min(MAX_SLEEP_S, max(0, wake - now) / NS_PER_S))
            if stop:
                return
            publisher = self.publishers_by_topic[msg.topic]
            publisher.publish(msg.data)
            if msg.topic in self._unconfirmed:
                self._unconfirmed.discard(msg.topic)
                wait_acked([publisher], max(self._confirm_by - time.monotonic(), 0.0))

    def _publish_clock(self, bag_time_ns: int) -> None:
        msg = Clock()
        set_stamp(msg.clock, bag_time_ns)
        self.clock_pub.publish(msg)


def main(args=None) -> int:
    """Play the bag of parameter ``bag``; returns 0 when played (or stopped), 1 on a bad bag, 2 for a
    bad parameter."""
    stop = init_ros(args)
    node = None
    try:
        node = Player()
        node.play(stop)
        return 0
    except ParameterError as exc:
        rclpy.logging.get_logger("player").fatal(f"cannot start: {exc}")
        return 2
    except (BagError, MetadataError, ValueError, OSError) as exc:
        rclpy.logging.get_logger("player").error(f"cannot play: {exc}")
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
