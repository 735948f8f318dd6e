"""The object_recognizer node as a real process: detections and a DemonstrationEvent from rendered
camera images over the service, and bad images logged while the node keeps running."""
from __future__ import annotations

import time

import numpy as np
import pytest

from pbd_grasp.vocabulary import ObjectPlacement, TablePose

pytest.importorskip("pbd_grasp_msgs.msg")

SCENE = [ObjectPlacement("zip_disc_box", TablePose(0.18, 0.15, 0.3)),
         ObjectPlacement("orange", TablePose(-0.22, -0.14, 0.0))]
MOVED = [SCENE[0], ObjectPlacement("orange", TablePose(-0.05, 0.1, 0.0))]


def _image_msg(array: np.ndarray, encoding: str = "rgb8"):
    from sensor_msgs.msg import Image

    msg = Image(height=array.shape[0], width=array.shape[1], encoding=encoding, step=array.shape[1] * 3)
    msg.data = array.tobytes()
    return msg


def _spin_until(executor, predicate, timeout_s: float = 15.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not predicate():
        executor.spin_once(timeout_sec=0.05)
    return predicate()


def _call(executor, client, request, timeout_s: float = 20.0):
    future = client.call_async(request)
    executor.spin_until_future_complete(future, timeout_sec=timeout_s)
    assert future.done(), "service call timed out"
    return future.result()


def test_before_after_gives_the_moved_object_and_bad_images_are_survived(launch_node, rclpy_node):
    from pbd_grasp_msgs.msg import DemonstrationEvent
    from pbd_grasp_msgs.srv import RecognizeObjects
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Image

    from pbd_grasp.ros.qos import EVENTS, STREAM
    from pbd_grasp.vision.scenes import SceneRenderer

    process = launch_node("object_recognizer", services=["/object_recognizer/recognize"])
    renderer = SceneRenderer()
    images = rclpy_node.create_publisher(Image, "/camera/image_raw", STREAM)
    events = []
    rclpy_node.create_subscription(DemonstrationEvent, "/demo/event", events.append, EVENTS)
    client = rclpy_node.create_client(RecognizeObjects, "/object_recognizer/recognize")
    assert client.wait_for_service(timeout_sec=20.0)
    executor = SingleThreadedExecutor(context=rclpy_node.context)
    executor.add_node(rclpy_node)
    assert _spin_until(executor, lambda: images.get_subscription_count() > 0)

    answer = _call(executor, client, RecognizeObjects.Request(snapshot=""))
    assert not answer.success and "no camera image" in answer.message

    def publish_and_recognize(array, snapshot, encoding="rgb8"):
        images.publish(_image_msg(array, encoding))
        _spin_until(executor, lambda: False, timeout_s=0.5)  # the image arrives before the request
        return _call(executor, client, RecognizeObjects.Request(snapshot=snapshot))

    bad = publish_and_recognize(np.zeros((480, 640, 3), np.uint8), "", encoding="bgr8")
    assert not bad.success and "encoding 'bgr8'" in bad.message
    small = publish_and_recognize(np.zeros((240, 320, 3), np.uint8), "")
    assert not small.success and "expected (480, 640, 3)" in small.message
    assert process.alive

    before = publish_and_recognize(renderer.render(SCENE), "before")
    assert before.success
    assert {d.name for d in before.detections.detections} == {"zip_disc_box", "orange"}
    after = publish_and_recognize(renderer.render(MOVED), "after")
    assert after.success and "orange moved" in after.message
    _spin_until(executor, lambda: events)
    assert events and events[0].object_name == "orange"
    assert abs(events[0].to_pose.x + 0.05) < 0.02 and abs(events[0].to_pose.y - 0.1) < 0.02
    assert not events[0].phi_defined
    assert process.alive
