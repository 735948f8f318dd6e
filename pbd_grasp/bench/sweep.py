"""Grasp-sweep speed: one 5-s dynamic grasp on one core, the 1,377 dynamic sweep, the 8,262 kinematic precision sweep.

Goals: <= 0.15 s wall per 5-s dynamic grasp on one core (the paper needed 120 s), the full
1,377-approach dynamic sweep <= 90 s and the 8,262-attempt kinematic precision sweep <= 60 s on this
2-core machine. Sweeps write a fresh temporary database (nothing is skipped). The machine is shared:
each timed grasp also reports its CPU time (the thread's, so time lost to other tenants is not
counted) and the 1-min load average is printed with the numbers.
"""
from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from pbd_grasp import approaches, sweep
from pbd_grasp.cli import _args
from pbd_grasp.parameters import load_node_params
from pbd_grasp.vocabulary import BARRETT_GRASPS, DYNAMIC, FAILED, FORCE_CLOSURE, KINEMATIC, OBJECTS, POWER, PRECISION

GOALS = {"dynamic_grasp_wall_s": 0.15, "dynamic_sweep_wall_s": 90.0,
         "kinematic_precision_sweep_wall_s": 60.0}


def add_arguments(parser) -> None:
    parser.add_argument("--object", default="rice_box", choices=OBJECTS)
    parser.add_argument("--variant", default="detailed", choices=("primitive", "detailed"))
    parser.add_argument("--dynamic-grasp", default="two_finger_thumb", choices=BARRETT_GRASPS,
                        help="grasp of the dynamic sweep (the paper's rice-box fingertip grasp)")
    parser.add_argument("--precision-grasp", default="two_finger_thumb", choices=BARRETT_GRASPS)
    parser.add_argument("--workers", type=_args.workers, default=2)
    parser.add_argument("--single", type=_args.count(1, 10_000), default=10, help="dynamic grasps timed on one core")
    parser.add_argument("--grid", type=_args.count(1, 1000), nargs=3, default=None, metavar=("N_THETA", "N_PHI",
                        "N_PSI"),
                        help="sweep grid (default config/experience.yaml: 9 17 9)")
    parser.add_argument("--skip-sweeps", action="store_true", help="only the one-core timing")


def _jobs(args, settings, grasp: str, mode: str) -> list[sweep.GraspJob]:
    n = args.grid or (settings["n_theta"], settings["n_phi"], settings["n_psi"])
    grid = approaches.spherical_grid(*n, theta_range_rad=tuple(settings["theta_range_rad"]),
                                     standoff_m=float(settings["standoff_m"]))
    return sweep.learn_jobs(args.object, grasp, mode, args.variant, grid, settings)


def _timed_sweep(jobs, workers: int, progress: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        report = sweep.run_sweep(jobs, Path(tmp) / "bench.sqlite", workers=workers,
                                 progress=progress, desc="bench")
    attempts = sum(report.counts.values())
    return {"jobs": report.jobs, "attempts": attempts, "wall_time_s": round(report.wall_time_s, 2),
            "attempts_per_s": round(attempts / report.wall_time_s, 1), "counts": report.counts}


def run(args) -> dict:
    settings = load_node_params("experience")
    progress = not args.json
    dynamic = _jobs(args, settings, args.dynamic_grasp, DYNAMIC)
    # One core: the approaches that reach the hand controller (not discarded), timed in-process.
    timed, walls, cpus = [], [], []
    load_start = os.getloadavg()[0]
    sweep.run_job(dynamic[len(dynamic) // 2])  # warm-up: model compile, imports
    for job in dynamic[len(dynamic) // 3:]:
        start, cpu = time.perf_counter(), time.thread_time()
        rows = sweep.run_job(job)
        if rows[0]["outcome"] in (FORCE_CLOSURE, FAILED):
            walls.append(time.perf_counter() - start)
            cpus.append(time.thread_time() - cpu)
            timed.append(rows[0]["sim_time_s"])
        if len(walls) >= args.single:
            break
    result = {"object": args.object, "variant": args.variant, "workers": args.workers,
              "goals": GOALS,
              "dynamic_grasp": {"grasp": args.dynamic_grasp, "n": len(walls),
                                "wall_time_s_median": round(statistics.median(walls), 4) if walls else None,
                                "wall_time_s_max": round(max(walls), 4) if walls else None,
                                "cpu_time_s_median": round(statistics.median(cpus), 4) if cpus else None,
                                "load_avg_1min": [round(load_start, 2), round(os.getloadavg()[0], 2)],
                                "sim_time_s": round(statistics.mean(timed), 3) if timed else None}}
    if not args.skip_sweeps:
        result["dynamic_sweep"] = dict(grasp=args.dynamic_grasp,
                                       load_avg_1min_start=round(os.getloadavg()[0], 2),
                                       **_timed_sweep(dynamic, args.workers, progress))
        strategy = sweep.barrett_scheme(args.precision_grasp).strategy
        precision = _jobs(args, settings, args.precision_grasp, KINEMATIC)
        result["kinematic_precision_sweep"] = dict(
            grasp=args.precision_grasp, strategy=strategy,
            load_avg_1min_start=round(os.getloadavg()[0], 2),
            **_timed_sweep(precision, args.workers, progress))
        if strategy != PRECISION:
            result["kinematic_precision_sweep"]["note"] = f"{args.precision_grasp} is a {POWER} grasp"
    result["load_avg_1min_end"] = round(os.getloadavg()[0], 2)
    return result
