"""Base class of the cell's nodes: counts what every publisher sent and reports it at shutdown.

The counts let a test check that a recording lost nothing (bag counts == publishers' counts) and
let a user see what a node did. `CellNode.create_publisher` returns the usual publisher wrapped in
a counter (one integer increment per publish, nothing allocated). `destroy_node` prints one line
`PUBLISHED {"<topic>": n, ...}` to stdout, which the launcher captures in the node's log.
"""
from __future__ import annotations

import json
import re
import signal
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from pbd_grasp.lane import realtime
from pbd_grasp.parameters import ParameterError, check_params_file, schema_of
from pbd_grasp.ros import rcl
from pbd_grasp.ros.matching import wait_acked

PUBLISHED_PREFIX = "PUBLISHED "
# Longest wait at shutdown for subscribers to acknowledge the node's last messages, all publishers [s].
ACK_WAIT_S = 1.0
# Topics rclpy itself publishes on (parameter declarations, logging): not the cell's data.
INFRASTRUCTURE_TOPICS = ("/parameter_events", "/rosout")


class CountingPublisher:
    """A publisher that counts its messages; everything else is the wrapped rclpy Publisher."""

    __slots__ = ("_publisher", "count")

    def __init__(self, publisher):
        self._publisher = publisher
        self.count = 0

    def publish(self, msg) -> None:
        self._publisher.publish(msg)
        self.count += 1

    def __getattr__(self, name):
        return getattr(self._publisher, name)


class CellNode(Node):
    """rclpy Node whose publishers are counted (see module docstring)."""

    def __init__(self, *args, **kwargs):
        self._counted: list[CountingPublisher] = []
        super().__init__(*args, **kwargs)
        clock_log = RateLimitedLog(self.get_logger())
        rcl.guard_clock(self, lambda reason: clock_log.error(f"dropped: {reason}"))

    def create_publisher(self, *args, **kwargs) -> CountingPublisher:
        counted = CountingPublisher(super().create_publisher(*args, **kwargs))
        self._counted.append(counted)
        return counted

    def published_counts(self) -> dict[str, int]:
        """Messages sent per topic by this node so far (rosout and parameter events excluded)."""
        counts: dict[str, int] = {}
        for publisher in self._counted:
            if publisher.topic_name in INFRASTRUCTURE_TOPICS:
                continue
            counts[publisher.topic_name] = counts.get(publisher.topic_name, 0) + publisher.count
        return counts

    def wait_for_acknowledgements(self, timeout_s: float = ACK_WAIT_S) -> bool:
        """Wait (timeout_s in all) until every matched reliable subscriber has acknowledged what this
        node sent, so that the last messages of a stopping node still reach a recorder. Needs a live
        context: call it before rclpy shuts down. True when everything was acknowledged in time."""
        return not wait_acked([p for p in self._counted if p.count], timeout_s)

    def serve(self, srv_type, name: str, callback, field: str = "success"):
        """A service whose callback refuses a request by raising ValueError: the response then answers
        `field` = False and message = the reason, logged once at WARN ('<last part of name> refused')."""
        def answer(req, res):
            try:
                return callback(req, res)
            except ValueError as exc:
                setattr(res, field, False)
                res.message = str(exc)
                self.get_logger().warning(f"{name.rsplit('/', 1)[-1]} refused: {exc}")
                return res
        return self.create_service(srv_type, name, answer)

    def retimer(self, timer, rate_hz: float, callback):
        """Replace `timer` (or None) by one calling `callback` at rate_hz [Hz] (None when rate_hz is 0)."""
        if timer is not None:
            self.destroy_timer(timer)
        return self.create_timer(1.0 / rate_hz, callback) if rate_hz > 0 else None

    def destroy_node(self) -> None:
        print(PUBLISHED_PREFIX + json.dumps(self.published_counts(), sort_keys=True), flush=True)
        super().destroy_node()


def enable_realtime(node: Node, priority: int, lock: bool) -> None:
    """Real-time scheduling for a 1 kHz node (pbd_grasp.lane.realtime), once its middleware threads exist;
    says once what it got, or why it runs without."""
    if priority == 0:
        return
    problems = realtime.enable(priority, lock)
    if problems:
        node.get_logger().warning("running without real-time scheduling: " + "; ".join(problems))
    else:
        node.get_logger().info(f"real-time: SCHED_FIFO {priority} (middleware threads {priority + 1})"
                               + (", memory locked" if lock else ""))


