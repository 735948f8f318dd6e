"""Relative names: `--ros-args -r __ns:=/cell2` moves a node with all its topics, services and its
action; `-r old:=new` remaps one name of one node."""
from __future__ import annotations

from rclpy.action import get_action_names_and_types

SIM = {"camera_rate_hz": 0.0, "object_names": ["orange"], "object_poses": [0.0, 0.0, 0.0]}


def test_a_namespace_moves_hand_sim_with_its_topics_services_and_action(launcher, graph):
    launcher.namespace = "/cell2"
    launcher.start("hand_sim", SIM)
    graph.wait_for_services(["/cell2/hand_sim/reset_scene", "/cell2/hand_sim/get_parameters"], 30.0)
    graph.wait_for_topics(["/cell2/hand/joint_states", "/cell2/grasp/result", "/cell2/clock"], 30.0)
    topics = {name for name, _ in graph.node.get_topic_names_and_types()}
    assert not {"/hand/joint_states", "/grasp/result", "/scene/markers"} & topics
    graph.spin_until(lambda: "/cell2/hand_sim/execute_grasp" in dict(get_action_names_and_types(graph.node)), 30.0,
                     "the action on the graph")  # its hidden topics and services are discovered one by one
    actions = dict(get_action_names_and_types(graph.node))
    assert actions["/cell2/hand_sim/execute_grasp"] == ["pbd_grasp_msgs/action/ExecuteGrasp"]



def test_a_remap_renames_one_topic_of_one_node(launch_node, graph):
    launch_node("hand_sim", SIM, extra_args=["--ros-args", "-r", "hand/tactile:=hand/pads"])
    graph.wait_for_topics(["/hand/pads", "/hand/joint_states"], 30.0)
    graph.wait_for_nodes(["hand_sim"], 30.0)
    publishers = {name for name, _ in graph.node.get_publisher_names_and_types_by_node("hand_sim", "/")}
    assert "/hand/pads" in publishers and "/hand/tactile" not in publishers
