"""Control laws from outside the repository tree, as a user installs and runs them: the example package
examples/my_control_law and deliberately broken laws (test/support/broken_law), installed with pip into
a temporary target on PYTHONPATH; one grasp each in the real node graph (hand_sim + hybrid_controller
processes, the bag read back with rosbags), a small sweep, and the refusals at start."""
from __future__ import annotations

import json
import os
import re
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
from plugins import BROKEN_LAWS, MY_LAW, install
from rosbags.highlevel import AnyReader

TIMEOUT_S = 600


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    """The environment that sees the installed plug-ins."""
    return install(tmp_path_factory.mktemp("plugins") / "site", MY_LAW, BROKEN_LAWS)


def cli(env, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pbd_grasp.cli", *args], capture_output=True, text=True,
                          timeout=TIMEOUT_S, env=env | {"ROS_DOMAIN_ID": os.environ["ROS_DOMAIN_ID"]})


def pad_forces(bag) -> np.ndarray:
    """(N, 3) pad forces of /hand/tactile [N] as rosbags reads the bag."""
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/hand/tactile"]
        return np.array([list(reader.deserialize(raw, c.msgtype).normal_force)
                         for c, _, raw in reader.messages(connections=conns)])


def efforts(bag) -> dict[int, list]:
    """tick -> every commanded torque (4,) [N m] of /hand/effort_command for it (a re-sent state is
    answered again)."""
    out: dict[int, list] = {}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/hand/effort_command"]
        for c, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, c.msgtype)
            out.setdefault(msg.tick, []).append(list(msg.effort))
    return out


def test_laws_lists_the_installed_ones_with_descriptions_and_a_broken_one_as_broken(env):
    done = cli(env, "laws", "--json", "--params")
    laws = json.loads(done.stdout)
    assert {"hybrid", "position", "my_law", "broken_nan"} <= set(laws)
    assert laws["my_law"]["description"].startswith("example: every pad") and laws["my_law"]["loads"]
    assert "my_law.pad_force_n" in laws["my_law"]["parameters"]
    assert "[N]" in laws["my_law"]["parameters"]["my_law.pad_force_n"]
    assert not laws["broken_import"]["loads"] and "fails to import: ModuleNotFoundError" in \
        laws["broken_import"]["description"]
    assert done.returncode == 1  # one installed law does not load


@pytest.mark.parametrize("law, why", [("nope", "no control law 'nope' is installed; installed: "),
                                      ("broken_import", "control law 'broken_import' (broken_law.missing:Nothing) "
                                                        "fails to import: ModuleNotFoundError")])
def test_a_law_not_installed_or_not_importable_is_refused_at_start_naming_the_installed_ones(env, law, why):
    for verb in (["grasp"], ["learn", "--object", "rice_box", "--grasp", "wrap", "--mode", "dynamic"],
                 ["bench", "sweep"], ["demo"]):
        done = cli(env, *verb, "--law", law)
        assert done.returncode == 2 and why in done.stderr and "hybrid, my_law, position" in done.stderr, \
            (verb, done.stderr)


@pytest.fixture(scope="module")
def grasps(env, tmp_path_factory):
    """One rice-box wrap in the node graph with the hybrid law and with the user's law, each recorded."""
    out = {}
    for law in ("hybrid", "my_law"):
        bag = tmp_path_factory.mktemp(law) / "bag"
        done = cli(env, "grasp", "--object", "rice_box", "--grasp", "wrap", "--law", law, "--bag", str(bag), "--json")
        assert done.returncode in (0, 1), done.stderr[-3000:]
        out[law] = (json.loads(done.stdout), bag)
    return out


def test_the_users_law_runs_in_the_node_graph_with_its_own_force_profile(grasps):
    (hybrid, hybrid_bag), (mine, my_bag) = grasps["hybrid"], grasps["my_law"]
    assert hybrid["outcome"] == "force_closure" and hybrid["controller"]["law"] == "hybrid"
    assert mine["controller"]["law"] == "my_law" and mine["outcome"] in ("force_closure", "failed")
    assert mine["controller"]["force_setpoint_n"] == pytest.approx(6.0)  # 3 pads x its pad_force_n 2 N
    hybrid_pads, my_pads = pad_forces(hybrid_bag), pad_forces(my_bag)
    assert len(hybrid_pads) >= 5000 and len(my_pads) >= 5000  # every 1 ms tick of the 5-s episode
    # the hybrid law holds the closure force 0.5 f1 + 0.5 f2 + f3 at 5 N; the user's law drives every pad
    # on its own toward 2 N (proportional, so a little below): another force profile
    late = slice(-1000, None)
    closure = lambda f: 0.5 * f[:, 0] + 0.5 * f[:, 1] + f[:, 2]  # noqa: E731
    assert abs(closure(hybrid_pads[late]).mean() - 5.0) < 0.5
    touching = my_pads[late][:, my_pads[late].mean(axis=0) > 0.1]
    assert touching.size and np.all(np.abs(touching.mean(axis=0) - 2.0) < 1.0)
    assert abs(closure(my_pads[late]).mean() - closure(hybrid_pads[late]).mean()) > 0.5


def test_a_small_sweep_with_the_users_law_beside_the_hybrid_laws_rows_in_one_database(env, tmp_path):
    db = tmp_path / "two_laws.sqlite"
    base = ["learn", "--object", "rice_box", "--grasp", "wrap", "--mode", "dynamic", "--grid", "1", "2", "1",
            "--db", str(db), "--workers", "0", "--json", "--no-progress"]
    runs = [json.loads(cli(env, *base, "--law", law).stdout) for law in ("hybrid", "my_law", "my_law")]
    assert [(r["ran"], r["skipped"]) for r in runs] == [(2, 0), (2, 0), (0, 2)]  # the second law's jobs ran
    with sqlite3.connect(db) as conn:
        laws = dict(conn.execute("SELECT law, COUNT(*) FROM attempts GROUP BY law"))
    assert len(laws) == 2 and laws[""] == 2 and [n for k, n in laws.items() if k.startswith("my_law:")] == [2]


def test_a_broken_law_stops_its_episode_safely_in_the_node_and_the_result_names_law_and_tick(env, tmp_path):
    """The other ways to break (raise, wrong shape, too slow) go the same way through the same runner:
    test/unit/test_laws.py, test/graph/test_control_laws_node.py."""
    bag = tmp_path / "bag"
    done = cli(env, "grasp", "--object", "rice_box", "--grasp", "wrap", "--law", "broken_nan", "--bag", str(bag),
               "--json")
    assert done.returncode in (0, 1), done.stderr[-3000:]  # the episode ended with a result: nothing wedged
    out = json.loads(done.stdout)
    assert out["controller"]["phase"] == "failed" and out["sim_time_s"] == pytest.approx(5.0, abs=0.002)
    failure = re.fullmatch(r"law 'broken_nan' returned NaN at tick (\d+)", out["controller"]["failure"])
    assert failure, out["controller"]["failure"]
    # the lane's tick: its 813th step, later by the states answered (with zeros) before the plan arrived
    broke = int(failure.group(1))
    sent = efforts(bag)
    assert sorted(sent) == list(range(5000))  # every tick answered
    before = [e for k in range(broke) for e in sent[k]]
    assert sum(e == [0.0, 0.3, 0.3, 0.3] for e in before) >= 812 and all(e in ([0.0, 0.3, 0.3, 0.3], [0.0] * 4)
                                                                       for e in before)  # it ran until it broke
    assert all(e == [0.0] * 4 for k in range(broke, 5000) for e in sent[k])  # then zero torques, never NaN
