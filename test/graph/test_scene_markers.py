"""/scene/markers: the MuJoCo cell as ROS markers, encoded as CDR by the project and decoded by an
independent reader (mcap_ros2's ROS 2 decoder), and hand_sim's markers equal to the poses of a
re-simulation of the same episode."""
import math

import mujoco
import numpy as np
import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import QoSPolicyKind, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from test_hand_sim_node import CLOSE, PARAMS, SERVICES, Controller, orange_plan, tick_of
from visualization_msgs.msg import Marker, MarkerArray

from pbd_grasp.bag.definitions import full_definition
from pbd_grasp.learning.execution import approach_object
from pbd_grasp.parameters.hand_sim import SCHEMA
from pbd_grasp.ros.messages import plan_from_msg
from pbd_grasp.ros.qos import MARKERS
from pbd_grasp.sim import HandSimulator, SimParams
from pbd_grasp.vision.recognizer import Detection
from pbd_grasp.viz.cdr import encode_marker_array
from pbd_grasp.viz.markers import (
    DELETE,
    MarkerClock,
    MarkerSpec,
    MarkerStream,
    SceneMarkers,
    detection_markers,
    plan_markers,
    quats_xyzw,
)
from pbd_grasp.vocabulary import OBJECTS, Approach, ObjectPlacement, TablePose

MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"


def decoder():
    """mcap_ros2's CDR decoder of MarkerArray, built from the installed message definitions."""
    schema = Schema(id=1, name=MARKER_ARRAY, encoding="ros2msg", data=full_definition(MARKER_ARRAY).encode())
    return DecoderFactory().decoder_for("cdr", schema)


def scene(variant="primitive"):
    poses = SCHEMA.defaults()["object_poses"]
    objects = [ObjectPlacement(n, TablePose(*poses[3 * i:3 * i + 3])) for i, n in enumerate(OBJECTS)]
    return HandSimulator(objects, variant)


def grasping(variant):
    """A simulator 1.2 s into closing the hand on the rice box (contacts with hand and table)."""
    sim = scene(variant)
    assert sim.place_hand(Approach(math.pi / 2, 0.0, 0.0), np.array([0.0, 0.3, 0.3, 0.3])) == "placed"
    for _ in range(1200):
        sim.step(np.array([0.0, 0.3, 0.3, 0.3]))
    return sim


def same_rotation(q1, q2, tol=1e-6):
    return abs(abs(float(np.dot(q1, q2))) - 1.0) < tol


@pytest.mark.parametrize("variant", ["primitive", "detailed"])
def test_encoded_markers_decode_to_the_same_fields_with_rclpy_and_mcap_ros2(variant):
    sim = grasping(variant)
    markers = SceneMarkers(sim.model)
    specs = markers.markers(sim.data, 1_234_567_890) + markers.contacts(sim.data, 1_234_567_890)
    specs += plan_markers("rice_box", variant, Approach(0.3, 0.2, 0.1), TablePose(0.0, 0.1, 0.2), "wrap on rice_box",
                          1_234_567_890)
    mug = Detection("mug", TablePose(0.1, 0.1, 1.0), 2 * math.pi, 0.9, 1.0)
    specs += detection_markers("after", [mug], 1_234_567_890)
    specs.append(MarkerSpec("gone", 7, action=DELETE, stamp_ns=1_234_567_890))
    data = encode_marker_array(specs)
    ros = deserialize_message(data, MarkerArray)
    independent = decoder()(data)
    assert len(ros.markers) == len(independent.markers) == len(specs)
    for spec, a, b in zip(specs, ros.markers, independent.markers):
        for m in (a, b):
            assert (m.ns, m.id, m.type, m.action, m.header.frame_id) == (spec.ns, spec.id, spec.type, spec.action,
                                                                          "world")
            assert (m.header.stamp.sec, m.header.stamp.nanosec) == (1, 234_567_890)
            pose = m.pose
            assert [pose.position.x, pose.position.y, pose.position.z, pose.orientation.x, pose.orientation.y,
                    pose.orientation.z, pose.orientation.w] == list(spec.pose)
            assert [m.scale.x, m.scale.y, m.scale.z] == list(spec.scale)
            assert np.allclose([m.color.r, m.color.g, m.color.b, m.color.a], spec.rgba, atol=1e-7)
            points = [] if spec.points is None else spec.points.tolist()
            assert [[p.x, p.y, p.z] for p in m.points] == points and m.text == spec.text
    kinds = {m.type for m in ros.markers}
    assert {Marker.CUBE, Marker.SPHERE, Marker.CYLINDER, Marker.ARROW, Marker.SPHERE_LIST, Marker.LINE_LIST,
            Marker.TEXT_VIEW_FACING} <= kinds
    namespaces = {m.ns for m in ros.markers}
    assert {"table", "hand/palm", "hand/f1_distal", "object/rice_box", "contacts/hand/force",
            "contacts/table/force", "plan/approach", "recognized/after"} <= namespaces


