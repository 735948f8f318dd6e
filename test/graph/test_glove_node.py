"""Live two-process run: glove -> grasp_classifier recognizes a demonstration started on demand."""
import time

from pbd_grasp_msgs.msg import HumanGrasp, TablePose
from pbd_grasp_msgs.srv import StartDemonstration
from rclpy.executors import SingleThreadedExecutor

from pbd_grasp.ros.qos import EVENTS, LATCHED


def spin_until(executor, done, timeout_s, what, launcher):
    deadline = time.monotonic() + timeout_s
    while not done():
        logs = "\n".join(f"{p.name}: {p.tail()}" for p in launcher.processes)
        assert time.monotonic() < deadline, f"timed out waiting for {what}\n{logs}"
        executor.spin_once(timeout_sec=0.05)


def test_a_demonstration_streamed_by_the_glove_is_recognized_live(launch_node, launcher, rclpy_node):
    launch_node("glove", topics=["/glove/joint_states"], services=["/glove/start_demonstration"])
    launch_node("grasp_classifier", topics=["/grasp/human"])
    executor = SingleThreadedExecutor(context=rclpy_node.context)
    executor.add_node(rclpy_node)
    human, truth = [], []
    rclpy_node.create_subscription(HumanGrasp, "/grasp/human", human.append, LATCHED)
    rclpy_node.create_subscription(HumanGrasp, "/glove/ground_truth", truth.append, EVENTS)
    client = rclpy_node.create_client(StartDemonstration, "/glove/start_demonstration")
    spin_until(executor, lambda: rclpy_node.count_publishers("/glove/ground_truth") > 0
               and rclpy_node.count_publishers("/grasp/human") > 0, 30, "publishers", launcher)
    assert client.wait_for_service(timeout_sec=20)
    time.sleep(1.0)  # the classifier sees the resting hand first (its baseline)

    bad = client.call_async(StartDemonstration.Request(grasp_type="fist", object_name="mug"))
    spin_until(executor, bad.done, 10, "refusal", launcher)
    assert not bad.result().accepted and "fist" in bad.result().message

    request = StartDemonstration.Request(grasp_type="power_sphere", object_name="orange",
                                         from_pose=TablePose(x=0.1, y=0.0), to_pose=TablePose(x=-0.1, y=0.1),
                                         demonstrator=1001, seed=5)
    future = client.call_async(request)
    spin_until(executor, future.done, 10, "reply", launcher)
    reply = future.result()
    assert reply.accepted and 5.0 < reply.duration < 15.0
    spin_until(executor, lambda: human and truth, reply.duration + 20, "/grasp/human", launcher)
    launcher.check_alive()
    (got,) = human
    assert got.grasp_type == "power_sphere" and got.cutkosky_number == 11
    assert len(got.class_scores) == 10 and got.confidence == max(got.class_scores)
    (gt,) = truth
    start = got.grasp_start.sec + got.grasp_start.nanosec * 1e-9
    end = got.grasp_end.sec + got.grasp_end.nanosec * 1e-9
    true_start = gt.grasp_start.sec + gt.grasp_start.nanosec * 1e-9
    true_end = gt.grasp_end.sec + gt.grasp_end.nanosec * 1e-9
    assert abs(start - true_start) < 0.3 and abs(end - true_end) < 0.3  # stream time [s]
