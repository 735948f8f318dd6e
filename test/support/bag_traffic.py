"""A separate process for the recorder tests: publishes known traffic and prints what it sent.

Topics: /hand/joint_states (JointState, `--rate-hz`, the cell's LOCKSTEP QoS, position[0] = index),
/camera/image_raw (640x480 rgb8 Image at 30 Hz, the cell's CAMERA QoS, data[0] = index % 256),
/grasp/plan (pbd_grasp_msgs/GraspPlan, transient-local depth 1, one per second, plan_id = index),
/test/best_effort (std_msgs/Float64, best-effort, 100 Hz), /test/excluded (std_msgs/Float64, 10 Hz);
`--topics` publishes only some of them, and only when named: /test/noise (std_msgs/UInt8MultiArray of
100 kB of random bytes that no compression shrinks, 30 Hz: fills a disk).
On stdout `START <epoch s>` when publishing begins.
It waits until every topic's writer (but /test/excluded's) has matched `--subscribers` readers, publishes
for `--duration-s` (paced to the wall clock by catching up; the first messages confirmed acknowledged),
waits until reliable data is acknowledged, then prints
one JSON object {topic: messages published} and exits.
"""
import argparse
import json
import time

import numpy as np
import rclpy
from pbd_grasp_msgs.msg import GraspPlan
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Float64, UInt8MultiArray

from pbd_grasp.ros.matching import wait_acked, wait_matched
from pbd_grasp.ros.qos import CAMERA, LOCKSTEP

MATCH_S = 30.0  # the subscribers up and matched [s]

RELIABLE = ReliabilityPolicy.RELIABLE


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--duration-s", type=float, default=2.0)
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    parser.add_argument("--subscribers", type=int, default=1)
    parser.add_argument("--topics", nargs="+", help="publish only these (default: all)")
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("bag_traffic")
    topics = {  # topic: (publisher, period [s], make(index) -> message)
        "/hand/joint_states": (node.create_publisher(JointState, "/hand/joint_states", LOCKSTEP),
                               1.0 / args.rate_hz, joint_state),
        "/camera/image_raw": (node.create_publisher(Image, "/camera/image_raw", CAMERA),
                              1.0 / 30, image),
        "/grasp/plan": (node.create_publisher(GraspPlan, "/grasp/plan", QoSProfile(
            depth=1, reliability=RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)), 1.0, plan),
        "/test/best_effort": (node.create_publisher(Float64, "/test/best_effort", QoSProfile(
            depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)), 0.01, lambda i: Float64(data=float(i))),
        "/test/excluded": (node.create_publisher(Float64, "/test/excluded", 10), 0.1, lambda i: Float64(data=float(i))),
        "/test/noise": (node.create_publisher(UInt8MultiArray, "/test/noise", 10), 1.0 / 30, noise),
    }
    topics = {t: v for t, v in topics.items() if (t in args.topics if args.topics else t != "/test/noise")}
    if wait_matched([pub for topic, (pub, _, _) in topics.items() if topic != "/test/excluded"], MATCH_S,
                    args.subscribers):
        raise SystemExit(f"bag_traffic: fewer than {args.subscribers} subscribers after {MATCH_S:g} s")
    sent = {topic: 0 for topic in topics}
    unconfirmed = True
    print(f"START {time.time()}", flush=True)
    start = time.monotonic()
    while (now := time.monotonic() - start) < args.duration_s:
        for topic, (pub, period, make) in topics.items():
            while sent[topic] * period <= now:  # catch up after stalls
                pub.publish(make(sent[topic]))
                sent[topic] += 1
        if unconfirmed:  # the first messages: held by every reader (which has matched the writer by then)
            wait_acked([pub for pub, _, _ in topics.values()], MATCH_S)
            unconfirmed = False
        time.sleep(0.0005)
    for pub, _, _ in topics.values():
        pub.wait_for_all_acked(Duration(seconds=5))
    print(json.dumps(sent), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def joint_state(i):
    msg = JointState(name=["spread", "f1", "f2", "f3"], position=[float(i), 0.1, 0.2, 0.3])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i, 1000)[0], divmod(i, 1000)[1] * 1_000_000
    return msg


_PIXELS = np.tile(np.arange(640 * 3, dtype=np.uint8), 480)


def image(i):
    data = _PIXELS.copy()
    data[0] = i % 256
    return Image(height=480, width=640, encoding="rgb8", step=640 * 3, data=data.tobytes())


_RANDOM = np.random.default_rng(0)


def noise(i):
    return UInt8MultiArray(data=_RANDOM.integers(0, 256, 100_000, dtype=np.uint8).tobytes())


def plan(i):
    return GraspPlan(plan_id=str(i), object_name="mug", barrett_grasp="wrap")


if __name__ == "__main__":
    main()
