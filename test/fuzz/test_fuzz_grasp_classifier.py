"""Message fuzzer, grasp_classifier: mutants of /glove/joint_states and /glove/tracker/wrist interleaved
into a recorded demonstration. Each bad sample goes where it would do harm if taken (a joint sample
just before the valid one of the same stamp, which it would displace; a wrist pose just after the
valid one, which it would replace), so the node's HumanGrasp must equal, to the bit, the one the
same segmenter and classifier give in this process on the clean stream. The node exposes no drop
counter: its (rate-limited) log must name the kinds of drops."""
from __future__ import annotations

import math

import numpy as np
from fuzz_harness import ANY, BAD, OK, Tally, fuzz_seed, pause, poll_until, stamp_ok, wait_matched, within
from fuzz_values import Mutator, relative_stamp
from geometry_msgs.msg import PoseStamped
from pbd_grasp_msgs.msg import HumanGrasp
from sensor_msgs.msg import JointState

from pbd_grasp.glove.demonstration import generate_demonstration
from pbd_grasp.glove.demonstrator import Variability
from pbd_grasp.glove.hand_model import SENSOR_NAMES
from pbd_grasp.grasp_recognition.classifier import GraspClassifier
from pbd_grasp.grasp_recognition.features import glove_vector, quaternion_xyzw
from pbd_grasp.grasp_recognition.segmentation import GraspSegmenter, SegmenterConfig
from pbd_grasp.parameters import schema_of, section
from pbd_grasp.robot import limits
from pbd_grasp.ros.qos import LATCHED, STREAM
from pbd_grasp.vocabulary import TablePose, set_stamp, stamp_s

SEED = fuzz_seed(15)
COUNTS = {"joint_states": 320, "wrist": 230}
T0_NS = 100 * 10 ** 9
# One wrist orientation for the whole stream (x, y, z, w): which wrist sample a joint sample pairs
# with (two topics, no order between them) then cannot change the features.
WRIST_QUAT = (0.0, 0.7071067811865476, 0.0, 0.7071067811865476)
UNREAD_JOINT_FIELDS = ("header.frame_id", "velocity", "effort")
UNREAD_WRIST_FIELDS = ("header.frame_id", "pose.position")


def _messages(demo):
    out = []
    for t, q, p in zip(demo.time_s, demo.joint_rad, demo.wrist_pos_m):
        ns = T0_NS + int(round(t * 1e9))
        pose = PoseStamped()
        set_stamp(pose.header.stamp, ns)
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in p)
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = WRIST_QUAT
        js = JointState(name=list(SENSOR_NAMES), position=q.tolist())
        set_stamp(js.header.stamp, ns)
        out.append((pose, js))
    return out


def _reference(messages, params):
    """The HumanGrasp fields the node computes for the clean stream, in this process."""
    segmenter = GraspSegmenter(SegmenterConfig.from_params(section(params, "segmentation")),
                               params["max_stamp_jump_s"])
    classifier = GraspClassifier.load(params["model_path"] or None)
    for pose, js in messages:
        o = pose.pose.orientation
        quat = quaternion_xyzw([o.x, o.y, o.z, o.w])
        segment = segmenter.push(stamp_s(js.header.stamp), glove_vector(js.name, js.position), quat)
        if segment is not None:
            p = classifier.predict(segment.features)
            return p.grasp_type, p.scores.tolist(), segment.grasp_start_s, segment.grasp_end_s
    raise AssertionError("the clean stream gives no demonstration")


def _stamp_in_line(stamp, base_ns: int) -> bool:
    """The mutant's stamp is well formed and equals its sample's (any other is out of line here:
    not after the previous sample, or > 10 s after it)."""
    return stamp_ok(stamp) and stamp.sec * 10 ** 9 + stamp.nanosec == base_ns


def joints_expect(msg, base_ns: int) -> str:
    names = list(msg.name)
    if sorted(names) != sorted(SENSOR_NAMES) or len(msg.position) != len(SENSOR_NAMES):
        return BAD
    if not all(within(v, -limits.MAX_ANGLE_RAD, limits.MAX_ANGLE_RAD) for v in msg.position):
        return BAD
    return OK if _stamp_in_line(msg.header.stamp, base_ns) else BAD


def wrist_expect(msg, base_ns: int) -> str:
    o = msg.pose.orientation
    q = [o.x, o.y, o.z, o.w]
    if not all(math.isfinite(v) for v in q) or not 0.5 <= math.sqrt(sum(v * v for v in q)) <= 1.5:
        return BAD
    return OK if _stamp_in_line(msg.header.stamp, base_ns) else BAD


