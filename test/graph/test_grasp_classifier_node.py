"""grasp_classifier as a real process: bad samples (NaN, wrong names, out of order, one stamped in the
far future) are dropped with a logged reason, the node keeps running, and a recorded demonstration
replayed ~5x faster than real time is still recognized, by either model in the tree (parameter
classifier); a model that is not installed is refused at start."""
import math
import time

import pytest
from geometry_msgs.msg import PoseStamped
from pbd_grasp_msgs.msg import HumanGrasp
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from pbd_grasp.glove.demonstration import generate_demonstration
from pbd_grasp.glove.demonstrator import Variability
from pbd_grasp.glove.hand_model import SENSOR_NAMES
from pbd_grasp.graph.processes import NodeDied
from pbd_grasp.ros.matching import wait_acked, wait_matched
from pbd_grasp.ros.qos import LATCHED, STREAM
from pbd_grasp.vocabulary import TablePose


def stamp(msg, t_s):
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t_s), int(round((t_s % 1) * 1e9))


@pytest.mark.parametrize("classifier", ["logistic", "knn"])
def test_bad_input_is_dropped_and_a_fast_replay_is_recognized(launch_node, launcher, rclpy_node, classifier):
    launch_node("grasp_classifier", {"classifier": classifier}, topics=["/grasp/human"])
    executor = SingleThreadedExecutor(context=rclpy_node.context)
    executor.add_node(rclpy_node)
    out = []
    rclpy_node.create_subscription(HumanGrasp, "/grasp/human", out.append, LATCHED)
    joints = rclpy_node.create_publisher(JointState, "/glove/joint_states", STREAM)
    wrist = rclpy_node.create_publisher(PoseStamped, "/glove/tracker/wrist", STREAM)
    assert not wait_matched([joints, wrist], 20.0, pause=lambda s: executor.spin_once(timeout_sec=s))

    demo = generate_demonstration("thumb_index_finger", "bottle", TablePose(0.0, 0.1),
                                  TablePose(0.2, -0.1), 1003, 21, Variability.default())
    t0 = 100.0
    bad = [JointState(name=list(SENSOR_NAMES), position=[math.nan] * 18),
           JointState(name=list(SENSOR_NAMES[:17]), position=[0.1] * 17),
           JointState(name=["elbow"] + list(SENSOR_NAMES[1:]), position=[0.1] * 18)]
    for i, (t, q, p, o) in enumerate(zip(demo.time_s, demo.joint_rad, demo.wrist_pos_m,
                                         demo.wrist_quat_xyzw)):
        pose = PoseStamped()
        stamp(pose, t0 + t)
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in p)
        o_ = pose.pose.orientation
        o_.x, o_.y, o_.z, o_.w = (float(v) for v in o)
        wrist.publish(pose)
        js = JointState(name=list(SENSOR_NAMES), position=q.tolist())
        stamp(js, t0 + t)
        joints.publish(js)
        if i == 0:  # the classifier holds the first samples (it has matched both writers by then)
            assert not wait_acked([joints, wrist], 20.0)
        if i in (50, 400):  # bad samples before the reach and in the middle of the grasp
            for b in bad:
                stamp(b, t0 + t + 0.001)
                joints.publish(b)
            late = JointState(name=list(SENSOR_NAMES), position=q.tolist())
            stamp(late, t0 + t - 5.0)  # out of order
            joints.publish(late)
        if i == 200:  # one sample stamped in the far future must not poison the stream
            future = JointState(name=list(SENSOR_NAMES), position=q.tolist())
            stamp(future, 2**31 - 1)
            joints.publish(future)
        executor.spin_once(timeout_sec=0.002)  # ~5x real time
    deadline = time.monotonic() + 10
    while not out:
        assert time.monotonic() < deadline, "no /grasp/human:\n" + launcher.processes[0].tail()
        executor.spin_once(timeout_sec=0.05)
    launcher.check_alive()
    (got,) = out
    assert got.grasp_type == "thumb_index_finger" and got.cutkosky_number == 9
    start = got.grasp_start.sec + got.grasp_start.nanosec * 1e-9 - t0
    assert abs(start - demo.grasp_start_s) < 0.3
    log = launcher.processes[0].log_path.read_text()
    assert "non-finite" in log and "18 named sensors" in log and "unknown ['elbow']" in log
    assert "not after the previous" in log
    assert "more than 10 s after the previous" in log


def test_a_classifier_that_is_not_installed_is_refused_at_start_naming_the_installed_ones(launch_node):
    with pytest.raises(NodeDied) as died:
        launch_node("grasp_classifier", {"classifier": "forest"}, topics=["/grasp/human"], timeout_s=20)
    assert died.value.returncode == 2
    assert "parameter 'classifier': no grasp classifier 'forest' is installed; installed: knn, logistic" in \
        died.value.last_lines