def parse_published(log_text: str) -> dict[str, int]:
    """The counts of the last PUBLISHED line in a node's log ({} when there is none)."""
    lines = re.findall(rf"^{PUBLISHED_PREFIX}(\{{.*\}})$", log_text, flags=re.MULTILINE)
    return json.loads(lines[-1]) if lines else {}


# What a node's constructor raises for a bad parameter or a missing/invalid data file.
START_ERRORS = (ValueError, KeyError, OSError)
REPEAT_LOG_S = 1.0  # the same kind of error is logged at most once per this wall time [s]


class RateLimitedLog:
    """Log errors of a stream at most once per REPEAT_LOG_S per kind (the first 40 characters), so a
    flood of bad samples costs one line a second, not one per sample; `dropped` counts them all."""

    def __init__(self, logger, period_s: float = REPEAT_LOG_S) -> None:
        self._logger = logger
        self._period_s = period_s
        self._last: dict[str, float] = {}
        self.dropped = 0

    def error(self, text: str) -> None:
        self.dropped += 1
        now, kind = time.monotonic(), text[:40]
        if now - self._last.get(kind, -self._period_s) >= self._period_s:
            self._last[kind] = now
            self._logger.error(text)


class StopRequest:
    """SIGINT/SIGTERM/SIGHUP handler that only records the request, so a node can finish its work (a
    bag file, the acknowledgement of its last messages) while its rclpy context is still alive.

    Created by `init_ros`. ``count`` is the number of signals received: 1 = finish normally,
    2 = finish now (skip draining).
    """

    def __init__(self):
        self.count = 0
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, self._handle)

    def _handle(self, signum, frame) -> None:
        self.count += 1

    def __bool__(self) -> bool:
        return self.count > 0


def init_ros(args=None) -> StopRequest:
    """rclpy.init without rclpy's signal handlers (they shut the context down at once, before a
    node could finish) and a StopRequest that records SIGINT/SIGTERM/SIGHUP instead."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    return StopRequest()


def _check_params_files(name: str, argv: list[str]) -> None:
    """pbd_grasp.parameters.check_params_file for every `--params-file PATH` of the node's ROS arguments
    (nodes without a schema: the file's syntax and sections only)."""
    try:
        schema = schema_of(name)
    except ValueError:
        schema = None
    for i, arg in enumerate(argv[:-1]):
        if arg == "--params-file":
            check_params_file(argv[i + 1], name, schema)


def run_node(node_class: type[CellNode], name: str, args=None, make_spin=None) -> int:
    """Run one node until Ctrl-C, SIGTERM or external shutdown (all normal exits, code 0).

    A signal only ends the loop (rclpy's own handlers are off: they would shut the context down at
    once); the node then waits for its messages to be acknowledged, is destroyed, and rclpy shuts down.

    A constructor (or make_spin) failing with one of START_ERRORS is logged as fatal with its reason and gives
    exit code 2. The loop calls `spin()` until shutdown: by default `executor.spin_once(0.1 s)` of a
    SingleThreadedExecutor (EventsExecutor.spin of rclpy 7.1 ignores signals); `make_spin(node,
    executor) -> spin` gives a node its own loop body (the 1 kHz nodes' fast lane).
    """
    try:
        _check_params_files(name, sys.argv[1:] if args is None else list(args))
    except ParameterError as exc:  # before rclpy reads the file: it ignores what it does not know
        print(f"[FATAL] [{name}]: cannot start: {exc}", file=sys.stderr, flush=True)
        return 2
    stop = init_ros(args)
    node = None
    try:
        node = node_class()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spin = make_spin(node, executor) if make_spin else (lambda: executor.spin_once(timeout_sec=0.1))
    except START_ERRORS as exc:
        rclpy.logging.get_logger(name).fatal(f"cannot start: {exc}")
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        return 2
    try:
        while not stop and rclpy.ok():
            spin()
    except ExternalShutdownException:
        pass
    finally:
        if rclpy.ok() and not node.wait_for_acknowledgements():
            node.get_logger().warning(f"stopping before every subscriber acknowledged the last messages "
                                      f"(waited {ACK_WAIT_S} s)")
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
