"""--params-file as a user gives it: a changed parameter takes effect in the started node (its status in the
bag) and in a sweep (its rows); a bad file is refused with exit 2 naming the parameter, before anything runs."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from pbd_grasp.viz.demo_outputs import open_bag


def pbd_grasp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pbd_grasp.cli", *args], capture_output=True, text=True,
                          timeout=600, env=dict(os.environ))


def test_a_controller_parameter_of_the_file_takes_effect_in_the_grasp(tmp_path):
    # a plan without a force set-point (--force 0) is held at the controller's default_force_setpoint_n
    mine = tmp_path / "my.yaml"
    mine.write_text("hybrid_controller:\n  ros__parameters:\n    default_force_setpoint_n: 3.5\n")
    bag = tmp_path / "bag"
    done = pbd_grasp("grasp", "--object", "rice_box", "--grasp", "wrap", "--force", "0", "--params-file", str(mine),
                     "--bag", str(bag), "--json")
    assert done.returncode in (0, 1), done.stdout + done.stderr
    out = json.loads(done.stdout)
    with open_bag(bag) as reader:
        wanted = [c for c in reader.connections if c.topic == "/controller/status"]
        status = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=wanted)]
    episode = [s for s in status if s.plan_id == out["plan_id"]]
    assert episode and episode[-1].force_setpoint == pytest.approx(3.5)  # config/hybrid_controller.yaml: 5.0
    assert out["controller"]["force_setpoint_n"] == pytest.approx(3.5)


def test_a_simulator_setting_of_the_file_takes_effect_in_a_sweep(tmp_path):
    near = tmp_path / "near.yaml"
    near.write_text("hand_sim:\n  ros__parameters:\n    reach_m: 0.2\n")  # an arm that reaches nothing
    runs = {}
    for name, extra in (("default", ()), ("near", ("--params-file", str(near)))):
        done = pbd_grasp("learn", "--object", "rice_box", "--grasp", "wrap", "--mode", "kinematic", "--generator",
                         "random", "--count", "3", "--db", str(tmp_path / "experience.sqlite"), "--workers", "1",
                         "--no-progress", "--json", *extra)
        assert done.returncode == 0, done.stdout + done.stderr
        runs[name] = json.loads(done.stdout)
    assert runs["near"]["ran"] == 3 and runs["near"]["skipped"] == 0  # other settings: other jobs, none reused
    assert runs["near"]["counts"]["discarded_reach"] == 3
    assert runs["default"]["counts"]["discarded_reach"] < 3


@pytest.mark.parametrize("verb", [("demo",), ("grasp",), ("learn", "--object", "rice_box", "--grasp", "wrap"),
                                  ("bench", "sweep")])
def test_an_out_of_range_value_is_refused_naming_it(tmp_path, verb):
    bad = tmp_path / "bad.yaml"
    bad.write_text("hand_sim:\n  ros__parameters:\n    reach_m: -1.0\n")
    done = pbd_grasp(*verb, "--params-file", str(bad), *(("--out", str(tmp_path / "out")) if verb == ("demo",) else ()))
    assert done.returncode == 2
    assert f"--params-file {bad}: hand_sim: parameter 'reach_m' must be > 0, got -1" in done.stderr
    assert not (tmp_path / "out" / "logs").exists()  # refused before any node started