def test_every_visible_geom_is_drawn_at_its_pose_capsules_as_cylinder_and_two_balls():
    sim = grasping("detailed")
    m, d = sim.model, sim.data
    markers = SceneMarkers(m).markers(d)
    drawn = [g for g in range(m.ngeom) if m.geom_group[g] < 3 and m.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE]
    capsules = sum(m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE for g in drawn)
    assert len(markers) == len(drawn) + 2 * capsules
    for g in drawn:
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, d.geom_xmat[g])
        xyzw = np.r_[quat[1:], quat[0]]
        assert any(np.allclose(mk.pose[:3], d.geom_xpos[g], atol=1e-9) and same_rotation(mk.pose[3:], xyzw)
                   for mk in markers), mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
    keys = [mk.key for mk in markers]
    assert len(set(keys)) == len(keys)


def test_quaternions_of_rotation_matrices_match_mujoco():
    rng = np.random.default_rng(1)
    quats = np.vstack([rng.normal(size=(200, 4)), np.eye(4), [[0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 1.0, 1e-9]]])
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)  # random, then half turns (w = 0) and the identity
    mats = np.zeros((len(quats), 9))
    for q, mat in zip(quats, mats):
        mujoco.mju_quat2Mat(mat, q)
    ours = quats_xyzw(mats)
    for q, o in zip(quats, ours):
        assert same_rotation(np.r_[q[1:], q[0]], o, 1e-12)


def test_a_mesh_geom_is_a_triangle_list_of_its_faces():
    model = mujoco.MjModel.from_xml_string("""<mujoco><asset><mesh name="tet" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/>
        </asset><worldbody><body name="thing" pos="0 0 1"><freejoint/><geom type="mesh" mesh="tet"/></body>
        </worldbody></mujoco>""")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    (marker,) = SceneMarkers(model).markers(data)
    assert marker.type == Marker.TRIANGLE_LIST and marker.ns == "object/thing"
    assert marker.points.shape == (3 * model.mesh_facenum[0], 3)


def test_the_stream_deletes_what_is_gone_and_the_clock_ticks_in_simulated_time():
    stream = MarkerStream()
    first = stream.update([MarkerSpec("a", 0), MarkerSpec("a", 1)])
    assert [m.key for m in first] == [("a", 0), ("a", 1)]
    second = stream.update([MarkerSpec("a", 0, stamp_ns=5)])
    assert [(m.key, m.action) for m in second] == [(("a", 0), 0), (("a", 1), DELETE)]
    clock = MarkerClock(30.0)
    assert clock.period_ticks == 33
    clock.restart(0)
    due = []
    for tick in range(100):
        if clock.due(tick):
            clock.sent(tick)
            due.append(tick)
    assert due == [33, 66, 99]
    clock.request()
    clock.skip(100)  # nobody listened at tick 100: the request waits, the period restarts
    assert clock.due(101) and not MarkerClock(0.0).due(10 ** 6)
    clock.sent(101)
    assert not clock.due(133) and clock.due(134)


