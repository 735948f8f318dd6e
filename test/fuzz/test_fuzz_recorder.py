"""Message fuzzer, recorder: it records the raw bytes of anything, so every mutant (of several cell
types, on topics of its own) must be in the bag, byte for byte and in order, and the bag must validate.
The recorder has no services and reads no field of what it records. (Compared field by field, NaN
equal to NaN: two serializations of one message may differ in their padding bytes.)"""
from __future__ import annotations

import math
import os
import signal

from fuzz_harness import OK, Tally, fuzz_seed, wait_matched
from fuzz_values import Mutator
from pbd_grasp_msgs.msg import GraspPlan, GraspResult, HandCommand, TactileArray
from rclpy.duration import Duration
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Image, JointState

from pbd_grasp.bag import BagReader
from pbd_grasp.ros.qos import reliable
from pbd_grasp.vocabulary import HAND_DOF_NAMES, JOINT_NAMES, PAD_NAMES

SEED = fuzz_seed(18)
TOPICS = {  # topic: (type, valid base, mutants)
    "/fuzz/joint_states": (JointState, JointState(name=list(JOINT_NAMES), position=[0.1] * 7), 130),
    "/fuzz/effort_command": (HandCommand, HandCommand(plan_id="p", joint_names=list(HAND_DOF_NAMES),
                                                      effort=[0.0] * 4), 110),
    "/fuzz/tactile": (TactileArray, TactileArray(pad_names=list(PAD_NAMES), normal_force=[0.0] * 3), 90),
    "/fuzz/plan": (GraspPlan, GraspPlan(plan_id="p", object_name="mug"), 110),
    "/fuzz/result": (GraspResult, GraspResult(plan_id="p", final_joint_angles=[0.0] * 4), 60),
    "/fuzz/image": (Image, Image(height=4, width=4, encoding="rgb8", step=12, data=bytes(48)), 40),
}


def _same(a, b) -> bool:
    """Field-wise equality of two messages, NaN equal to NaN."""
    if hasattr(a, "get_fields_and_field_types"):
        return type(a) is type(b) and all(_same(getattr(a, f), getattr(b, f)) for f in a.get_fields_and_field_types())
    if isinstance(a, float) or isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if hasattr(a, "__len__") and not isinstance(a, str):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def test_fuzz_recorder(launcher, graph, tmp_path):
    bag = tmp_path / "bag"
    tally = Tally("recorder", tmp_path, SEED)
    qos = reliable(1000)
    publishers = {topic: graph.node.create_publisher(cls, topic, qos) for topic, (cls, _, _) in TOPICS.items()}
    recorder = launcher.start("recorder", {"output": str(bag), "include_regex": "/fuzz/.*"})
    graph.wait_for_subscriber("recorder", r"(?!/fuzz/).*", 30.0)
    wait_matched(graph, *publishers.values())
    sent: dict[str, list] = {topic: [] for topic in TOPICS}
    for i, (topic, (cls, base, count)) in enumerate(TOPICS.items()):
        for mutant in [None] + Mutator(base, SEED + i).mutants(count):
            if mutant is not None and not mutant.sendable:
                tally.unsendable(topic)
                continue
            msg = base if mutant is None else mutant.msg
            publishers[topic].publish(msg)
            sent[topic].append(msg)
            graph.executor.spin_once(timeout_sec=0.0005)
    for topic, publisher in publishers.items():
        if not publisher.wait_for_all_acked(Duration(seconds=10.0)):
            tally.fail(topic, "the recorder did not acknowledge every message within 10 s")
    os.killpg(recorder.popen.pid, signal.SIGINT)
    code = recorder.popen.wait(20)
    if code != 0:
        tally.fail("recorder", f"exit code {code}", detail=recorder.tail())

    counts = BagReader(bag).validate()
    recorded: dict[str, list] = {topic: [] for topic in TOPICS}
    for message in BagReader(bag).messages():
        recorded.setdefault(message.topic, []).append(bytes(message.data))
    for topic, messages in sent.items():
        got = recorded.get(topic, [])
        for k, msg in enumerate(messages):
            same = k < len(got) and _same(deserialize_message(got[k], TOPICS[topic][0]), msg)
            tally.record(topic, same, OK, None)
            if not same:
                tally.fail(topic, f"message {k} of {len(messages)} missing or changed in the bag "
                                  f"({len(got)} recorded, validate: {counts.get(topic)})")
                break
    tally.report()
    tally.check()
