"""The live cell in Foxglove: a client speaking the Foxglove WebSocket protocol connects to the
foxglove_bridge node while hand_sim and hybrid_controller (real processes) execute a grasp, subscribes
to /hand/joint_states and /scene/markers and decodes what arrives with mcap_ros2's ROS 2 decoder. The
bridge reads the 1 kHz stream from its viewer mirror, never from the lane topic."""
import asyncio
import socket
import threading
from dataclasses import replace

from pbd_grasp_msgs.msg import GraspResult
from pbd_grasp_msgs.srv import ExecuteGrasp

from pbd_grasp.lane.lockstep import VIEWER_EVERY_TICKS, viewer_topic
from pbd_grasp.parameters.foxglove_bridge import SCHEMA
from pbd_grasp.planning.mapping import APPROACH_COMMAND_LINE, GraspMapping, PlannedGrasp
from pbd_grasp.ros.messages import plan_message
from pbd_grasp.ros.qos import EVENTS
from pbd_grasp.viz.foxglove_client import collect
from pbd_grasp.viz.foxglove_server import FoxgloveServer
from pbd_grasp.vocabulary import JOINT_NAMES, TICK_NS, TablePose, stamp_ns

WATCHED = {"/hand/joint_states", "/scene/markers"}
DURATION_S = 2.0  # 60 mirrored states (every VIEWER_EVERY_TICKS-th tick), of which the bridge forwards
MIN_STATES = 10  # at most max_rate_hz per second of wall time: ~1 s in lockstep here


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rice_box_wrap(duration_s: float = DURATION_S):
    mapping = GraspMapping.load()
    scheme = replace(mapping.barrett_scheme("wrap"), duration_s=duration_s)
    plan = PlannedGrasp(scheme, "rice_box", mapping.defaults[("rice_box", "wrap")], TablePose(0.0, 0.0, 0.0),
                        approach_source=APPROACH_COMMAND_LINE)
    return plan_message(plan, "bridge_test", "primitive")


def test_a_foxglove_client_receives_and_decodes_the_grasp_while_it_runs(launch_node, graph):
    port = free_port()
    sim = {"object_names": ["rice_box"], "object_poses": [0.0, 0.0, 0.0], "camera_rate_hz": 0.0}
    launch_node("hand_sim", sim, services=["/hand_sim/execute_grasp"])
    launch_node("hybrid_controller", {}, topics=["/controller/status"])
    launch_node("foxglove_bridge", {"port": port, "discover_s": 0.2}, services=["/foxglove_bridge/get_parameters"])
    graph.wait_for_subscribers({"/hand/episode": 1, "/hand/joint_states": 1}, 30.0)
    subscribed = threading.Event()
    got, errors = [], []

    def client():
        try:
            got.append(asyncio.run(collect(
                f"ws://127.0.0.1:{port}", WATCHED, seconds=90.0,
                done=lambda r: r.counts.get("/hand/joint_states", 0) >= MIN_STATES and "/grasp/result" in done_flags,
                on_subscribed=lambda r: subscribed.set() if r.subscribed == WATCHED else None, keep_times=True)))
        except Exception as exc:  # noqa: BLE001 - reported by the test thread
            errors.append(exc)
            subscribed.set()

    done_flags: set[str] = set()
    thread = threading.Thread(target=client, daemon=True)
    thread.start()
    graph.spin_until(subscribed.is_set, 30.0, "the client's subscription")
    assert not errors, errors
    graph.spin_for(1.0)  # the bridge subscribes to ROS on the client's request
    readers = {topic: {i.node_name for i in graph.node.get_subscriptions_info_by_topic(topic)}
               for topic in ("/hand/joint_states", viewer_topic("/hand/joint_states"))}
    assert "foxglove_bridge" not in readers["/hand/joint_states"], readers  # no reader of the 1 kHz lane
    assert "foxglove_bridge" in readers[viewer_topic("/hand/joint_states")], readers
    results = graph.collect(GraspResult, "/grasp/result", EVENTS)
    plan = rice_box_wrap()
    assert graph.call(ExecuteGrasp, "/hand_sim/execute_grasp", ExecuteGrasp.Request(plan=plan), 30.0).accepted
    graph.spin_until(lambda: results, 120.0, "the grasp result")
    done_flags.add("/grasp/result")
    thread.join(60.0)
    assert not errors, errors
    (received,) = got
    assert WATCHED <= set(received.advertised) and received.subscribed == WATCHED
    joints = received.last["/hand/joint_states"]
    assert tuple(joints.name) == JOINT_NAMES and len(joints.position) == len(JOINT_NAMES)
    assert stamp_ns(joints.header.stamp) > 0  # a state of the running episode
    assert stamp_ns(joints.header.stamp) % (VIEWER_EVERY_TICKS * TICK_NS) == 0  # a mirrored tick
    markers = received.last["/scene/markers"]
    namespaces = {m.ns for m in markers.markers}
    assert "hand/palm" in namespaces and "object/rice_box" in namespaces and "plan/approach" in namespaces
    # the 1 kHz stream reaches the client decimated to at most max_rate_hz of wall time
    times = received.log_times_ns["/hand/joint_states"]
    period_ns = 1e9 / SCHEMA.load()["max_rate_hz"]
    assert all(b - a >= 0.9 * period_ns for a, b in zip(times, times[1:]))


def test_the_server_decimates_each_topic_and_reports_subscriptions_in_order():
    woken = []
    server = FoxgloveServer(port=0, max_rate_hz=10.0, wake=lambda: woken.append(1))
    try:
        assert server.port > 0
        server.advertise("/hand/joint_states", "sensor_msgs/msg/JointState")
        sent = [server.log("/hand/joint_states", b"\x00\x01\x00\x00", t * 1_000_000) for t in range(1, 1001)]
        assert sum(sent) == 10  # 1 s of a 1 kHz stream at 10 Hz
        assert not server.log("/unknown", b"", 0) and server.changes() == []
        assert server.advertised() == {"/hand/joint_states"}
    finally:
        server.stop()