def test_hand_sim_markers_are_the_poses_of_a_re_simulated_episode(launch_node, rclpy_node):
    ticks = 200
    launch_node("hand_sim", dict(PARAMS, markers_rate_hz=100.0), services=SERVICES)
    ctl = Controller(rclpy_node)
    raw = []
    rclpy_node.create_subscription(MarkerArray, "/scene/markers", raw.append, MARKERS, raw=True)
    ctl.start(ticks)
    ctl.auto_answer = True
    ctl.command(0)
    ctl.spin_until(lambda: ctl.results)
    ctl.spin_for(0.5)
    decode = decoder()
    by_tick = {}
    for data in raw:
        msg = decode(data)
        by_tick[tick_of(msg.markers[0])] = msg  # the last of a tick: tick 0 after the placement
    assert {0, 10, 100, ticks} <= set(by_tick), sorted(by_tick)

    params = SCHEMA.defaults()
    sim = HandSimulator([ObjectPlacement("orange", TablePose(0.0, 0.0, 0.0))], "primitive",
                        params=SimParams(arm_base_m=tuple(params["arm_base_m"]), reach_m=params["reach_m"],
                                         breakaway_force_n=params["breakaway_force_n"]))
    assert approach_object(sim, plan_from_msg(orange_plan(ticks))) == "placed"
    m, d = sim.model, sim.data
    links = {mk.ns for mk in by_tick[0].markers if mk.ns.startswith("hand/")}
    assert len(links) == 10  # palm, 3 knuckles, 3 proximal and 3 distal links
    bodies = {ns: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, ns[len("hand/"):]) for ns in links}
    bodies["object/orange"] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "orange")
    checked = 0
    for tick in range(ticks + 1):
        if tick in by_tick:
            markers = by_tick[tick].markers
            for ns, body in bodies.items():
                mine = [mk for mk in markers if mk.ns == ns]
                for g in np.flatnonzero(m.geom_bodyid == body):
                    quat = np.zeros(4)
                    mujoco.mju_mat2Quat(quat, d.geom_xmat[g])
                    xyzw = np.r_[quat[1:], quat[0]]
                    assert any(abs(np.array([mk.pose.position.x, mk.pose.position.y, mk.pose.position.z])
                                   - d.geom_xpos[g]).max() < 1e-6 and same_rotation(
                        [mk.pose.orientation.x, mk.pose.orientation.y, mk.pose.orientation.z,
                         mk.pose.orientation.w], xyzw) for mk in mine), (tick, ns, g)
                    checked += 1
            orange = next(mk for mk in markers if mk.ns == "object/orange")
            position = orange.pose.position
            assert abs(np.array([position.x, position.y, position.z]) - d.xpos[bodies["object/orange"]]).max() < 1e-6
        if tick < ticks:
            sim.step(np.array(CLOSE))
    assert checked > 100
    final = by_tick[ticks].markers
    assert any(mk.ns == "plan/approach" for mk in final)
    forces = [mk for mk in final if mk.ns == "contacts/hand/force"]
    assert len(forces) == len(ctl.results[-1].contacts)
    heads = sorted(tuple(round(v, 9) for v in (f.points[1].x, f.points[1].y, f.points[1].z)) for f in forces)
    assert heads == sorted(tuple(round(v, 9) for v in (c.position.x, c.position.y, c.position.z))
                           for c in ctl.results[-1].contacts)


def test_rviz_s_default_reliable_reader_is_told_the_qos_is_incompatible_a_best_effort_one_gets_the_scene(
        launch_node, graph):
    """RViz2's MarkerArray display subscribes reliable and volatile by default (depth 5). hand_sim's
    /scene/markers is best effort (docs/commander.md: set the display's Reliability Policy to Best
    Effort): the reliable reader gets an incompatible-QoS event naming the reliability policy and no
    message; a best-effort reader gets the idle scene (re-sent once a second)."""
    launch_node("hand_sim", PARAMS, topics=["/scene/markers"], services=SERVICES)
    events, reliable, best_effort = [], [], []
    rviz_default = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)
    graph.node.create_subscription(MarkerArray, "/scene/markers", reliable.append, rviz_default,
                                   event_callbacks=SubscriptionEventCallbacks(incompatible_qos=events.append))
    graph.node.create_subscription(MarkerArray, "/scene/markers", best_effort.append,
                                   QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
    graph.spin_until(lambda: best_effort and events, 10.0, "markers on the best-effort reader, a QoS event")
    graph.spin_for(1.5)  # another idle re-send
    assert events[0].last_policy_kind == QoSPolicyKind.RELIABILITY and not reliable
    assert len(best_effort) >= 2 and any(m.ns == "table" for m in best_effort[-1].markers)
