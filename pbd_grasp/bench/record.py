"""Recorder throughput: how many messages per second `recorder` writes without losing one.

A publisher process (pbd_grasp.graph.bench_traffic) sends N topics of small messages (JointState, the
cell's 1 kHz state) at --rate-hz each plus 640x480 rgb8 images at 30 Hz, with the cell's QoS; a
`recorder` process records them; after each step the bag is read back (the mcap library's summary,
an independent reader) and its counts are compared with what was published. N rises step by step
(--topics) until messages are lost. Reported per step: offered and recorded messages/s, offered MB/s
(serialized bytes; the images are random, so the bag's zstd cannot shrink them) and the bag's, drops,
the recorder's CPU share (its user + system time over the step's wall time) and the load average.
Goal: >= 20,000 small messages/s and 30 Hz VGA images at the same time, with 0 drops.
"""
from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import procfs

GOAL_MSG_PER_S = 20_000
IMAGES_AT_RATE = 0.95  # share of --image-hz x --seconds images a step must have sent


def add_arguments(parser) -> None:
    parser.add_argument("--topics", type=_args.count(1, 200), nargs="+", default=[5, 10, 20, 30, 40, 60, 80, 120],
                        help="numbers of small-message topics, one step each (rising)")
    parser.add_argument("--rate-hz", type=_args.number(1.0, 10_000.0), default=1000.0, help="rate of each [Hz]")
    parser.add_argument("--image-hz", type=_args.number(0.0, 100.0), default=30.0, help="VGA images [Hz] (0 = none)")
    parser.add_argument("--seconds", type=_args.number(1.0, 600.0), default=5.0, help="length of each step [s]")
    parser.add_argument("--domain-id", type=_args.domain_id, help="ROS_DOMAIN_ID (default: a private random one)")


def _bag_counts(bag: Path) -> dict[str, int]:
    from mcap.reader import make_reader

    counts: dict[str, int] = {}
    for path in sorted(bag.glob("*.mcap")):
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        for channel_id, n in summary.statistics.channel_message_counts.items():
            topic = summary.channels[channel_id].topic
            counts[topic] = counts.get(topic, 0) + n
    return counts


def _step(launcher, client, folder: Path, n_topics: int, args) -> dict:
    bag = folder / f"bag_{n_topics}"
    recorder = launcher.start("recorder", {"output": str(bag), "include_regex": "/bench/.*"},
                              name=f"recorder_{n_topics}")
    client.spin_for(1.0)
    traffic = launcher.run(f"traffic_{n_topics}", [sys.executable, "-m", "pbd_grasp.graph.bench_traffic", str(n_topics),
                                                   str(args.rate_hz), str(args.image_hz), str(args.seconds)])
    cpu0, t0 = procfs.cpu_s(recorder.popen.pid), time.monotonic()
    traffic.popen.wait(args.seconds + 120.0)
    wall = time.monotonic() - t0
    cpu = procfs.cpu_s(recorder.popen.pid) - cpu0
    launcher.stop(recorder, timeout_s=30.0)
    report = json.loads(traffic.tail(1))
    sent = report["sent"]
    got = _bag_counts(bag)
    offered = sum(v for t, v in sent.items() if t != "/bench/image")
    recorded = sum(got.get(t, 0) for t in sent if t != "/bench/image")
    size_mb = sum(f.stat().st_size for f in bag.glob("*.mcap")) / 1e6
    for process in (recorder, traffic):
        launcher.processes.remove(process)
    return {"topics": n_topics, "nominal_msg_per_s": round(n_topics * args.rate_hz),
            "offered_msg_per_s": round(offered / args.seconds),
            "recorded_msg_per_s": round(recorded / args.seconds),
            "images_sent": sent.get("/bench/image", 0), "images_recorded": got.get("/bench/image", 0),
            "drops": sum(max(v - got.get(t, 0), 0) for t, v in sent.items()),
            "offered_mb_per_s": round(sum(report["bytes"].values()) / 1e6 / args.seconds, 2),
            "bag_mb_per_s": round(size_mb / args.seconds, 2),
            "recorder_cpu_share": round(cpu / wall, 3), "load_avg_1min": round(os.getloadavg()[0], 2)}


def run(args) -> dict:
    from pbd_grasp.graph.client import private_client
    from pbd_grasp.graph.processes import Launcher

    result: dict = {"rate_hz": args.rate_hz, "image_hz": args.image_hz,
                    "seconds": args.seconds, "steps": []}
    with tempfile.TemporaryDirectory(prefix="bench_record_") as tmp, Launcher(Path(tmp) / "logs") as launcher:
        client, launcher.env = private_client("bench_record", launcher, ("recorder", "bench_traffic"), args.domain_id)
        with client:
            _steps(launcher, client, Path(tmp), args, result)
    # A step counts when nothing was lost and the images went out at their rate (a publisher busy with
    # the small messages sends fewer: then the step no longer carries the goal's image stream).
    images_due = int(args.image_hz * args.seconds * IMAGES_AT_RATE)
    clean = [s for s in result["steps"] if not s["drops"] and s["images_recorded"] == s["images_sent"] >= images_due]
    result["sustained_msg_per_s"] = max((s["recorded_msg_per_s"] for s in clean), default=0)
    result["first_drop_at_msg_per_s"] = next((s["offered_msg_per_s"] for s in result["steps"] if s["drops"]), None)
    # nominal: topics x rate, what the step sends by design (its count runs a few ticks short of
    # rate x seconds, the loop's last catch-up included or not)
    result["sustained_msg_per_s_goal"] = GOAL_MSG_PER_S
    result["sustained_msg_per_s_met"] = any(s["nominal_msg_per_s"] >= GOAL_MSG_PER_S for s in clean)
    return result


def _steps(launcher, client, folder: Path, args, result: dict) -> None:
    """The rising steps, until one loses messages."""
    for n_topics in sorted(args.topics):
        step = _step(launcher, client, folder, n_topics, args)
        result["steps"].append(step)
        if not args.json:
            print(json.dumps(step), file=sys.stderr, flush=True)
        if step["drops"]:
            break
