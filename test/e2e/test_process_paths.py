"""Every command that starts node processes stops every one of them on every way out: a signal (SIGTERM,
SIGHUP, SIGINT), a timeout, a node that dies or is stopped, another cell on the domain. The recorder
is stopped last and its bag finished; what went wrong is named at once."""
from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
from command import Command, assert_all_stopped, nodes_of

from pbd_grasp.bag import read_metadata
from pbd_grasp.infra.procfs import children
from pbd_grasp.infra.resources import share_path
from pbd_grasp.viz.demo_outputs import topic_counts


def demo_teaching(tmp_path: Path) -> tuple[Command, dict[int, str]]:
    """A `pbd-grasp demo` whose teacher is demonstrating, and its 7 node processes {pid: command}."""
    demo = Command("demo", "--out", str(tmp_path / "run"))
    demo.wait_for_line("[3/6]")
    return demo, nodes_of(demo, 7)


def assert_finished_bag(bag: Path) -> None:
    assert (bag / "metadata.yaml").is_file()
    assert read_metadata(bag).message_count == sum(topic_counts(bag).values()) > 0


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_ends_the_demo_with_every_node_stopped_and_the_bag_finished(tmp_path, ros_env, sig):
    demo, nodes = demo_teaching(tmp_path)
    demo.process.send_signal(sig)
    assert demo.finish() == 128 + sig
    assert f"stopped by {signal.Signals(sig).name}" in demo.text("err") and "Traceback" not in demo.text()
    assert_all_stopped(nodes)
    assert_finished_bag(tmp_path / "run" / "bag")


def test_a_demo_killed_with_sigkill_leaves_no_node_running_and_a_finished_bag(tmp_path, ros_env):
    demo, nodes = demo_teaching(tmp_path)
    # isolated like `grasp` by default: not the environment's domain, localhost-only discovery
    for pid in nodes:
        env = dict(item.split("=", 1) for item in Path(f"/proc/{pid}/environ").read_text().split("\0") if "=" in item)
        assert env["ROS_DOMAIN_ID"] != str(ros_env["domain_id"]) and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
        assert f"ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']} (localhost)" in demo.text("out")
    demo.process.kill()  # nothing of the command runs any more: the nodes learn it from the kernel
    assert demo.finish() == -signal.SIGKILL
    assert_all_stopped(nodes, 20.0)  # each node stops as on Ctrl-C: the recorder finishes its bag
    assert_finished_bag(tmp_path / "run" / "bag")


def test_a_node_killed_mid_run_is_named_within_a_second(tmp_path, ros_env):
    demo, nodes = demo_teaching(tmp_path)  # the classifier is needed now
    victim = next(pid for pid, cmd in nodes.items() if "grasp_classifier" in cmd)
    os.kill(victim, signal.SIGKILL)
    killed_at = time.monotonic()
    named_at = demo.wait_for_line("pbd-grasp demo: node 'grasp_classifier' exited", 30.0)
    assert demo.finish() == 3
    assert named_at - killed_at < 1.0, f"named {named_at - killed_at:.2f} s after the kill"
    assert_all_stopped(nodes)
    assert_finished_bag(tmp_path / "run" / "bag")


def test_a_stopped_recorder_is_named_and_its_bag_is_still_finished(tmp_path, ros_env):
    demo, nodes = demo_teaching(tmp_path)
    os.kill(next(pid for pid, cmd in nodes.items() if "recorder" in cmd), signal.SIGSTOP)
    demo.wait_for_line("pbd-grasp demo: node 'recorder' hangs", 30.0)
    assert demo.finish() == 3
    assert_all_stopped(nodes)
    assert_finished_bag(tmp_path / "run" / "bag")  # SIGCONT before the stop: it could finish the file


def test_another_cell_on_the_domain_is_refused_naming_it(launch_node, tmp_path, ros_env):
    launch_node("hand_sim", {"camera_rate_hz": 0.0}, services=["/hand_sim/reset_scene"])
    demo = Command("demo", "--out", str(tmp_path / "run"), "--domain-id", str(ros_env["domain_id"]))
    assert demo.finish(60.0) == 2, demo.text()
    assert "another cell runs on ROS_DOMAIN_ID=" in demo.text("err") and "hand_sim" in demo.text("err")
    assert not (tmp_path / "run" / "bag").exists() and not children(demo.process.pid)


def test_sighup_ends_a_grasp_and_sigterm_a_replay_with_their_nodes_stopped(tmp_path, ros_env):
    grasp = Command("grasp", "--duration", "60", "--realtime")
    grasp.wait_for_line("grasp: started")
    nodes = nodes_of(grasp, 2)
    time.sleep(3.0)  # into the episode
    grasp.process.send_signal(signal.SIGHUP)
    assert grasp.finish() == 128 + signal.SIGHUP and "stopped by SIGHUP" in grasp.text("err")
    assert_all_stopped(nodes)

    replay = Command("replay", str(share_path("bags") / "tripod"), "--out", str(tmp_path / "replay"))
    replay.wait_for_line("replay: recognition nodes up")
    time.sleep(1.0)  # the player plays
    nodes = children(replay.process.pid)
    assert len(nodes) == 4
    replay.process.send_signal(signal.SIGTERM)
    assert replay.finish() == 128 + signal.SIGTERM and "stopped by SIGTERM" in replay.text("err")
    assert_all_stopped(nodes)


def test_a_grasp_that_times_out_stops_its_nodes(tmp_path, ros_env):
    grasp = Command("grasp", "--duration", "60", "--realtime", "--timeout", "2")
    grasp.wait_for_line("grasp: started")
    nodes = nodes_of(grasp, 2)
    assert grasp.finish() == 2
    assert "result of grasp 'grasp_rice_box_wrap_" in grasp.text("err") and "nothing within 2 s" in grasp.text("err")
    assert "logs kept in" in grasp.text("err")  # a grasp that did not reach force closure keeps its logs
    assert_all_stopped(nodes)


def test_a_remote_node_that_dies_ends_the_grasp_naming_it(tmp_path, ros_env):
    """hand_sim on "another host" (a `pbd-grasp nodes robot` process on the same domain) SIGKILLed into the
    episode: `grasp --external robot` stops within its discovery lease naming the node, not after its 300-s
    timeout."""
    remote = Command("nodes", "robot", "--logs", str(tmp_path / "remote"))
    try:
        remote.wait_for_line("nodes: hand_sim, hybrid_controller up")
        grasp = Command("grasp", "--external", "robot", "--duration", "120")
        grasp.wait_for_line("grasp: started")
        time.sleep(3.0)  # into the episode
        sim = next(pid for pid, cmd in children(remote.process.pid).items() if "hand_sim" in cmd)
        killed_at = time.monotonic()
        os.kill(sim, signal.SIGKILL)
        assert grasp.finish(90) == 3, grasp.text()
        assert "(on another host) left the ROS graph" in grasp.text("err") and "Traceback" not in grasp.text()
        assert time.monotonic() - killed_at < 45.0
    finally:
        remote.process.send_signal(signal.SIGINT)
        remote.finish(60)
