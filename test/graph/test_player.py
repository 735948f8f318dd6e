"""The `player` node in a real graph: a probe node in the test process receives what it plays
from a sample bag (1 s of 200 Hz joint states, 2 images, a latched custom-type plan, and a topic
of a type installed nowhere)."""
from __future__ import annotations

import signal
import statistics
import subprocess
import time

import pytest
from bag_samples import T0, chunk_offsets, write_sample  # noqa: E402
from pbd_grasp_msgs.msg import GraspPlan
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState

PERIOD_NS = 5_000_000  # joint states at 200 Hz
N = 200  # 1 s
DEEP = 100_000  # keep-last depth that holds a looping run whole [messages] (the player's maximum)


@pytest.fixture(scope="module")
def sample_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("player") / "sample"
    write_sample(path, n_joint=N, joint_period_ns=PERIOD_NS, unknown_type=True)
    return path


class Probe:
    """Subscribes in the test process; ``got[topic]`` = [(publish time [ns since epoch], message)].

    The publish (source) time is stamped by DDS in the player when it publishes, so it measures
    the player's timing, not how fast this process happens to take the messages."""

    def __init__(self, node, depth: int = 1000):
        self.node, self.got = node, {}
        reliable = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for cls, topic, qos in ((JointState, "/hand/joint_states", reliable), (Image, "/camera/image_raw", reliable),
                                (GraspPlan, "/grasp/plan", latched), (Clock, "/clock", reliable)):
            node.create_subscription(cls, topic, lambda m, info, t=topic: self.got.setdefault(t, []).append(
                (info["source_timestamp"], m)), qos)
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)

    def spin_until(self, done, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while not done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)
        # take what is already on its way: until 0.3 s of silence (at most 5 s: a looping player never stops)
        quiet_until, give_up = time.monotonic() + 0.3, time.monotonic() + 5.0
        while time.monotonic() < min(quiet_until, give_up):
            before = sum(map(len, self.got.values()))
            self.executor.spin_once(timeout_sec=0.01)
            if sum(map(len, self.got.values())) != before:
                quiet_until = time.monotonic() + 0.3

    def positions(self) -> list[int]:
        return [int(m.position[0]) for _, m in self.got.get("/hand/joint_states", [])]


def test_plays_with_original_timing_at_rate_and_skips_unknown_types(sample_bag, launcher, rclpy_node):
    probe = Probe(rclpy_node)
    player = launcher.start("player", {"bag": str(sample_bag), "rate": 2.0, "wait_for_subscribers_s": 20.0})
    probe.spin_until(lambda: player.popen.poll() is not None, 60)

    assert player.popen.returncode == 0, player.tail()
    assert probe.positions() == list(range(N)), player.tail()
    arrivals = [t for t, _ in probe.got["/hand/joint_states"]]  # publish times
    expected_s = (N - 1) * PERIOD_NS / 2.0 / 1e9  # at rate 2
    assert expected_s - 0.03 <= (arrivals[-1] - arrivals[0]) / 1e9 <= expected_s + 0.3
    gap_ms = statistics.median(b - a for a, b in zip(arrivals, arrivals[1:])) / 1e6
    assert 1.25 <= gap_ms <= 3.75, "5 ms apart in the bag, 2.5 ms at rate 2 (not 5, not 0)"
    assert [m.plan_id for _, m in probe.got["/grasp/plan"]] == ["0"]
    assert len(probe.got["/camera/image_raw"]) == 2 and probe.got["/camera/image_raw"][0][1].width == 640
    log = player.tail(20)
    assert "skipping /unknown/type" in log and "nonexistent_msgs/msg/Foo" in log


def test_start_offset_topic_filter_and_clock(sample_bag, launcher, rclpy_node):
    probe = Probe(rclpy_node)
    player = launcher.start("player", {"bag": str(sample_bag), "topics": ["/hand/joint_states"],
                                       "start_offset_s": 0.5, "clock_hz": 100.0, "wait_for_subscribers_s": 20.0})
    probe.spin_until(lambda: player.popen.poll() is not None, 60)

    assert player.popen.returncode == 0, player.tail()
    assert probe.positions() == list(range(N // 2, N)), "messages from 0.5 s on"
    assert "/grasp/plan" not in probe.got and "/camera/image_raw" not in probe.got
    clock_ns = [m.clock.sec * 1_000_000_000 + m.clock.nanosec for _, m in probe.got["/clock"]]
    assert len(clock_ns) >= 20 and clock_ns == sorted(clock_ns)
    assert T0 + 0.5e9 <= clock_ns[0] and clock_ns[-1] <= T0 + N * PERIOD_NS + 0.1e9, "bag time, not wall time"


def test_loop_until_sigint(sample_bag, launcher, rclpy_node):
    # Keep-last queues deep enough for the whole run on both sides: the player loops on while this
    # process's Python reader (one message per spin) falls behind on a loaded machine, and a reliable
    # keep-last writer overwrites what a reader has not taken (seen: 14,926 played before the probe had
    # 600, 23 in a row lost with the default 1,000). What the test checks is the looping, in order.
    probe = Probe(rclpy_node, depth=DEEP)
    player = launcher.start("player", {"bag": str(sample_bag), "topics": ["/hand/joint_states"], "loop": True,
                                       "rate": 2.0, "wait_for_subscribers_s": 20.0, "queue_depth": DEEP})
    probe.spin_until(lambda: len(probe.positions()) >= 3 * N, 60)
    player.popen.send_signal(signal.SIGINT)
    assert player.popen.wait(10) == 0, player.tail()
    positions = probe.positions()
    assert positions[: 3 * N] == list(range(N)) * 3


@pytest.mark.parametrize("damage", ["truncated", "corrupted"])
def test_damaged_bag_is_a_clear_error_from_the_cli(tmp_path, damage):
    write_sample(tmp_path / "bad", n_joint=N, joint_period_ns=PERIOD_NS, chunk_size=4096)
    path = tmp_path / "bad" / "bad_0.mcap"
    offset = chunk_offsets(path)[2]
    data = bytearray(path.read_bytes())
    if damage == "truncated":
        del data[offset + 100:]
    else:
        data[offset + 100: offset + 164] = bytes(64)
    path.write_bytes(bytes(data))
    start = time.monotonic()
    done = subprocess.run(["pbd-grasp", "play", str(tmp_path / "bad")], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert time.monotonic() - start < 30
    output = done.stdout + done.stderr
    assert f"bad_0.mcap: file is {damage}" in output or f"bad_0.mcap: {damage}" in output, output
    assert f"at byte {offset})" in output, output
