"""What a recorded demonstration shows, read back from its bag with `rosbags` (an independent reader).

`topic_counts(bag)`: messages per topic; `grasp_log(bag)`: the hand's joint angles and pad forces of
the last grasp episode as arrays; `write_outputs(bag, out)`: the Fig.-7-style plot and a counts JSON.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pbd_grasp.infra import safefile
from pbd_grasp.viz.plots import plot_grasp_log
from pbd_grasp.vocabulary import ACTUATED_JOINTS, S_PER_NS, stamp_ns


def open_bag(bag: Path):
    """A rosbags AnyReader on the bag folder (use as a context manager)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    # Types not in the stock store (pbd_grasp_msgs) come from the definitions stored in the bag.
    return AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY))


def topic_counts(bag: Path) -> dict[str, int]:
    """Messages per topic in the bag, counted by reading every message."""
    counts: dict[str, int] = {}
    with open_bag(bag) as reader:
        for connection, _, _ in reader.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    return counts


def grasp_log(bag: Path, namespace: str = "/") -> dict[str, np.ndarray]:
    """Arrays of the hand during the bag's grasp episodes.

    Returns time_s (N,) [s sim time], q_rad (N, 4) spread, f1, f2, f3 [rad], tactile_n (N, 3) [N],
    from /hand/joint_states and /hand/tactile paired by stamp; also status_time_s, grasp_force_n and
    force_setpoint_n (M,) from /controller/status (each under `namespace`: the cell's).
    """
    ns = "" if namespace == "/" else namespace
    js_topic, tactile_topic, status_topic = f"{ns}/hand/joint_states", f"{ns}/hand/tactile", f"{ns}/controller/status"
    joints: dict[int, np.ndarray] = {}
    pads: dict[int, np.ndarray] = {}
    status = []
    with open_bag(bag) as reader:
        wanted = [c for c in reader.connections
                  if c.topic in (js_topic, tactile_topic, status_topic)]
        for connection, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, connection.msgtype)
            stamp = stamp_ns(msg.header.stamp)
            if connection.topic == js_topic:
                index = [list(msg.name).index(n) for n in ACTUATED_JOINTS]
                joints[stamp] = np.asarray(msg.position)[index]
            elif connection.topic == tactile_topic:
                pads[stamp] = np.asarray(msg.normal_force, dtype=float)[:3]
            else:
                status.append((stamp, msg.grasp_force, msg.force_setpoint))
    stamps = sorted(set(joints) & set(pads))
    status.sort()
    return {
        "time_s": np.array(stamps, dtype=float) * S_PER_NS,
        "q_rad": np.array([joints[s] for s in stamps]).reshape(-1, 4),
        "tactile_n": np.array([pads[s] for s in stamps]).reshape(-1, 3),
        "status_time_s": np.array([s[0] for s in status], dtype=float) * S_PER_NS,
        "grasp_force_n": np.array([s[1] for s in status], dtype=float),
        "force_setpoint_n": np.array([s[2] for s in status], dtype=float),
    }


def plot_bag(bag: Path, path: Path, title: str, namespace: str = "/") -> Path | None:
    """The Fig.-7-style plot of the bag's grasp episodes (`grasp_log` of the cell in `namespace`; the
    closure force and its set-point when the bag has its controller/status) into `path`; None when the
    bag has no episode."""
    log = grasp_log(bag, namespace)
    t = log["time_s"]
    if not len(t):
        return None
    status = len(log["status_time_s"])
    force = np.interp(t, log["status_time_s"], log["grasp_force_n"]) if status else None
    setpoint = np.interp(t, log["status_time_s"], log["force_setpoint_n"]) if status else None
    return plot_grasp_log(path, t, log["q_rad"], log["tactile_n"], force, setpoint, title=title)


def write_outputs(bag: Path, out: Path, plan_id: str = "", title: str = "robot grasp",
                  namespace: str = "/") -> dict[str, str]:
    """Write out/grasp_log.png (Fig. 7 style, `title` + "(from the bag)") and out/topic_counts.json from
    the bag of a cell in `namespace`; returns their paths by name, with the final-grasp snapshot hand_sim
    wrote as out/<plan_id>.png when it exists."""
    out = Path(out)
    outputs = {}
    counts_path = out / "topic_counts.json"
    safefile.write(counts_path, json.dumps(topic_counts(bag), indent=1, sort_keys=True), root=out)
    outputs["topic_counts"] = str(counts_path)
    plot = plot_bag(bag, out / "grasp_log.png", f"{title} (from the bag)", namespace)
    if plot is not None:
        outputs["grasp_log"] = str(plot)
    snapshot = out / f"{plan_id}.png"
    if plan_id and snapshot.is_file():
        outputs["final_grasp"] = str(snapshot)
    return outputs
