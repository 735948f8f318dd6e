"""The `recorder` node in a real graph: a separate process (test/support/bag_traffic.py) publishes 1 kHz
joint states, camera images, a latched custom-type plan and a best-effort stream; the bag is read
back with rosbags and compared with what was sent."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from pbd_grasp.bag import BagReader, MetadataError, open_checked, recover
from pbd_grasp.ros.cell_node import parse_published

TRAFFIC = str(Path(__file__).parents[1] / "support" / "bag_traffic.py")


def run_traffic(duration_s: float, *topics: str) -> dict[str, int]:
    """Publish test traffic (all topics, or `topics`) in its own process; returns {topic: messages sent}."""
    done = subprocess.run([sys.executable, TRAFFIC, "--duration-s", str(duration_s),
                           *(["--topics", *topics] if topics else [])],
                          capture_output=True, text=True, timeout=90)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def read_back(bag: Path) -> dict[str, list]:
    """{topic: [deserialized message, ...]} as the independent reader rosbags sees the bag."""
    messages: dict[str, list] = {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            messages.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    return messages


def test_records_every_message_at_1khz_with_images_and_finishes_on_sigterm(tmp_path, launcher):
    bag = tmp_path / "bag"
    recorder = launcher.start("recorder", {"output": str(bag), "exclude_regex": "/test/excluded",
                                           "max_bag_size": 100_000})
    sent = run_traffic(3.0)  # its topics appear after the recorder started
    os.killpg(recorder.popen.pid, signal.SIGTERM)
    assert recorder.popen.wait(15) == 0, recorder.tail()

    got = read_back(bag)
    assert [int(m.position[0]) for m in got["/hand/joint_states"]] == list(range(sent["/hand/joint_states"]))
    assert [m.data[0] for m in got["/camera/image_raw"]] == [i % 256 for i in range(sent["/camera/image_raw"])]
    assert got["/camera/image_raw"][0].width == 640 and len(got["/camera/image_raw"][0].data) == 640 * 480 * 3
    assert [m.plan_id for m in got["/grasp/plan"]] == [str(i) for i in range(sent["/grasp/plan"])]
    assert len(got["/test/best_effort"]) >= 0.95 * sent["/test/best_effort"]  # best effort may drop a few
    assert "/test/excluded" not in got and "/rosout" in got

    assert len(list(bag.glob("*.mcap"))) >= 2, "max_bag_size must split the recording"
    offered = {t.name: t.offered_qos_profiles[0] for t in BagReader(bag).metadata.topics}
    assert offered["/grasp/plan"]["durability"] == "transient_local"
    assert offered["/test/best_effort"]["reliability"] == "best_effort"
    assert offered["/hand/joint_states"]["reliability"] == "reliable"
    final = recorder.tail(3)
    assert f"/hand/joint_states: {sent['/hand/joint_states']}" in final and "/camera/image_raw: " in final


def test_sigkilled_recording_is_recovered_up_to_the_last_chunk(tmp_path, launcher):
    bag = tmp_path / "bag"
    recorder = launcher.start("recorder", {"output": str(bag), "include_regex": "/hand/.*",
                                           "chunk_size": 32768})
    sent = run_traffic(1.5, "/hand/joint_states")["/hand/joint_states"]
    time.sleep(0.5)
    os.killpg(recorder.popen.pid, signal.SIGKILL)
    recorder.popen.wait(5)
    with pytest.raises(MetadataError, match="recover"):
        BagReader(bag)

    report = recover(bag)

    positions = [int(m.position[0]) for m in read_back(bag)["/hand/joint_states"]]
    assert positions == list(range(len(positions))), "the recovered messages are the recording's prefix"
    # JointState is ~110 bytes: a 32 KiB chunk holds < 300 of them, all a SIGKILL may lose.
    assert sent - 300 <= len(positions) <= sent and report.topic_counts["/hand/joint_states"] == len(positions)


def test_record_verb_takes_ros2_bag_options_and_stops_on_ctrl_c(tmp_path):
    bag = tmp_path / "cli_bag"
    record = subprocess.Popen(["pbd-grasp", "record", "-o", str(bag), "-e", r"/(hand|test)/[a-z_]+",
                               "-x", ".*excluded"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        sent = run_traffic(1.0, "/hand/joint_states", "/test/excluded")
    finally:
        os.killpg(record.pid, signal.SIGINT)
        output = record.communicate(timeout=15)[0]
    assert record.returncode == 0, output
    got = read_back(bag)
    assert set(got) == {"/hand/joint_states"}, "-e selects by whole-name regex, -x wins"
    assert len(got["/hand/joint_states"]) == sent["/hand/joint_states"]
    assert f"/hand/joint_states: {sent['/hand/joint_states']}" in output


def test_a_recorder_started_before_a_grasp_records_the_whole_episode(tmp_path, launcher, ros_env):
    """`pbd-grasp grasp` starts new node processes and, at once, the episode; a recorder that polls the
    graph (here every second) must still get every message of the episode, from its first tick."""
    bag = tmp_path / "bag"
    recorder = launcher.start("recorder", {"output": str(bag), "exclude_regex": "/rosout|/parameter_events",
                                           "polling_interval_s": 1.0})
    grasp = subprocess.Popen(["pbd-grasp", "grasp", "--domain-id", str(ros_env["domain_id"]), "--json"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        stdout, stderr = grasp.communicate(timeout=300)
    finally:
        if grasp.poll() is None:  # SIGTERM: the verb stops the node processes it started
            grasp.terminate()
            grasp.communicate(timeout=30)
    assert grasp.returncode == 0, stdout + stderr
    logs = Path(json.loads(stdout)["logs"])
    os.killpg(recorder.popen.pid, signal.SIGTERM)
    assert recorder.popen.wait(15) == 0, recorder.tail()
    published = {}
    for node in ("hand_sim", "hybrid_controller"):
        published |= parse_published((logs / f"{node}.log").read_text())
    in_bag = {t: len(m) for t, m in read_back(bag).items()}
    for topic in ("/hand/joint_states", "/hand/tactile", "/clock", "/hand/effort_command", "/grasp/result"):
        assert in_bag.get(topic, 0) == published[topic], f"{topic}: {in_bag.get(topic, 0)} of {published[topic]}"


def start_traffic(duration_s: float, *topics: str) -> tuple[subprocess.Popen, float]:
    """test/support/bag_traffic.py started; returns it and the wall time [s since epoch] it began publishing."""
    traffic = subprocess.Popen([sys.executable, TRAFFIC, "--duration-s", str(duration_s), "--topics", *topics],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = traffic.stdout.readline()
    assert line.startswith("START "), line + traffic.stderr.read()
    return traffic, float(line.split()[1])


def test_sigkill_loses_at_most_the_last_second_whatever_the_chunk_size(tmp_path, launcher):
    bag = tmp_path / "bag"
    recorder = launcher.start("recorder", {"output": str(bag), "include_regex": "/hand/.*",
                                           "chunk_size": 64 << 20})  # a chunk would hold a minute of it
    traffic, started = start_traffic(6.0, "/hand/joint_states")
    time.sleep(max(0.0, started + 3.0 - time.time()))
    os.killpg(recorder.popen.pid, signal.SIGKILL)  # 3 s into the stream: ~3000 messages sent
    killed_after_s = time.time() - started
    recorder.popen.wait(5)
    traffic.kill()
    traffic.communicate()

    report = recover(bag)

    positions = [int(m.position[0]) for m in read_back(bag)["/hand/joint_states"]]
    assert positions == list(range(len(positions))), "the recovered messages are the recording's prefix"
    assert len(positions) >= (killed_after_s - 1.0) * 1000, f"{len(positions)} messages after {killed_after_s:.2f} s"
    assert report.topic_counts["/hand/joint_states"] == len(positions)


def test_log_times_never_decrease_in_the_file_with_bursts_on_several_topics(tmp_path, launcher):
    from mcap.reader import make_reader

    bag = tmp_path / "bag"
    recorder = launcher.start("recorder", {"output": str(bag), "include_regex": "/(hand|camera|test)/.*"})
    sent = run_traffic(2.0, "/hand/joint_states", "/camera/image_raw", "/test/best_effort")
    os.killpg(recorder.popen.pid, signal.SIGTERM)
    assert recorder.popen.wait(15) == 0, recorder.tail()
    with open(bag / "bag_0.mcap", "rb") as f:  # in file order, as `mcap doctor` checks
        messages = [(m.log_time, m.publish_time, c.topic)
                    for _, c, m in make_reader(f).iter_messages(log_time_order=False)]
    log_times = [t for t, _, _ in messages]
    behind = sum(b < a for a, b in zip(log_times, log_times[1:]))
    assert behind == 0, f"{behind} messages written with a log time before the one written before them"
    counts = {t: sum(1 for _, _, topic in messages if topic == t) for t in sent}
    assert counts["/hand/joint_states"] == sent["/hand/joint_states"] and len(set(counts.values())) == 3
    assert all(p <= t for t, p, _ in messages), "publish time (the source stamp) precedes the receive time"
    assert "came later than newer ones" not in recorder.tail(5)


def test_a_full_disk_stops_the_recorder_with_an_error_and_a_readable_bag(small_disk, launcher):
    bag = small_disk / "bag"
    recorder = launcher.start("recorder", {"output": str(bag), "include_regex": "/test/noise",
                                           "chunk_size": 200_000})
    traffic, _ = start_traffic(5.0, "/test/noise")  # 3 MB/s of random bytes onto a 2 MiB disk
    code = recorder.popen.wait(30)
    traffic.kill()
    traffic.communicate()
    log = recorder.tail(5)
    assert code == 1, log
    assert "No space left on device" in log and "metadata.yaml written" in log, log
    kept = int(log.split("the bag holds the ")[1].split()[0])
    assert kept > 0 and open_checked(bag).validate() == {"/test/noise": kept}
    assert len(read_back(bag)["/test/noise"]) == kept, "rosbags reads what fit"
    assert "Traceback" not in (small_disk.parent / "node_logs" / "recorder.log").read_text()
