"""Node parameters the ROS way: one schema per node (pbd_grasp.parameters), the shipped YAML agreeing
with it, `ros2 param describe` showing unit and range, `ros2 param set` telling the truth (checked
through rclpy's parameter services, as ros2cli calls them), bad start values refused naming them."""
import math
import os
import time

import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from sensor_msgs.msg import Image

from pbd_grasp import parameters
from pbd_grasp.graph.processes import NodeDied
from pbd_grasp.ros.qos import CAMERA, reader

NODES = ("glove", "grasp_classifier", "object_recognizer", "grasp_mapper", "hand_sim", "hybrid_controller",
         "recorder", "player", "foxglove_bridge", "cell_container")


@pytest.mark.parametrize("node", NODES)
def test_the_shipped_yaml_agrees_with_the_code_defaults(node):
    schema = parameters.schema_of(node)
    assert schema.load() == schema.defaults()
    given = parameters.flatten(parameters.load_node_params(node))
    assert set(given) == set(schema.parameters), "config/<node>.yaml lists every parameter, and no other"
    for p in schema:
        assert p.description, p.name
        if p.kind in ("integer", "double"):
            assert p.low is not None and p.high is not None and math.isfinite(p.high), f"{node}.{p.name} unbounded"


def double(value: float) -> ParameterValue:
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)


def test_describe_shows_unit_and_range_and_set_takes_effect_or_refuses_with_the_reason(launch_node, graph):
    launch_node("hand_sim", {"camera_rate_hz": 1.0, "object_names": ["mug"], "object_poses": [0.0, 0.0, 0.0],
                             "camera_width": 160, "camera_height": 120},
                services=["/hand_sim/describe_parameters", "/hand_sim/set_parameters"])
    described = graph.call(DescribeParameters, "/hand_sim/describe_parameters",
                           DescribeParameters.Request(names=["tick_timeout_s", "variant"]), 10.0).descriptors
    timeout, variant = described
    assert "[s]" in timeout.description and not timeout.read_only
    assert (timeout.floating_point_range[0].from_value, timeout.floating_point_range[0].to_value) == (0.0, 10.0)
    assert variant.read_only and "primitive" in variant.additional_constraints

    images = graph.collect(Image, "/camera/image_raw", reader(CAMERA))
    graph.spin_for(2.5)
    before = len(images)

    def set_(name, value):
        return graph.call(SetParameters, "/hand_sim/set_parameters",
                          SetParameters.Request(parameters=[Parameter(name=name, value=value)]), 10.0).results[0]

    assert set_("camera_rate_hz", double(8.0)).successful
    start = time.monotonic()
    since = len(images)
    graph.spin_for(2.0)
    rate = (len(images) - since) / (time.monotonic() - start)
    assert before <= 4 and rate > 4.0, f"images {before} in 2.5 s at 1 Hz, then {rate:.1f}/s at 8 Hz"

    refused = set_("tick_timeout_s", double(-1.0))
    assert not refused.successful and "tick_timeout_s" in refused.reason and "range" in refused.reason
    refused = set_("resend_s", double(0.5))  # not shorter than tick_timeout_s (0.05)
    assert not refused.successful and "shorter than tick_timeout_s" in refused.reason
    read_only = set_("variant", ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="detailed"))
    assert not read_only.successful
    # A value that would fail later is refused in the set answer (an unwritable snapshot_dir ended the node
    # with a traceback after it was accepted), and a remote set makes no folder on hand_sim's host.
    for folder in ("/proc/pbd_grasp_no_such", "/tmp/pbd_grasp_new_" + str(time.monotonic_ns()), "x" * 5000):
        refused = set_("snapshot_dir", ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=folder))
        assert not refused.successful and "snapshot_dir" in refused.reason, refused.reason
        assert not os.path.exists(folder)
    got = graph.call(GetParameters, "/hand_sim/get_parameters",
                     GetParameters.Request(names=["tick_timeout_s", "camera_rate_hz", "variant"]), 10.0).values
    assert (got[0].double_value, got[1].double_value, got[2].string_value) == (0.05, 8.0, "primitive")
    # rclpy's own use_sim_time is set the normal way (`ros2 param set /hand_sim use_sim_time false` was refused)
    for value in (True, False):
        assert set_("use_sim_time", ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)).successful


@pytest.mark.parametrize("node, params, message", [
    ("hand_sim", {"tick_timeout_s": "abc"}, "parameter 'tick_timeout_s' expects a double, got str 'abc'"),
    ("hand_sim", {"tick_timeout_s": 1}, "parameter 'tick_timeout_s' is a double: write 1.0, got the integer 1"),
    ("hand_sim", {"camera_width": -640}, "parameter 'camera_width' must be >= 16, got -640"),
    ("hand_sim", {"reach_m": -1.0}, "parameter 'reach_m' must be > 0, got -1"),
    ("hand_sim", {"snapshot_dir": "/proc/no/such"}, "'snapshot_dir' '/proc/no/such' is not an existing folder"),
    ("hybrid_controller", {"episode_log_max_s": -1.0}, "parameter 'episode_log_max_s' must be > 0, got -1"),
    ("grasp_classifier", {"max_wrist_age_s": -1.0}, "parameter 'max_wrist_age_s' must be > 0, got -1"),
    ("recorder", {"flush_s": -1.0}, "parameter 'flush_s' must be > 0, got -1"),
    ("player", {"rate": -1.0, "bag": "bags/tripod"}, "parameter 'rate' must be > 0, got -1"),
])
def test_a_bad_start_value_is_refused_naming_the_parameter(launch_node, node, params, message):
    with pytest.raises(NodeDied) as died:
        launch_node(node, params, topics=["/never/published"], timeout_s=30)
    assert died.value.returncode == 2
    assert message in died.value.last_lines
