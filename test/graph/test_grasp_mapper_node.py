"""grasp_mapper as a real process: DemonstrationEvent -> latched GraspPlan; PlanGrasp service answers
the same plan, and a bad request is refused with the reason while the node keeps running."""
import math
import time

from pbd_grasp_msgs.msg import DemonstrationEvent, GraspPlan, HumanGrasp, TablePose
from pbd_grasp_msgs.srv import PlanGrasp
from rclpy.executors import SingleThreadedExecutor

from pbd_grasp.ros.qos import EVENTS, LATCHED


def spin_until(executor, done, timeout_s):
    deadline = time.monotonic() + timeout_s
    while not done():
        assert time.monotonic() < deadline, "timed out"
        executor.spin_once(timeout_sec=0.05)


def test_event_and_service_give_the_mapped_plan(launch_node, launcher, rclpy_node, tmp_path):
    launch_node("grasp_mapper", {"experience_db_path": str(tmp_path / "none.sqlite")},
                topics=["/grasp/plan"], services=["/grasp_mapper/plan_grasp"])
    executor = SingleThreadedExecutor(context=rclpy_node.context)
    executor.add_node(rclpy_node)
    plans = []
    rclpy_node.create_subscription(GraspPlan, "/grasp/plan", plans.append, LATCHED)
    events = rclpy_node.create_publisher(DemonstrationEvent, "/demo/event", EVENTS)
    spin_until(executor, lambda: events.get_subscription_count() > 0, 20)  # matched

    grasp = HumanGrasp(demonstration_id="d1", grasp_type="tripod", cutkosky_number=14)
    events.publish(DemonstrationEvent(demonstration_id="d1", object_name="mug", grasp=grasp,
                                      from_pose=TablePose(x=0.1), to_pose=TablePose(x=-0.1, y=0.2, phi=0.5)))
    spin_until(executor, lambda: plans, 10)
    (plan,) = plans
    assert (plan.plan_id, plan.human_grasp, plan.barrett_grasp, plan.strategy) == (
        "d1", "tripod", "precision_disc", "precision")
    assert (plan.object_pose.x, plan.object_pose.y, plan.object_pose.phi) == (-0.1, 0.2, 0.5)
    assert plan.preshape[0] == math.pi / 3 and plan.retractions == 6 and plan.force_setpoint == 5.0
    assert plan.approach_source == "default" and plan.object_variant == "detailed"

    client = rclpy_node.create_client(PlanGrasp, "/grasp_mapper/plan_grasp")
    assert client.wait_for_service(timeout_sec=20)
    bad = client.call_async(PlanGrasp.Request(grasp=HumanGrasp(grasp_type="fist"), object_name="mug"))
    spin_until(executor, bad.done, 10)
    assert not bad.result().success and "'fist'" in bad.result().message
    by_number = client.call_async(PlanGrasp.Request(grasp=HumanGrasp(cutkosky_number=2),
                                                    object_name="bottle", object_pose=TablePose(y=0.1)))
    spin_until(executor, by_number.done, 10)
    reply = by_number.result()
    assert reply.success and reply.plan.human_grasp == "small_diameter"
    assert reply.plan.barrett_grasp == "wrap" and reply.plan.strategy == "power"
    assert reply.plan.approach.theta == math.pi / 2  # default wrap: from the side
    launcher.check_alive()
    assert len(plans) == 1  # the service does not publish
