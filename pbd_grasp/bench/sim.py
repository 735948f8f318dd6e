"""Simulator speed: 1 ms steps/s of hand + object with contacts and the hybrid control law (numpy
arrays in and out) called every step, and kinematic closes/s (place_hand + kinematic_close +
quality), on one core.

Goal: >= 30k steps/s. The scene is the bottle wrapped from the side (the fingers press on
it under the 5 N force set-point) and the orange precision-disc grasp from above, all five objects on
the table. Each dynamic case runs `--repeats` fresh grasps of `--steps` steps and reports the median
rate; `mj_step_only_steps_per_s` is the physics alone in the same grasps (MuJoCo's own step timer:
the floor any wrapper sits on) and `overhead_us_per_step` the rest (control law, HandState, step
wrapper). The machine is shared: the 1-min load average is printed with the numbers.
"""
from __future__ import annotations

import os
import statistics
import time
from typing import TYPE_CHECKING

import numpy as np

from pbd_grasp.control import DEFAULT_LAW, LawRunner, Setpoints
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.learning.execution import make_controller
from pbd_grasp.parameters.hybrid_controller import configured_law
from pbd_grasp.vocabulary import PLACED, Approach, ObjectPlacement, TablePose

if TYPE_CHECKING:
    from pbd_grasp.sim import HandSimulator

GOAL_STEPS_PER_S = 30_000
SCENE = {"rice_box": (-0.25, 0.12, 0.3), "zip_disc_box": (0.05, 0.25, -0.4), "mug": (0.28, 0.15, 1.2),
         "bottle": (0.0, -0.1, 0.0), "orange": (0.30, -0.15, 0.0)}
CASES = {  # target: (approach, preshape [rad])
    "bottle": (Approach(np.pi / 2, np.pi / 2, 0.0, 0.25), np.zeros(4)),
    "orange": (Approach(0.0, 0.0, 0.0, 0.25), np.array([np.pi / 3, 0.0, 0.0, 0.0])),
}


def add_arguments(parser) -> None:
    parser.add_argument("--steps", type=_args.count(1, 10_000_000), default=5000,
                        help="steps per dynamic case (one 5-s grasp)")
    parser.add_argument("--repeats", type=_args.count(1, 1000), default=3,
                        help="fresh grasps per dynamic case (median)")
    parser.add_argument("--closes", type=_args.count(1, 100_000), default=100, help="kinematic closes per case")
    parser.add_argument("--variant", default="primitive", choices=("primitive", "detailed"))


def _simulator(target: str, variant: str) -> HandSimulator:
    from pbd_grasp.sim import HandSimulator

    objects = [ObjectPlacement(n, TablePose(*p)) for n, p in SCENE.items()]
    return HandSimulator(objects, variant, target)


def _placed(target: str, variant: str) -> HandSimulator:
    approach, preshape = CASES[target]
    sim = _simulator(target, variant)
    if sim.place_hand(approach, preshape) != PLACED:
        raise RuntimeError(f"bench approach on {target} was discarded")
    return sim


def _grasp(sim: HandSimulator, controller: LawRunner, steps: int) -> tuple[float, float]:
    import mujoco

    """Run `steps` controlled steps; (wall time [s], of which inside mj_step [s] by MuJoCo's timer)."""
    timer = sim.data.timer[mujoco.mjtTimer.mjTIMER_STEP]
    timer.duration = 0.0
    state = sim.state()
    start = time.perf_counter()
    for _ in range(steps):
        state = sim.step(controller.update(state.q_rad, state.tactile_n, state.time_s))
    return time.perf_counter() - start, float(timer.duration)


def run(args) -> dict:
    result = {"variant": args.variant, "repeats": args.repeats,
              "load_avg_1min_start": round(os.getloadavg()[0], 2)}
    controller = make_controller(DEFAULT_LAW, configured_law(DEFAULT_LAW))
    rates, closes = [], []
    for target, (approach, preshape) in CASES.items():
        walls, physics = [], []
        for _ in range(args.repeats):
            sim = _placed(target, args.variant)
            controller.reset(Setpoints(spread_rad=float(preshape[0])))
            wall, in_step = _grasp(sim, controller, args.steps)
            walls.append(wall)
            physics.append(in_step)
        rates.append(args.steps / statistics.median(walls))
        result[f"{target}_steps_per_s"] = round(rates[-1])
        result[f"{target}_mj_step_only_steps_per_s"] = round(args.steps / statistics.median(physics))
        result[f"{target}_overhead_us_per_step"] = round(
            statistics.median((w - p) / args.steps * 1e6 for w, p in zip(walls, physics)), 2)
        result[f"{target}_contacts_at_end"] = int(sim.data.ncon)
        result[f"{target}_outcome"] = sim.evaluate().outcome
        result[f"{target}_diverged"] = sim.diverged

        sim = _simulator(target, args.variant)
        start = time.perf_counter()
        for i in range(args.closes):
            psi = 2 * np.pi * i / args.closes
            a = Approach(approach.theta, approach.phi, psi, approach.standoff)
            if sim.place_hand(a, preshape) == PLACED:
                sim.kinematic_close(preshape)
        closes.append(args.closes / (time.perf_counter() - start))
        result[f"{target}_kinematic_closes_per_s"] = round(closes[-1], 1)
    result["steps_per_s"] = round(min(rates))
    result["kinematic_closes_per_s"] = round(min(closes), 1)
    result["steps_per_s_goal"] = GOAL_STEPS_PER_S
    result["steps_per_s_met"] = result["steps_per_s"] >= GOAL_STEPS_PER_S
    result["load_avg_1min_end"] = round(os.getloadavg()[0], 2)
    return result
