"""The publisher process of `pbd-grasp bench record`: N topics of small messages (sensor_msgs/JointState
with 7 joints, the cell's 1 kHz state) at a rate each, plus 640x480 rgb8 images at 30 Hz, paced to the
wall clock by catching up; waits for a subscriber on every topic, publishes for the given time, waits
for the reliable data to be acknowledged and prints one JSON object: {"sent": {topic: messages
published}, "bytes": {topic: serialized bytes published}, "publish_wall_s": ...}.
Each image is fresh random bytes: the recorder's zstd cannot shrink it (a constant image shrank
~1,000x and measured no image traffic at all), so the bag takes the whole 27.6 MB/s, the worst case.
Messages go out as serialized bytes (pbd_grasp.infra.cdr templates, as the 1 kHz lane sends them; the image's
data swapped in behind its serialized header): converting rclpy messages made this process, not
the recorder, the limit (fewer images and small messages sent than asked from 20 topics on).

`python -m pbd_grasp.graph.bench_traffic TOPICS RATE_HZ IMAGE_HZ SECONDS`
"""
from __future__ import annotations

import json
import sys
import time

import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image, JointState

from pbd_grasp.infra import cdr
from pbd_grasp.ros.matching import wait_acked, wait_matched
from pbd_grasp.ros.qos import CAMERA, LOCKSTEP
from pbd_grasp.vocabulary import JOINT_NAMES, NS_PER_S

IMAGE_BYTES = 480 * 1920  # 640 x 480 rgb8
MATCH_S = 30.0  # the recorder up and matched [s]


def main() -> int:
    n_topics, rate_hz, image_hz, seconds = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
    rclpy.init()
    node = rclpy.create_node("bench_traffic")
    small = [node.create_publisher(JointState, f"/bench/state_{i}", LOCKSTEP) for i in range(n_topics)]
    camera = node.create_publisher(Image, "/bench/image", CAMERA) if image_hz > 0 else None
    pubs = small + ([camera] if camera else [])
    if wait_matched(pubs, MATCH_S):
        raise SystemExit(f"bench traffic: no subscriber after {MATCH_S:g} s")
    state = cdr.joint_state(JOINT_NAMES)
    positions = [0.1] * len(JOINT_NAMES)
    image = serialize_message(Image(height=480, width=640, encoding="rgb8", step=1920, data=bytes(IMAGE_BYTES)))
    image_header = image[:-IMAGE_BYTES]  # data, a uint8 sequence, is the message's last field
    rng = np.random.default_rng(0)
    sent = {p.topic_name: 0 for p in pubs}
    start = time.perf_counter()
    k = image_k = 0
    unconfirmed = True
    while (now := time.perf_counter() - start) < seconds:
        while k <= now * rate_hz:  # catch up: never skip a tick
            data = state.pack(divmod(int((start + k / rate_hz) * NS_PER_S), NS_PER_S), positions)
            for pub in small:
                pub.publish(data)
            k += 1
        if camera is not None and image_k <= now * image_hz:
            camera.publish(image_header + rng.bytes(IMAGE_BYTES))
            image_k += 1
        if unconfirmed:  # the first messages: held by the recorder (which has matched every writer by then)
            wait_acked(pubs, MATCH_S)
            unconfirmed = False
        time.sleep(0.0002)
    for pub in small:
        sent[pub.topic_name] = k
    if camera is not None:
        sent[camera.topic_name] = image_k
    for pub in pubs:
        pub.wait_for_all_acked(Duration(seconds=10))
    sizes = {p.topic_name: len(state.pack((0, 0), positions)) for p in small}
    if camera is not None:
        sizes[camera.topic_name] = len(image)
    sent_bytes = {topic: n * sizes[topic] for topic, n in sent.items()}
    print(json.dumps({"sent": sent, "bytes": sent_bytes, "publish_wall_s": round(time.perf_counter() - start, 3)}),
          flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
