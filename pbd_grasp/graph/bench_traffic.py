"""The publisher process of `pbd-grasp bench record`: N topics of small messages (sensor_msgs/JointState
with 7 joints, the cell's 1 kHz state) at a rate each, plus 640x480 rgb8 images at 30 Hz, paced to the
wall clock by catching up; waits for a subscriber on every topic, publishes for the given time, waits
for the reliable data to be acknowledged and prints one JSON object {topic: messages published}.

`python -m pbd_grasp.graph.bench_traffic TOPICS RATE_HZ IMAGE_HZ SECONDS`
"""
from __future__ import annotations

import json
import sys
import time

import numpy as np
import rclpy
from rclpy.duration import Duration
from sensor_msgs.msg import Image, JointState

from pbd_grasp.ros.qos import CAMERA, LOCKSTEP
from pbd_grasp.vocabulary import JOINT_NAMES, set_stamp


def main() -> int:
    n_topics, rate_hz, image_hz, seconds = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
    rclpy.init()
    node = rclpy.create_node("bench_traffic")
    small = [node.create_publisher(JointState, f"/bench/state_{i}", LOCKSTEP) for i in range(n_topics)]
    camera = node.create_publisher(Image, "/bench/image", CAMERA) if image_hz > 0 else None
    pubs = small + ([camera] if camera else [])
    deadline = time.monotonic() + 30.0
    while any(p.get_subscription_count() == 0 for p in pubs):
        if time.monotonic() > deadline:
            raise SystemExit("bench traffic: no subscriber after 30 s")
        time.sleep(0.02)
    time.sleep(0.5)
    state = JointState(name=list(JOINT_NAMES), position=[0.1] * 7)
    image = Image(height=480, width=640, encoding="rgb8", step=1920, data=np.zeros(480 * 1920, np.uint8).tobytes())
    sent = {p.topic_name: 0 for p in pubs}
    start = time.perf_counter()
    k = image_k = 0
    while (now := time.perf_counter() - start) < seconds:
        while k <= now * rate_hz:  # catch up: never skip a tick
            set_stamp(state.header.stamp, int((start + k / rate_hz) * 1e9))
            for pub in small:
                pub.publish(state)
            k += 1
        if camera is not None and image_k <= now * image_hz:
            camera.publish(image)
            image_k += 1
        time.sleep(0.0002)
    for pub in small:
        sent[pub.topic_name] = k
    if camera is not None:
        sent[camera.topic_name] = image_k
    for pub in pubs:
        pub.wait_for_all_acked(Duration(seconds=10))
    print(json.dumps({"sent": sent, "publish_wall_s": round(time.perf_counter() - start, 3)}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
