"""Waits that ask the middleware instead of sleeping: a publisher's readers matched, a sample acknowledged.

rclpy's `Publisher.get_subscription_count()` is the writer's count of matched readers (rmw's
count_matched_subscriptions), not the graph's. The reader matches the writer a moment later: what a
best-effort writer publishes in between is lost for it; a reliable writer keeps it (in its keep-last
history) and repairs it once the reader asks. So a reliable publisher confirms its readers hold a sample
with `wait_for_all_acked` (an acknowledgement comes only from a reader that has matched the writer), and
the first sample published after `wait_matched` is the one to confirm (`wait_acked`).
"""
from __future__ import annotations

import time
from collections.abc import Callable, Iterable

from rclpy.duration import Duration
from rclpy.qos import ReliabilityPolicy

from pbd_grasp.vocabulary import NS_PER_S

POLL_S = 0.02  # between two looks at the matched counts [s]


def wait_matched(publishers: Iterable, timeout_s: float, readers: int = 1, stop: Callable[[], bool] = lambda: False,
                 pause: Callable[[float], None] = time.sleep) -> list[str]:
    """Until the writer of every publisher has matched at least `readers` readers, at most timeout_s [s] or
    until stop() is true; `pause(seconds)` passes the time between looks (time.sleep, or an executor's
    spin_once when this process must serve callbacks meanwhile). Returns the topics still short of readers."""
    publishers = list(publishers)
    deadline = time.monotonic() + timeout_s
    while True:
        missing = [p.topic_name for p in publishers if p.get_subscription_count() < readers]
        left = deadline - time.monotonic()
        if not missing or left <= 0.0 or stop():
            return missing
        pause(min(POLL_S, left))


def reliable(publisher) -> bool:
    """Whether a publisher's readers acknowledge its samples (its QoS is reliable)."""
    return publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE


def wait_acked(publishers: Iterable, timeout_s: float) -> list[str]:
    """Until every matched reader of each reliable publisher has acknowledged all it published, all within
    one deadline of timeout_s [s] (best-effort publishers have nothing to ask and pass). Returns the topics
    not acknowledged in time."""
    deadline = time.monotonic() + timeout_s
    late = []
    for publisher in publishers:
        left_ns = int(max(deadline - time.monotonic(), 0.0) * NS_PER_S)
        if reliable(publisher) and not publisher.wait_for_all_acked(Duration(nanoseconds=left_ns)):
            late.append(publisher.topic_name)
    return late