def test_fuzz_grasp_classifier(launch_node, launcher, graph, tmp_path):
    process = launch_node("grasp_classifier", topics=["/grasp/human"])
    tally = Tally("grasp_classifier", tmp_path, SEED)
    out = graph.collect(HumanGrasp, "/grasp/human", LATCHED)
    joints = graph.node.create_publisher(JointState, "/glove/joint_states", STREAM)
    wrist = graph.node.create_publisher(PoseStamped, "/glove/tracker/wrist", STREAM)
    wait_matched(graph, joints, wrist)
    pause(graph, 0.5)

    demo = generate_demonstration("thumb_index_finger", "bottle", TablePose(0.0, 0.1), TablePose(0.2, -0.1),
                                  1003, 21, Variability.default())
    messages = _messages(demo)
    expected = _reference(messages, schema_of("grasp_classifier").load())
    rng = np.random.default_rng(SEED)
    n = len(messages)
    # Per sample: (wrist mutants after its pose, joint mutants before its joints, joint mutants after).
    plan = [([], [], []) for _ in range(n)]
    kinds = {BAD: 0, OK: 0, ANY: 0}
    for target, base, count, seed in (("joint_states", messages[0][1], COUNTS["joint_states"], SEED),
                                      ("wrist", messages[0][0], COUNTS["wrist"], SEED + 1)):
        for mutant in Mutator(base, seed).mutants(count):
            if not mutant.sendable:
                tally.unsendable(target)
                continue
            i = int(rng.integers(n))
            pose, js = messages[i]
            ns = pose.header.stamp.sec * 10 ** 9 + pose.header.stamp.nanosec
            msg = mutant.msg
            relative_stamp(mutant, "header.stamp", (pose.header.stamp.sec, pose.header.stamp.nanosec))
            unread = all(p.startswith(UNREAD_JOINT_FIELDS if target == "joint_states" else UNREAD_WRIST_FIELDS)
                         for p in mutant.paths)
            if target == "joint_states":
                if "position" not in " ".join(mutant.paths):
                    msg.position = js.position
                verdict = joints_expect(msg, ns)
                # bad or unread-only: before the valid sample, which it would displace; an in-bound
                # reading of another value: after it (a repeated stamp, dropped either way)
                if verdict == OK and not unread:
                    verdict = ANY
                (plan[i][1] if verdict != ANY else plan[i][2]).append((mutant, verdict))
            else:
                if "pose.orientation" not in " ".join(mutant.paths):
                    msg.pose.orientation = pose.pose.orientation
                verdict = wrist_expect(msg, ns)
                if verdict == OK and not unread:
                    verdict = ANY  # another orientation with the sample's stamp: a repeat, dropped
                if verdict == OK:
                    verdict = ANY  # unread fields only: the same pose (taken or dropped as a repeat)
                plan[i][0].append((mutant, verdict))
            kinds[verdict] += 1

    for i, (pose, js) in enumerate(messages):
        wrist.publish(pose)
        for mutant, verdict in plan[i][0]:
            wrist.publish(mutant.msg)
            tally.record("wrist", verdict != BAD, verdict, None)
        for mutant, verdict in plan[i][1]:
            joints.publish(mutant.msg)
            tally.record("joint_states", verdict != BAD, verdict, None)
        joints.publish(js)
        for mutant, verdict in plan[i][2]:
            joints.publish(mutant.msg)
            tally.record("joint_states", False, verdict, None)
        graph.executor.spin_once(timeout_sec=0.002)  # ~5x real time
    try:
        poll_until(graph, lambda: out, 15.0, "/grasp/human")
    except Exception as exc:  # noqa: BLE001 - reported below
        tally.fail("joint_states+wrist", "no demonstration recognized", detail=f"{exc} {process.tail()[-600:]}")
    if out:
        got = out[0]
        result = (got.grasp_type, list(got.class_scores), stamp_s(got.grasp_start), stamp_s(got.grasp_end))
        if result[:2] != expected[:2] or abs(result[2] - expected[2]) > 1e-6 or abs(result[3] - expected[3]) > 1e-6:
            # some bad sample was taken (or a good one dropped): the recognition changed
            tally.fail("joint_states+wrist", "the demonstration with the bad samples differs from the clean one",
                       detail=f"expected {expected}, got {result}")
        if len(out) > 1:
            tally.fail("joint_states+wrist", f"{len(out)} demonstrations recognized, 1 expected")
    log = process.log_path.read_text(errors="replace")
    for needle in ("non-finite", "named sensors", "not after the previous", "wrist"):
        if needle not in log:
            tally.fail("joint_states+wrist", f"no drop logged with {needle!r}")
    if not process.alive:
        tally.fail("grasp_classifier", "crash", detail=process.tail())
    tally.report()
    tally.check()
