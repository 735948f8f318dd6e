"""The lane's CDR templates (pbd_grasp.infra.cdr) against rclpy's own serializer and decoder."""
import numpy as np
import pytest
from pbd_grasp_msgs.msg import HandCommand, TactileArray
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from pbd_grasp.infra import cdr
from pbd_grasp.vocabulary import HAND_DOF_NAMES, JOINT_NAMES, PAD_NAMES

RNG = np.random.default_rng(7)
STAMPS = [(0, 0), (3, 5_000_000), (2**31 - 1, 999_999_999), (-5, 1)]


def joint_state(stamp, positions, names=JOINT_NAMES, frame="") -> JointState:
    msg = JointState(name=list(names), position=[float(p) for p in positions])
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    msg.header.frame_id = frame
    return msg


@pytest.mark.parametrize("stamp", STAMPS)
def test_the_templates_bytes_decode_with_rclpy_to_the_same_messages(stamp):
    q, f, effort = RNG.normal(size=7), RNG.uniform(0, 20, 3), RNG.normal(size=4)
    assert deserialize_message(cdr.joint_state(JOINT_NAMES).pack(stamp, q), JointState) == joint_state(stamp, q)
    tac = TactileArray(tick=123456789012, pad_names=list(PAD_NAMES), normal_force=list(f))
    tac.header.stamp.sec, tac.header.stamp.nanosec = stamp
    assert deserialize_message(cdr.tactile(PAD_NAMES).pack(stamp, (tac.tick,), f), TactileArray) == tac
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = stamp
    assert deserialize_message(cdr.clock().pack(stamp), Clock) == clock
    for plan_id in ("", "p", "plan_with_a_longer_id-42", "ünïcode"):
        cmd = HandCommand(tick=99, plan_id=plan_id, joint_names=list(HAND_DOF_NAMES), effort=list(effort))
        cmd.header.stamp.sec, cmd.header.stamp.nanosec = stamp
        data = cdr.CommandCodec(HAND_DOF_NAMES).template(plan_id).pack(stamp, (99,), effort)
        assert deserialize_message(data, HandCommand) == cmd


def test_rclpy_serialized_bytes_of_the_lane_layout_are_read_padding_and_trailing_bytes_ignored():
    q = RNG.normal(size=7)
    fields = cdr.joint_state(JOINT_NAMES).unpack(serialize_message(joint_state((4, 2_000_000), q)))
    assert fields[0] == (4, 2_000_000) and np.array_equal(fields[1], q)
    codec = cdr.CommandCodec(HAND_DOF_NAMES, keep=2)
    for plan_id in ("a", "bb", "ccc", "a"):  # more plans than kept: templates are made again
        cmd = HandCommand(tick=7, plan_id=plan_id, joint_names=list(HAND_DOF_NAMES), effort=[0.5, -1.0, 2.0, 0.0])
        got = codec.unpack(serialize_message(cmd))
        assert got == cdr.LaneCommand(plan_id, 7, HAND_DOF_NAMES, (0.5, -1.0, 2.0, 0.0))


def test_any_other_layout_is_not_read_so_rclpy_decodes_it():
    layout, q = cdr.joint_state(JOINT_NAMES), np.zeros(7)
    others = [
        joint_state((1, 0), q, frame="world"),
        joint_state((1, 0), q, names=list(reversed(JOINT_NAMES))),
        joint_state((1, 0), np.zeros(6), names=JOINT_NAMES[:6]),
        JointState(name=list(JOINT_NAMES), position=[0.0] * 7, velocity=[0.0] * 7),
    ]
    for msg in others:
        assert layout.unpack(serialize_message(msg)) is None, msg
    data = layout.pack((1, 0), q)
    for bad in (b"", data[:-1], data + b"\x00" * (cdr.MAX_TRAILING + 1), b"\x00\x01\x00\x00" + b"\xff" * 200):
        assert layout.unpack(bad) is None
    codec = cdr.CommandCodec(HAND_DOF_NAMES)
    reordered = HandCommand(plan_id="p", joint_names=["f1", "spread", "f2", "f3"], effort=[0.0] * 4)
    for bad in (serialize_message(reordered), b"", b"\x00\x01\x00\x00" + b"\xff" * 40,
                cdr.CommandCodec(HAND_DOF_NAMES).template("p").pack((0, 0), (0,), [0.0] * 4)[:-8]):
        assert codec.unpack(bad) is None
