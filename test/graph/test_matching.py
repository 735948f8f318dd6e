"""pbd_grasp.ros.matching against a real reader in another process (the player's and the traffic generators'
waits): no reader -> the topic is named after the timeout; a reader -> matched, and the first message
is acknowledged, i.e. the reader holds it."""
import time

from rosbags.highlevel import AnyReader
from std_msgs.msg import Float64

from pbd_grasp.ros.matching import wait_acked, wait_matched
from pbd_grasp.ros.qos import EVENTS, best_effort


def test_no_reader_is_named_after_the_timeout(rclpy_node):
    publisher = rclpy_node.create_publisher(Float64, "/matching/nobody", EVENTS)
    start = time.monotonic()
    assert wait_matched([publisher], 0.3) == ["/matching/nobody"]
    assert 0.3 <= time.monotonic() - start < 2.0
    assert wait_matched([publisher], 5.0, stop=lambda: True) == ["/matching/nobody"], "stop ends the wait"


def test_a_recorder_matches_and_acknowledges_the_first_message(launcher, rclpy_node, tmp_path):
    reliable = rclpy_node.create_publisher(Float64, "/matching/reliable", EVENTS)
    lossy = rclpy_node.create_publisher(Float64, "/matching/lossy", best_effort(10))
    recorder = launcher.start("recorder", {"output": str(tmp_path / "bag"), "include_regex": "/matching/.*"})
    assert wait_matched([reliable, lossy], 60.0) == [], recorder.tail()
    reliable.publish(Float64(data=1.0))
    lossy.publish(Float64(data=1.0))
    assert wait_acked([reliable, lossy], 30.0) == [], "a best-effort writer has nothing to ask and passes"
    assert launcher.stop(recorder, timeout_s=15.0) == 0, recorder.tail()
    with AnyReader([tmp_path / "bag"]) as reader:  # the independent reader
        got = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()
               if c.topic == "/matching/reliable"]
    assert got == [1.0], "acknowledged: the recorder held it and wrote it"
