"""pbd_grasp.bag without a ROS graph: bags written here are read back by independent readers
(rosbags, the mcap reader with mcap_ros2 decoding), damaged on purpose, and recovered."""
from __future__ import annotations

import contextlib
import gc
import os

import numpy as np
import pytest
import yaml
from bag_samples import N_JOINT, T0, chunk_offsets, payload_store, write_sample  # noqa: E402
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from pbd_grasp.bag import (
    BagError,
    BagReader,
    BagWriter,
    MetadataError,
    RecordingStopped,
    TopicFilter,
    TopicInfo,
    open_checked,
    qos_profile,
    recover,
)
from pbd_grasp.bag.definitions import DefinitionNotFound, full_definition, type_hash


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


def chunk_messages(path) -> list[tuple[int, int]]:
    """(chunk offset, messages in it) of every chunk of an intact file, as the mcap library reads it."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader, breakup_chunk

    with open(path, "rb") as f:
        reader = StreamReader(f, skip_magic=False, emit_chunks=True)
        chunks = [r for r in reader.records if isinstance(r, Chunk)]
    offsets = chunk_offsets(path)
    return [(offset, sum(1 for r in breakup_chunk(c) if type(r).__name__ == "Message"))
            for offset, c in zip(offsets, chunks)]


def joint_positions(bag) -> list[int]:
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/hand/joint_states"]
        return [int(reader.deserialize(raw, c.msgtype).position[0]) for c, _, raw in reader.messages(connections=conns)]


@pytest.mark.parametrize("which", ["middle", "first"])
def test_recover_skips_a_damaged_chunk_keeps_every_other_and_reports_its_byte_range(tmp_path, which):
    write_sample(tmp_path / "b", chunk_size=100_000)
    path = tmp_path / "b" / "b_0.mcap"
    chunks = chunk_messages(path)
    total = sum(n for _, n in chunks)
    k = len(chunks) // 2 if which == "middle" else 0  # the first chunk holds every schema and channel
    offset = chunks[k][0]
    data = bytearray(path.read_bytes())
    data[offset + 300] ^= 0x01  # one bit of the compressed payload
    path.write_bytes(bytes(data))

    report = recover(tmp_path / "b")

    assert report.message_count == total - chunks[k][1], "every message of every intact chunk is kept"
    assert f"bytes {offset}-{chunks[k + 1][0]}" in " ".join(report.skipped["b_0.mcap"])
    positions = joint_positions(tmp_path / "b")
    assert positions == sorted(positions) and len(positions) == report.topic_counts["/hand/joint_states"]
    assert BagReader(tmp_path / "b").validate() == report.topic_counts


def test_a_chunk_hidden_by_a_damaged_opcode_is_not_dropped_silently(tmp_path):
    write_sample(tmp_path / "b", chunk_size=100_000)
    path = tmp_path / "b" / "b_0.mcap"
    offset = chunk_offsets(path)[4]
    data = bytearray(path.read_bytes())
    data[offset] |= 0x80  # the chunk opcode becomes a private record that readers skip
    path.write_bytes(bytes(data))
    with pytest.raises(BagError, match="corrupted") as err:
        BagReader(tmp_path / "b").validate()
    assert "b_0.mcap" in str(err.value)
    report = recover(tmp_path / "b")
    assert f"bytes {offset}-" in " ".join(report.skipped["b_0.mcap"]), "the skipped record is reported"


def run_cli(*args: str) -> tuple[int, str]:
    import io

    import pbd_grasp.cli

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        code = pbd_grasp.cli.main(list(args))
    return code, out.getvalue()


@pytest.mark.parametrize("kind", ["fifo", "directory"])
def test_recover_refuses_a_bag_file_that_is_not_a_regular_file(tmp_path, kind):
    write_sample(tmp_path / "b", n_joint=100)
    path = tmp_path / "b" / "b_0.mcap"
    path.unlink()
    os.mkfifo(path) if kind == "fifo" else path.mkdir()
    code, output = run_cli("recover", str(tmp_path / "b"))  # a FIFO opened for reading would block here
    assert code == 1 and f"b_0.mcap: a {'FIFO' if kind == 'fifo' else 'directory'}" in output, output
    with pytest.raises(BagError, match="not an MCAP file"):
        BagReader(tmp_path / "b")


@pytest.mark.parametrize("duration_ns", [-5_000_000_000, 31 * 365 * 86400 * 10**9])
def test_metadata_with_a_wrong_duration_is_refused(tmp_path, duration_ns):
    write_sample(tmp_path / "b", n_joint=100)
    meta = tmp_path / "b" / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"]["duration"]["nanoseconds"] = duration_ns
    meta.write_text(yaml.safe_dump(doc))
    with pytest.raises(MetadataError, match="metadata.yaml says the bag .* lasts"):
        open_checked(tmp_path / "b")


def random_joint_states(store, rng, i: int) -> bytes:
    """A JointState of 1000 random positions (8 kB that zstd cannot shrink), position[0] = i."""
    t = store.types
    header = t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](0, 0), frame_id="")
    positions = rng.random(1000)
    positions[0] = i
    return store.serialize_cdr(t["sensor_msgs/msg/JointState"](header, [], positions, np.zeros(0), np.zeros(0)),
                               "sensor_msgs/msg/JointState")


def test_a_full_disk_ends_the_bag_with_what_fit_and_metadata(small_disk, tmp_path):
    store, rng = payload_store(), np.random.default_rng(1)
    bag = small_disk / "full"
    writer = BagWriter(bag, chunk_size=200_000)
    writer.add_topic(TopicInfo("/hand/joint_states", "sensor_msgs/msg/JointState", [qos_profile()]))
    with pytest.raises(RecordingStopped, match="No space left on device") as stopped:
        for i in range(10_000):  # 80 MB: far more than the disk holds
            writer.write("/hand/joint_states", random_joint_states(store, rng, i), T0 + i * 1_000_000)
    assert "metadata.yaml written" in str(stopped.value)
    kept = stopped.value.messages
    assert 100 < kept < i
    assert open_checked(bag).validate() == {"/hand/joint_states": kept}
    assert joint_positions(bag) == list(range(kept)), "the bag holds the first messages, in order"
    writer.close()  # already finished: nothing more to do
    with open(tmp_path / "opened_since", "wb") as other:  # may get the abandoned file's descriptor number
        del stopped
        gc.collect()  # the abandoned file's objects go: its descriptor is not closed a second time
        other.write(b"still mine")
        other.flush()
    assert (tmp_path / "opened_since").read_bytes() == b"still mine"


def test_recover_on_a_full_disk_refuses_before_writing(small_disk):
    write_sample(small_disk / "b", n_joint=1000, chunk_size=20_000)
    path = small_disk / "b" / "b_0.mcap"
    with open(path, "r+b") as f:
        f.truncate(path.stat().st_size // 2)
    with open(small_disk / "filler", "wb") as f:  # fill the disk
        with contextlib.suppress(OSError):
            while True:
                f.write(bytes(1 << 16))
                f.flush()
    before = sorted(p.name for p in (small_disk / "b").iterdir())
    code, output = run_cli("recover", str(small_disk / "b"))
    assert code == 1 and "bytes free" in output and "nothing was changed" in output, output
    assert sorted(p.name for p in (small_disk / "b").iterdir()) == before, "no file written or moved"
