"""Edges of a node process besides its messages: the user's paths reach the node unchanged whatever their
characters, a /clock that goes negative or back never kills it, and a --params-file the node would read
only in part (bad YAML, another node's section, unknown names) ends it with exit 2 naming what is wrong,
before rclpy ignores it."""
import os
import signal
import time

import pytest
from builtin_interfaces.msg import Time
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from pbd_grasp.bag import BagReader

# Each of these changed the meaning of an unquoted `-p output:=...` (rcl parses the value as YAML).
PATH_NAMES = ["x #2", "a: b", "it's \"quoted\"", "line\nbreak", "ünïcödé ☃", "123", "[list]", "-dash"]


@pytest.mark.parametrize("name", PATH_NAMES, ids=range(len(PATH_NAMES)))
def test_a_bag_path_of_any_characters_is_where_the_recorder_writes(tmp_path, launcher, name):
    (tmp_path / "bags").mkdir()
    bag = tmp_path / "bags" / name
    recorder = launcher.start("recorder", {"output": str(bag), "include_regex": "/rosout"})
    deadline = time.monotonic() + 30.0
    while not bag.is_dir() and recorder.alive and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(recorder.popen.pid, signal.SIGTERM)
    assert recorder.popen.wait(15) == 0, recorder.tail()
    assert sorted(p.name for p in (tmp_path / "bags").iterdir()) == [name], "the bag went elsewhere"
    BagReader(bag).validate()


@pytest.mark.parametrize("text, message", [
    ("hand_sim:\n  ros__parameters:\n    tick_timeout_s: [0.05\n", "not YAML at line"),
    ("hybrid_controller:\n  ros__parameters:\n    spin_s: 0.0005\n", "sections ['hybrid_controller'] are for other"),
    ("hand_sim:\n  ros__parameters:\n    tick_timeout: 0.05\n", "hand_sim has no parameter 'tick_timeout'"),
    ("/**:\n  ros__parameters:\n    camera:\n      rate_hz: 2.0\n", "no parameter 'camera.rate_hz'"),
    ("hand_sim:\n  tick_timeout_s: 0.05\n", "must hold exactly 'ros__parameters:'"),
])
def test_a_params_file_the_node_would_read_in_part_ends_it_with_exit_2(tmp_path, launcher, text, message):
    params = tmp_path / "params.yaml"
    params.write_text(text)
    node = launcher.start("hand_sim", params_file=params)
    assert node.popen.wait(60) == 2, node.tail()
    tail = node.tail()
    assert message in tail and str(params) in tail and "Traceback" not in tail, tail


def test_a_clock_that_goes_negative_or_jumps_back_never_kills_a_node(launch_node, graph):
    """rclpy's TimeSource raised on a negative /clock inside the executor: a node with use_sim_time died."""
    node = launch_node("grasp_classifier", {"use_sim_time": True}, topics=["/grasp/human"])
    clock = graph.node.create_publisher(Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    graph.wait_for_subscribers({"/clock": 1}, 20.0)
    for sec in (100, -5, 50, -2**31, 7, 200):  # negative, backward, forward
        for _ in range(20):
            clock.publish(Clock(clock=Time(sec=sec, nanosec=0)))
            graph.spin_for(0.01)
    graph.spin_for(1.0)
    assert node.alive, node.tail()
    assert "dropped: /clock sample -5 s 0 ns is no time" in node.tail(50)
