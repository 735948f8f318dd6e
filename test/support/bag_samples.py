"""Sample bags for the bag, recorder and player tests, written with pbd_grasp.bag.BagWriter and
payloads serialized by rosbags (an implementation independent of rclpy and of pbd_grasp)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from pbd_grasp.bag import BagWriter, TopicInfo, qos_profile

T0 = 1_700_000_000_000_000_000  # [ns]
N_JOINT = 3000
LATCHED = qos_profile(durability="transient_local")
MSG_DEFS = Path(__file__).resolve().parents[2] / "msg_defs" / "msg"


def payload_store():
    """rosbags' own CDR serializer (exact sizes; rclpy's serialize_message appends 8 stray bytes),
    with pbd_grasp_msgs registered from the package's .msg sources."""
    store = get_typestore(Stores.ROS2_JAZZY)
    for name in ("GraspPlan", "TablePose", "ApproachVector"):
        text = (MSG_DEFS / f"{name}.msg").read_text()
        store.register(get_types_from_msg(text, f"pbd_grasp_msgs/msg/{name}"))
    return store


def write_sample(path, n_joint: int = N_JOINT, joint_period_ns: int = 1_000_000,
                 unknown_type: bool = False, **writer_options) -> None:
    """``n_joint`` JointState (position[0] = index) every ``joint_period_ns``, with every 100th a
    640x480 image and every 1000th a latched GraspPlan (plan_id = index); ``unknown_type`` adds 3
    messages of a type installed nowhere on /unknown/type. Log time of message i: T0 + i * period."""
    store = payload_store()
    t = store.types
    header = t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](0, 0), frame_id="")
    empty = np.zeros(0)

    def joint_state(i):
        return store.serialize_cdr(t["sensor_msgs/msg/JointState"](
            header, ["spread", "f1", "f2", "f3"], np.array([i, 0.0, 0.0, 0.0]), empty, empty),
            "sensor_msgs/msg/JointState")

    def plan(i):
        return store.serialize_cdr(t["pbd_grasp_msgs/msg/GraspPlan"](
            header=header, plan_id=str(i), object_name="mug", object_variant="primitive",
            object_pose=t["pbd_grasp_msgs/msg/TablePose"](0.1, 0.0, 0.0), human_grasp="", barrett_grasp="wrap",
            preshape=np.zeros(4), approach=t["pbd_grasp_msgs/msg/ApproachVector"](0.25, 0.0, 0.0, 0.2),
            approach_source="default", expected_quality=0.0, strategy="power", retractions=0,
            retraction_distance=0.0, force_setpoint=1.0, gains=np.zeros(4), duration=1.0),
            "pbd_grasp_msgs/msg/GraspPlan")

    image = store.serialize_cdr(t["sensor_msgs/msg/Image"](
        header, 480, 640, "rgb8", 0, 1920, np.zeros(640 * 480 * 3, np.uint8)), "sensor_msgs/msg/Image")
    with BagWriter(path, **writer_options) as bag:
        bag.add_topic(TopicInfo("/hand/joint_states", "sensor_msgs/msg/JointState", [qos_profile()]))
        bag.add_topic(TopicInfo("/camera/image_raw", "sensor_msgs/msg/Image", [qos_profile()]))
        bag.add_topic(TopicInfo("/grasp/plan", "pbd_grasp_msgs/msg/GraspPlan", [LATCHED]))
        if unknown_type:
            bag.add_topic(TopicInfo("/unknown/type", "nonexistent_msgs/msg/Foo", [qos_profile()]))
        for i in range(n_joint):
            stamp = T0 + i * joint_period_ns
            if unknown_type and i < 3:
                bag.write("/unknown/type", b"\x00\x01\x00\x00", stamp)
            bag.write("/hand/joint_states", joint_state(i), stamp, stamp - 500)
            if i % 100 == 0:
                bag.write("/camera/image_raw", image, stamp)
            if i % 1000 == 0:
                bag.write("/grasp/plan", plan(i), stamp)


def chunk_offsets(mcap_path) -> list[int]:
    """Byte offsets of the chunks of an intact file, from its summary (mcap reader)."""
    with open(mcap_path, "rb") as f:
        return sorted(c.chunk_start_offset for c in make_reader(f).get_summary().chunk_indexes)
