"""examples/commander_demo.py against the real robot side (hand_sim + hybrid_controller processes): the
first grasp ends canceled within a few ticks of the cancel, the second reaches force closure."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "commander_demo.py"
SIM = {"camera_rate_hz": 0.0, "object_names": ["rice_box"], "object_poses": [0.0, 0.0, 0.0]}


def test_the_commander_example_cancels_one_grasp_and_completes_another(launch_node, tmp_path):
    launch_node("hand_sim", SIM)
    launch_node("hybrid_controller")
    run = subprocess.run([sys.executable, str(EXAMPLE), "--cancel-at", "1.0"], capture_output=True, text=True,
                         timeout=300)
    print(run.stdout)
    assert run.returncode == 0, run.stdout + run.stderr
    feedback = [line for line in run.stdout.splitlines() if line.startswith("  t ")]
    # a line per 0.25 s of simulated time at most, from feedback <= 25 a second of wall time (in lockstep
    # every ~0.1 s of simulated time): at least 2 lines per simulated second, ~1 s canceled, 5 s completed
    assert len(feedback) >= 2 + 10, feedback
    canceled = re.search(r"grasp 1: canceled, outcome canceled after ([\d.]+) s, cancel took (\d+) ticks after the "
                         r"feedback of tick \d+ \(feedback every <= (\d+) ticks\)", run.stdout)
    # hand_sim ends the episode at the tick the cancel reaches it (the hand opened, outcome canceled); how
    # many ticks the lane ran while the cancel was on its way depends on the wall time of that trip (in
    # lockstep the lane runs 2-3 ticks per ms): at most a simulated half second here
    assert canceled, run.stdout
    received = re.search(r"canceled by the client at tick (\d+)\)", run.stdout)
    assert received and int(received[1]) == round(float(canceled[1]) * 1000), run.stdout
    assert 1.0 <= float(canceled[1]) < 1.5 and int(canceled[2]) <= 500, run.stdout
    done = re.search(r"grasp 2: succeeded, outcome force_closure, epsilon_l1 ([\d.]+)", run.stdout)
    assert done and float(done[1]) > 0.0, run.stdout
