"""The private rclpy internals the cell relies on, behind one checked door.

rclpy's executors rebuild a wait set of every entity of a node and run one callback per call (in
Python); the 1 kHz lane and the recorder's bursts instead wait on a fixed few subscriptions with one
reusable rcl wait set and take queued messages themselves. That uses rclpy's C extension directly
(`rclpy.impl.implementation_singleton.rclpy_implementation.WaitSet` and the subscription handle's
`take_message`), which is not public API. Parameter declaration reads the value a parameter file or
`-p` gives before declaring it (`Node._parameter_overrides`), so that a wrong value is refused with
the schema's message rather than rclpy's. This module is the only place that touches them: it checks
the rclpy version they were written for (ROS 2 Jazzy, rclpy 7.1.x) and fails with a clear message on
another one instead of misbehaving.
"""
from __future__ import annotations

import re
from pathlib import Path

from pbd_grasp.vocabulary import NS_PER_S

# rclpy versions whose internals were checked (rclpy's package.xml version, ROS 2 Jazzy).
SUPPORTED = re.compile(r"7\.1\.\d+$")


def rclpy_version() -> str:
    """The installed rclpy's version, from its package.xml in the ament index ('' if not found)."""
    try:
        from ament_index_python.packages import get_package_share_directory

        text = (Path(get_package_share_directory("rclpy")) / "package.xml").read_text()
    except (ImportError, LookupError, OSError):
        return ""
    match = re.search(r"<version>([^<]+)</version>", text)
    return match.group(1).strip() if match else ""


def _implementation():
    version = rclpy_version()
    if not SUPPORTED.match(version):
        raise RuntimeError(
            f"pbd_grasp's fast lane uses rclpy internals checked for rclpy 7.1.x (ROS 2 Jazzy); this is "
            f"rclpy {version or '(unknown version)'}: see pbd_grasp/ros/rcl.py")
    from rclpy.impl.implementation_singleton import rclpy_implementation

    return rclpy_implementation


_rclpy = _implementation()


def wait_set(n_subscriptions: int, context):
    """A reusable rcl wait set for `n_subscriptions` subscriptions of `context` (an rclpy Context)."""
    return _rclpy.WaitSet(n_subscriptions, 0, 0, 0, 0, 0, context.handle)


def wait(ws, context, subscriptions, timeout_s: float) -> None:
    """Block up to timeout_s [s] until one of `subscriptions` (rclpy Subscriptions) has a message."""
    with context.handle:
        ws.clear_entities()
        for sub in subscriptions:
            ws.add_subscription(sub.handle)
        ws.wait(int(timeout_s * NS_PER_S))


def take(subscription):
    """The next queued message of an rclpy Subscription as (message, info), or None when none is
    queued; raw subscriptions give the serialized bytes."""
    handle = subscription.handle
    with handle:
        return handle.take_message(subscription.msg_type, subscription.raw)


def parameter_override(node, name: str):
    """The value a parameter file or `-p name:=value` gives parameter `name` of `node` (None if none)."""
    override = node._parameter_overrides.get(name)
    return None if override is None else override.value


def guard_clock(node, dropped) -> None:
    """Drop /clock samples that are no time (a negative `sec`, or `nanosec` >= 1e9) before rclpy's
    TimeSource reads them: its callback raised ValueError in the executor and a node with use_sim_time
    died of one sample. `dropped(reason)` is called for each. Both the subscription made at start
    (use_sim_time given) and one made later (set at run time) get the guard (`Node._time_source`,
    `TimeSource.clock_callback`, `_clock_sub`: rclpy 7.1's internals)."""
    source = node._time_source
    original = source.clock_callback

    def guarded(msg) -> None:
        stamp = msg.clock
        if stamp.sec < 0 or not 0 <= stamp.nanosec < NS_PER_S:
            dropped(f"/clock sample {stamp.sec} s {stamp.nanosec} ns is no time (negative or malformed)")
            return
        original(msg)

    source.clock_callback = guarded
    if source._clock_sub is not None:
        source._clock_sub.callback = guarded
