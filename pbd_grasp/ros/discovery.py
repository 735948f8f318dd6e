"""The rclpy side of recording and playing: the QoS of discovered publishers and message classes by name.

The recorder and player nodes use it; the bag files themselves are plain :mod:`pbd_grasp.bag`.
"""
from __future__ import annotations

import importlib

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from pbd_grasp.bag.metadata import qos_profile


def offered_qos(profile: QoSProfile) -> dict:
    """A publisher's QoS (as the graph reports it) in the metadata.yaml v9 dict form."""
    return qos_profile(
        reliability=profile.reliability.name.lower(),
        durability=profile.durability.name.lower(),
        history=profile.history.name.lower(),
        depth=profile.depth,
        deadline_ns=profile.deadline.nanoseconds,
        lifespan_ns=profile.lifespan.nanoseconds,
        liveliness=profile.liveliness.name.lower(),
        liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
    )


def matching_qos(offered: list[dict], depth: int) -> QoSProfile:
    """The QoS that receives from (or replays like) every offering publisher, as rosbag2 adapts it.

    Reliable only if all publishers are reliable (a reliable reader does not match a best-effort
    writer); transient-local only if all are (then late joiners get the latest messages), otherwise
    volatile; keep-last ``depth`` [messages].
    """
    reliable = all(p.get("reliability") != "best_effort" for p in offered)
    latched = bool(offered) and all(p.get("durability") == "transient_local" for p in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def message_class(type_name: str) -> type:
    """The Python class of ``'pkg/msg/Type'``.

    Raises:
        ImportError: not installed here (names the type and the reason).
    """
    try:
        pkg, kind, name = type_name.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ImportError, AttributeError, ValueError) as exc:
        raise ImportError(f"cannot import message type {type_name!r}: {exc}") from None
