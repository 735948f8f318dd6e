"""The object_recognizer node as a real process: detections and a DemonstrationEvent from rendered
camera images over the service, and bad images logged while the node keeps running."""
from __future__ import annotations

import re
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


def test_a_phase_stamped_in_the_future_is_refused_and_later_phases_still_give_the_event(launch_node, graph):
    from pbd_grasp_msgs.msg import DemonstrationEvent, DemoPhase, ObjectDetectionArray
    from sensor_msgs.msg import Image

    from pbd_grasp.ros.qos import EVENTS, LATCHED, STREAM
    from pbd_grasp.vision.scenes import SceneRenderer

    process = launch_node("object_recognizer", services=["/object_recognizer/recognize"])
    renderer = SceneRenderer()
    images = graph.node.create_publisher(Image, "/camera/image_raw", STREAM)
    phases = graph.node.create_publisher(DemoPhase, "/demo/phase", EVENTS)
    events = graph.collect(DemonstrationEvent, "/demo/event", EVENTS)
    detections = graph.collect(ObjectDetectionArray, "/objects/detections", LATCHED)
    graph.spin_until(lambda: images.get_subscription_count() and phases.get_subscription_count(), 20.0, "match")
    graph.spin_for(0.5)

    def phase(name, ahead_s=0.0):
        msg = DemoPhase(phase=name)
        msg.header.stamp.sec = graph.node.get_clock().now().seconds_nanoseconds()[0] + int(ahead_s)
        phases.publish(msg)
        graph.spin_for(0.3)

    def image(scene):
        msg = _image_msg(renderer.render(scene))
        msg.header.stamp = graph.node.get_clock().now().to_msg()
        images.publish(msg)

    phase(DemoPhase.BEFORE, ahead_s=10**6)  # a phase stamped 11 days ahead: its snapshot would never come
    image(SCENE)
    graph.spin_for(1.0)
    log = process.log_path.read_text()
    ahead = re.search(r"phase 'before' dropped: stamped ([0-9.]+) s in the future", log)
    assert not detections and ahead and float(ahead.group(1)) == pytest.approx(1e6, abs=2.0), log
    phase(DemoPhase.BEFORE)
    image(SCENE)
    graph.spin_until(lambda: detections, 15.0, "the 'before' detections")
    phase(DemoPhase.AFTER)
    image(MOVED)
    graph.spin_until(lambda: events, 15.0, "the demonstration event")
    assert events[0].object_name == "orange" and process.alive
