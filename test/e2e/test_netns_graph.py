"""The node graph across hosts: two network namespaces joined by a veth pair stand for two machines, each
with its own address and multicast discovery (no localhost-only setting). `pbd-grasp nodes` runs one side
in one namespace, `pbd-grasp grasp --remote` / `pbd-grasp demo --remote` the other side in the other: the
1 kHz lockstep grasp reaches force closure over the veth. Skipped where namespaces cannot be made (no
privilege)."""
import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from pbd_grasp.infra.procfs import children, program

GRASP = ("grasp", "--object", "rice_box", "--grasp", "wrap", "--approach", "1.5708", "0", "0",
         "--preshape", "0", "0", "0", "0", "--gains", "0", "0", "0", "0", "--json")


def ip(*args, ns=None, check=True):
    command = ["ip", *(("netns", "exec", ns, "ip") if ns else ()), *args]
    return subprocess.run(command, capture_output=True, text=True, check=check)


class Host:
    """One network namespace: name, veth interface and address."""

    def __init__(self, ns, veth, address):
        self.ns, self.veth, self.address = ns, veth, address

    def counter(self, name):
        """A statistics counter of the veth (rx_packets, tx_bytes, ...) as the namespace sees it."""
        done = subprocess.run(["ip", "netns", "exec", self.ns, "cat", f"/sys/class/net/{self.veth}/statistics/{name}"],
                              capture_output=True, text=True, check=True)
        return int(done.stdout)


@pytest.fixture
def two_hosts(ros_env, tmp_path):
    """Namespaces A (10.229.N.1/24) and B (.2/24) joined by a veth pair, lo up in both; the processes the
    test starts there (`start`) and both namespaces (which takes the veth along) are removed at the end."""
    if shutil.which("ip") is None:
        pytest.skip("no `ip` command (iproute2) to create network namespaces")
    tag = os.getpid() % 100_000
    hosts = [Host(f"pbd{tag}{side}", f"pbd{tag}v{side}", f"10.229.{tag % 250}.{i}")
             for i, side in ((1, "a"), (2, "b"))]
    made = ip("netns", "add", hosts[0].ns, check=False)
    if made.returncode != 0:
        pytest.skip(f"cannot create a network namespace here: {made.stderr.strip()}")
    procs = []
    try:
        ip("netns", "add", hosts[1].ns)
        a, b = hosts
        ip("link", "add", a.veth, "netns", a.ns, "type", "veth", "peer", "name", b.veth, "netns", b.ns)
        for host in hosts:
            ip("addr", "add", f"{host.address}/24", "dev", host.veth, ns=host.ns)
            ip("link", "set", host.veth, "up", ns=host.ns)
            ip("link", "set", "lo", "up", ns=host.ns)
        # What a user sets on a real host: a shared ROS_DOMAIN_ID, discovery beyond localhost (the default).
        env = {k: v for k, v in os.environ.items() if k != "ROS_AUTOMATIC_DISCOVERY_RANGE"}
        env["ROS_DOMAIN_ID"] = str(ros_env["domain_id"])
        # What real hosts do not share but namespaces do: /dev/shm. Fast DDS names its shared-memory ports
        # after the participant's UDP ports, which each namespace hands out on its own, so participants in
        # A and B open the same shared-memory port and take each other's messages. UDP only, as between hosts.
        env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"

        def start(host, name, *args):
            """`pbd-grasp ARGS` in the namespace of `host`; stderr to <tmp>/<name>.err, stdout piped."""
            err = open(tmp_path / f"{name}.err", "w")
            # SIGINT at its default even when this test runs as a background job (which ignores it)
            proc = subprocess.Popen(["ip", "netns", "exec", host.ns, shutil.which("pbd-grasp"), *args],
                                    stdout=subprocess.PIPE, stderr=err, text=True, env=env, start_new_session=True,
                                    preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
            procs.append(proc)
            return proc

        yield hosts, start
    finally:
        for proc in procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10)
        for host in hosts:
            for pid in ip("netns", "pids", host.ns, check=False).stdout.split():
                os.kill(int(pid), signal.SIGKILL)
            ip("netns", "del", host.ns, check=False)


