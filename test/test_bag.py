"""pbd_grasp.bag without a ROS graph: bags written here are read back by independent readers
(rosbags, the mcap reader with mcap_ros2 decoding), damaged on purpose, and recovered."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from pbd_grasp.bag import (
    BagError,
    BagReader,
    BagWriter,
    MetadataError,
    TopicFilter,
    TopicInfo,
    recover,
)
from pbd_grasp.bag.definitions import DefinitionNotFound, full_definition, type_hash

sys.path.insert(0, str(Path(__file__).parent))
from bag_samples import N_JOINT, T0, chunk_offsets, write_sample  # noqa: E402


def test_round_trip_read_by_rosbags_with_split_and_custom_types(tmp_path):
    bag_dir = tmp_path / "demo"
    write_sample(bag_dir, max_bag_size=20_000, chunk_size=20_000)
    files = sorted(bag_dir.glob("*.mcap"))
    assert len(files) >= 3, "max_bag_size must split the bag"
    assert all(f.stat().st_size < 20_000 + 20_000 for f in files[:-1]), \
        "a file may exceed the limit by one chunk at most"

    with AnyReader([bag_dir]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {"/hand/joint_states": N_JOINT, "/camera/image_raw": 30, "/grasp/plan": 3}
        by_topic = {}
        for conn, stamp, raw in reader.messages():
            by_topic.setdefault(conn.topic, []).append((stamp, reader.deserialize(raw, conn.msgtype)))
    joints = by_topic["/hand/joint_states"]
    assert [int(m.position[0]) for _, m in joints] == list(range(N_JOINT))
    assert [t for t, _ in joints] == [T0 + i * 1_000_000 for i in range(N_JOINT)]
    plans = [m for _, m in by_topic["/grasp/plan"]]  # custom type: decoded from the bag's own definition
    assert [p.plan_id for p in plans] == ["0", "1000", "2000"]
    assert plans[0].approach.theta == 0.25 and plans[0].object_pose.x == 0.1

    meta = BagReader(bag_dir).metadata
    assert meta.topic_counts["/hand/joint_states"] == N_JOINT
    assert {t.name: t.offered_qos_profiles[0]["durability"] for t in meta.topics}["/grasp/plan"] == "transient_local"
    assert meta.duration_ns == (N_JOINT - 1) * 1_000_000


def test_mcap_tools_see_zstd_chunks_full_schemas_and_rosbag2_channel_metadata(tmp_path):
    write_sample(tmp_path / "b")
    path = tmp_path / "b" / "b_0.mcap"
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        channel = next(c for c in summary.channels.values() if c.topic == "/grasp/plan")
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["durability"] == "transient_local"
        assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
        plans = [m for _, ch, _, m in reader.iter_decoded_messages(topics=["/grasp/plan"])]
    assert [p.plan_id for p in plans] == ["0", "1000", "2000"] and plans[0].approach.theta == 0.25
    assert path.stat().st_size < 0.1 * (N_JOINT * 100 + 30 * 921_654), "zstd must shrink this data tenfold"


def test_full_definition_and_hash_match_an_independent_implementation():
    text = full_definition("pbd_grasp_msgs/msg/GraspPlan")
    for nested in ("pbd_grasp_msgs/TablePose", "pbd_grasp_msgs/ApproachVector", "std_msgs/Header",
                   "builtin_interfaces/Time"):
        assert text.count(f"\nMSG: {nested}\n") == 1, nested
    # rosbags parses the text on its own and computes the RIHS01 hash; it must equal the installed one.
    store = get_typestore(Stores.EMPTY)
    types = {}
    for i, part in enumerate(text.split("=" * 80 + "\n")):
        name = "pbd_grasp_msgs/msg/GraspPlan" if i == 0 else part.split("\n", 1)[0][5:]
        body = part if i == 0 else part.split("\n", 1)[1]
        types.update(get_types_from_msg(body, name if "/msg/" in name else name.replace("/", "/msg/")))
    store.register(types)
    assert store.hash_rihs01("pbd_grasp_msgs/msg/GraspPlan") == type_hash("pbd_grasp_msgs/msg/GraspPlan")
    assert get_typestore(Stores.ROS2_JAZZY).hash_rihs01("sensor_msgs/msg/Image") == type_hash("sensor_msgs/msg/Image")


def test_uninstalled_type_is_recorded_with_a_warning_and_empty_schema(tmp_path):
    with pytest.raises(DefinitionNotFound, match="AMENT_PREFIX_PATH"):
        full_definition("nonexistent_msgs/msg/Foo")
    with BagWriter(tmp_path / "b") as bag:
        warnings = bag.add_topic(TopicInfo("/foo", "nonexistent_msgs/msg/Foo"))
        bag.write("/foo", b"\x00\x01\x00\x00", T0)
    assert len(warnings) == 1 and "/foo" in warnings[0]
    assert BagReader(tmp_path / "b").validate() == {"/foo": 1}


def test_truncated_file_error_names_file_and_the_cut_chunk(tmp_path):
    write_sample(tmp_path / "b", chunk_size=100_000)
    path = tmp_path / "b" / "b_0.mcap"
    offsets = chunk_offsets(path)
    cut = offsets[5] + 100  # inside the 6th chunk
    with open(path, "r+b") as f:
        f.truncate(cut)
    with pytest.raises(BagError) as err:
        BagReader(tmp_path / "b").validate()
    assert err.value.path == path and err.value.offset == offsets[5]
    assert "b_0.mcap" in str(err.value) and f"byte {offsets[5]}" in str(err.value) and "truncated" in str(err.value)


def test_corrupted_chunk_error_names_its_offset(tmp_path):
    write_sample(tmp_path / "b", chunk_size=100_000)
    path = tmp_path / "b" / "b_0.mcap"
    offset = chunk_offsets(path)[3]
    data = bytearray(path.read_bytes())
    data[offset + 200] ^= 0xFF  # inside the compressed payload
    path.write_bytes(bytes(data))
    with pytest.raises(BagError) as err:
        list(BagReader(tmp_path / "b").messages())
    assert err.value.offset == offset and "corrupted chunk" in err.value.reason


@pytest.mark.parametrize("damage, expected", [
    (lambda p: p.write_bytes(b"hello, not a bag"), "not an MCAP file"),
    (lambda p: p.write_bytes(b""), "not an MCAP file"),
])
def test_not_an_mcap_file(tmp_path, damage, expected):
    write_sample(tmp_path / "b")
    damage(tmp_path / "b" / "b_0.mcap")
    with pytest.raises(BagError, match=expected) as err:
        BagReader(tmp_path / "b").validate()
    assert err.value.offset == 0


def test_bad_metadata_is_named(tmp_path):
    write_sample(tmp_path / "b")
    (tmp_path / "b" / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2]\n")
    with pytest.raises(MetadataError, match="metadata.yaml"):
        BagReader(tmp_path / "b")
    with pytest.raises(MetadataError, match="no such"):
        BagReader(tmp_path / "nothing")


def test_recover_keeps_every_intact_chunk(tmp_path):
    write_sample(tmp_path / "b", chunk_size=100_000)
    path = tmp_path / "b" / "b_0.mcap"
    offsets = chunk_offsets(path)
    cut = offsets[7] + 50
    with open(path, "rb") as f:  # chunks are in time order: the first 7 hold everything up to this time
        last_kept_ns = sorted(make_reader(f).get_summary().chunk_indexes,
                              key=lambda c: c.chunk_start_offset)[6].message_end_time
    with open(path, "r+b") as f:
        f.truncate(cut)
    (tmp_path / "b" / "metadata.yaml").unlink()  # as after a SIGKILL before the first split

    report = recover(tmp_path / "b")

    assert "b_0.mcap" in report.damaged and (tmp_path / "b" / "b_0.mcap.damaged").is_file()
    with AnyReader([tmp_path / "b"]) as reader:
        conns = [c for c in reader.connections if c.topic == "/hand/joint_states"]
        positions = [int(reader.deserialize(raw, c.msgtype).position[0])
                     for c, _, raw in reader.messages(connections=conns)]
    expected = (last_kept_ns - T0) // 1_000_000 + 1
    assert positions == list(range(expected)), "recovered: exactly the messages of the intact chunks"
    assert report.topic_counts["/hand/joint_states"] == expected < N_JOINT
    assert BagReader(tmp_path / "b").validate() == report.topic_counts


@pytest.mark.parametrize("topics, include, exclude, taken", [
    ((), "", "", {"/hand/joint_states", "/hand/tactile", "/camera/image_raw", "/rosout"}),
    (("/rosout",), r"/hand/.*", "", {"/hand/joint_states", "/hand/tactile", "/rosout"}),
    ((), r"/hand/.*", r".*tactile", {"/hand/joint_states"}),
    ((), "", r"/ros.*|/camera/.*", {"/hand/joint_states", "/hand/tactile"}),
    ((), r"/hand", "", set()),  # whole-name match, as ros2 bag's regex
])
def test_topic_filter_selects_like_ros2_bag_record(topics, include, exclude, taken):
    wanted = TopicFilter.create(topics, include, exclude)
    names = {"/hand/joint_states", "/hand/tactile", "/camera/image_raw", "/rosout"}
    assert {n for n in names if wanted(n)} == taken


def test_bad_regex_and_existing_output_are_refused(tmp_path):
    with pytest.raises(ValueError, match="exclude regex"):
        TopicFilter.create(exclude="(")
    (tmp_path / "b").mkdir()
    with pytest.raises(FileExistsError, match="already exists"):
        BagWriter(tmp_path / "b")