def wait_for_line(path: Path, text: str, proc, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while text not in path.read_text():
        assert proc.poll() is None, f"exited with {proc.returncode}: {path.read_text()[-2000:]}"
        assert time.monotonic() < deadline, f"no {text!r} within {timeout_s} s: {path.read_text()[-2000:]}"
        time.sleep(0.1)


def namespace_of(pid: int) -> str:
    return subprocess.run(["ip", "netns", "identify", str(pid)], capture_output=True, text=True).stdout.strip()


def stop(proc, timeout_s=30):
    """SIGINT, as Ctrl-C: `pbd-grasp nodes` stops its nodes and exits with 130."""
    os.killpg(proc.pid, signal.SIGINT)
    proc.communicate(timeout=timeout_s)
    return proc.returncode


def test_hand_sim_and_hybrid_controller_in_two_namespaces_grasp_to_force_closure(two_hosts, tmp_path):
    (a, b), start = two_hosts
    robot = start(b, "nodes", "nodes", "hybrid_controller", "--logs", str(tmp_path / "b_logs"))
    wait_for_line(tmp_path / "nodes.err", " of ROS_DOMAIN_ID=", robot, 60)
    controller = next(pid for pid, cmd in children(robot.pid).items() if program(cmd) == "hybrid_controller")
    assert namespace_of(controller) == b.ns
    sent = a.counter("tx_packets")
    grasp = start(a, "grasp", *GRASP, "--remote", "hybrid_controller", "--logs", str(tmp_path / "a_logs"))
    out, _ = grasp.communicate(timeout=240)
    err = (tmp_path / "grasp.err").read_text()
    assert grasp.returncode == 0, err[-3000:]
    result = json.loads(out.strip().splitlines()[-1])
    assert result["outcome"] == "force_closure" and result["epsilon_l1"] > 0.05
    assert result["sim_time_s"] == pytest.approx(5.0, abs=0.002)
    c = result["controller"]  # the remote controller's status, received over the veth
    assert c["ticks"] == 5000 and c["settled"] and not c["failed"]
    assert 4.5 <= c["pad_force_after_3s_n"][0] <= c["pad_force_after_3s_n"][1] <= 5.5
    # Every tick's state went from A to B and its command back over the veth (plus discovery and status).
    assert a.counter("tx_packets") - sent >= 5000 and a.counter("rx_packets") >= 5000
    assert "hybrid_controller not started here" in err and "--remote is now --external" in err
    logs = Path(result["logs"])
    assert logs == tmp_path / "a_logs"
    assert (logs / "hand_sim.log").is_file() and not (logs / "hybrid_controller.log").exists()
    print(f"lockstep over the veth: {5000 / result['wall_time_s']:.0f} steps/s, {result['tick_timeouts']} tick "
          f"timeouts, load {os.getloadavg()[0]:.1f}")
    assert stop(robot) == 130
    assert "PUBLISHED" in (tmp_path / "b_logs" / "hybrid_controller.log").read_text()


def test_the_demo_runs_the_teacher_side_in_one_namespace_and_the_robot_side_in_the_other(two_hosts, tmp_path):
    (a, b), start = two_hosts
    robot = start(b, "nodes", "nodes", "robot", "--logs", str(tmp_path / "b_logs"))
    wait_for_line(tmp_path / "nodes.err", " of ROS_DOMAIN_ID=", robot, 60)
    running = {program(cmd): pid for pid, cmd in children(robot.pid).items()}
    assert set(running) == {"hand_sim", "hybrid_controller"}
    assert {namespace_of(pid) for pid in running.values()} == {b.ns}
    demo = start(a, "demo", "demo", "--remote", "robot", "--out", str(tmp_path / "demo"), "--json")
    out, _ = demo.communicate(timeout=300)
    err = (tmp_path / "demo.err").read_text()
    assert demo.returncode == 0, err[-3000:]
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["success"] and summary["recognized_object"] == summary["object_name"]
    started_here = {p.stem for p in (tmp_path / "demo" / "logs").glob("*.log")}
    assert started_here == {"recorder", "glove", "grasp_classifier", "object_recognizer", "grasp_mapper"}
    # The recorder in A recorded the robot side's 1 kHz streams from B.
    counts = json.loads((tmp_path / "demo" / "topic_counts.json").read_text())
    assert counts["/hand/joint_states"] >= 5000 and counts["/hand/effort_command"] >= 5000
    assert stop(robot) == 130
