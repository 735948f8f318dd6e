"""Grasp-sweep speed, with and without early stop: one dynamic grasp on one core, the 1,377 dynamic
sweep, the 8,262 kinematic precision sweep; and whether early stop decides as the 5-s episode does.

Goals: without early stop <= 0.15 s wall per 5-s dynamic grasp on one core (the paper needed 120 s),
the 1,377-approach dynamic sweep <= 90 s and the 8,262-attempt kinematic precision sweep <= 60 s on this
2-core machine; with early stop (pbd_grasp.learning.early_stop) a median dynamic grasp <= 0.05 s and the
dynamic sweep <= 25 s, deciding as the 5-s episode does: the same outcome in >= 99 % of the approaches
that ran, and the quality within 2 % where both are force closure (the rice-box fingertip sweep and
one wrap sweep; every disagreement is listed). Sweeps write fresh temporary databases (nothing is
skipped). The machine is shared: each timed grasp also reports its CPU time and the 1-min load
average is printed with the numbers.

Early stop against its own bound (each goal a key with its figure, and `<key>_goal`, `<key>_met`):
the early-stopped grasp's wall time over the MuJoCo-only time of its own simulated steps (`mj_step`
alone by MuJoCo's timer, in the same grasps) <= 1.3; the early-stopped dynamic sweep <= 0.7 x the
5-s sweep of the same run; the same outcome as the 5-s episode in >= 99 % of the approaches; the
quality within 2 % of the 5-s episode's in >= 97 % of the grasps force closure in both (what the 5-s
episode cut at 4.9 s meets); the worse of the two compared sweeps counts. --rule picks the rule.
"""
from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from pbd_grasp.control import registry
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.learning import sweep
from pbd_grasp.learning.early_stop import NAMED_RULES
from pbd_grasp.parameters import load_node_params
from pbd_grasp.planning import approaches, experience
from pbd_grasp.vocabulary import (
    BARRETT_GRASPS,
    DISCARDS,
    DYNAMIC,
    FAILED,
    FORCE_CLOSURE,
    KINEMATIC,
    OBJECTS,
    POWER,
    PRECISION,
)

DASK_RATIO_GOAL = 0.9  # Dask attempts/s over the process pool's on the same machine, the 1,377 dynamic sweep
OVERHEAD_TASKS = 500  # no-op tasks timed per executor
# Row columns that differ between two runs of the same jobs (the row id, the run's own timing).
VOLATILE = ("id", "wall_time_s", "created_at")
GOALS = {"dynamic_grasp_wall_s": 0.15, "dynamic_sweep_wall_s": 90.0, "kinematic_precision_sweep_wall_s": 60.0,
         "early_stop_dynamic_grasp_wall_s": 0.05, "early_stop_dynamic_sweep_wall_s": 25.0,
         "early_stop_outcome_agreement": 0.99, "early_stop_quality_tolerance": 0.02}
# early stop against its own bound: (goal, True if the figure must be at most the goal)
BOUND_GOALS = {"early_stop_grasp_over_mj_step": (1.3, True), "early_stop_sweep_over_5s_sweep": (0.7, True),
               "early_stop_outcome_agreement": (0.99, False), "early_stop_quality_within_2pct_share": (0.97, False)}


def add_arguments(parser) -> None:
    parser.add_argument("--object", default="rice_box", choices=OBJECTS)
    parser.add_argument("--variant", default="detailed", choices=("primitive", "detailed"))
    parser.add_argument("--dynamic-grasp", default="two_finger_thumb", choices=BARRETT_GRASPS,
                        help="grasp of the dynamic sweep (the paper's rice-box fingertip grasp)")
    parser.add_argument("--agreement-grasp", default="wrap", choices=BARRETT_GRASPS + ("none",),
                        help="a second dynamic sweep compared with and without early stop ('none': skip)")
    parser.add_argument("--precision-grasp", default="two_finger_thumb", choices=BARRETT_GRASPS)
    _args.add_executor_arguments(parser)
    parser.add_argument("--single", type=_args.count(1, 10_000), default=10, help="dynamic grasps timed on one core")
    parser.add_argument("--grid", type=_args.count(1, 1000), nargs=3, default=None,
                        metavar=("N_THETA", "N_PHI", "N_PSI"),
                        help="sweep grid (default config/experience.yaml: 9 17 9)")
    parser.add_argument("--skip-sweeps", action="store_true", help="only the one-core timing")
    parser.add_argument("--rule", default="default", choices=tuple(NAMED_RULES),
                        help="the early-stop rule (pbd_grasp.learning.early_stop.NAMED_RULES)")
    parser.add_argument("--params-file", type=_args.in_file, metavar="YAML",
                        help="simulator settings over config/hand_sim.yaml ('hand_sim: ros__parameters: ...', "
                             "docs/parameters.md)")
    registry.add_law_argument(parser, "the dynamic grasps and sweeps")
    parser.set_defaults(check=_check)


def _check(args) -> None:
    """--params-file read and checked: the simulator overrides of every job (args.sim)."""
    from pbd_grasp.parameters.overlay import sweep_overlay

    args.sim = sweep_overlay(args.params_file)


def _jobs(args, settings, grasp: str, mode: str, early_stop: bool = False) -> list[sweep.GraspJob]:
    grid = approaches.configured_grid(settings, args.grid)
    return sweep.learn_jobs(args.object, grasp, mode, args.variant, grid, settings,
                            early_stop=args.rule if early_stop else "", sim=args.sim, law=args.law)


def _timed_sweep(jobs, args, progress: bool, db: Path, on_scheduler: bool = True) -> dict:
    """One sweep into a fresh database: on --scheduler when given (and on_scheduler), else on --workers
    local processes."""
    report = sweep.run_sweep(jobs, db, workers=args.workers, scheduler=args.scheduler if on_scheduler else None,
                             progress=progress, desc="bench")
    attempts = sum(report.counts.values())
    return {"jobs": report.jobs, "attempts": attempts, "wall_time_s": round(report.wall_time_s, 2),
            "attempts_per_s": round(attempts / report.wall_time_s, 1), "counts": report.counts,
            "ran_on": report.ran_on, "load_avg_1min_end": round(os.getloadavg()[0], 2)}


def _rows(db: Path, jobs) -> list:
    conn = experience.connect(db)
    try:
        by_key = experience.rows_of_jobs(conn, [j.key for j in jobs])
    finally:
        conn.close()
    return [by_key[j.key][0] for j in jobs]


def _comparable(db: Path, jobs) -> list[tuple]:
    """Every stored row of `jobs` without the VOLATILE columns, in job and attempt order."""
    conn = experience.connect(db)
    try:
        by_key = experience.rows_of_jobs(conn, [j.key for j in jobs])
    finally:
        conn.close()
    return [tuple((k, row[k]) for k in row.keys() if k not in VOLATILE) for j in jobs for row in by_key.get(j.key, [])]


def quality_difference(full: float, other: float) -> float:
    """Relative difference of a quality from the 5-s episode's `full` (0.0 when full is 0)."""
    return abs(other - full) / full if full else 0.0


def compare(pairs) -> dict:
    """How episodes decide against the 5-s ones: `pairs` of ((outcome, quality) of the 5-s episode,
    (outcome, quality) of the other) for the approaches that ran. The share of the same outcome; of
    the force-closure grasps in both, how many have their quality within the goal's tolerance and the
    p50 / p95 of the relative quality difference."""
    ran = len(pairs)
    same = [(a, b) for a, b in pairs if a[0] == b[0]]
    diff = sorted(quality_difference(a[1], b[1]) for a, b in same if a[0] == FORCE_CLOSURE)
    within = sum(d <= GOALS["early_stop_quality_tolerance"] for d in diff)
    return {"ran": ran, "outcome_agreement": round(len(same) / ran, 4) if ran else None,
            "force_closure_both": len(diff), "quality_within_2pct": within,
            "quality_within_2pct_share": round(within / len(diff), 4) if diff else None,
            "quality_rel_diff_p50": round(diff[len(diff) // 2], 4) if diff else None,
            "quality_rel_diff_p95": round(diff[int(0.95 * len(diff))], 4) if diff else None}


def agreement(full: list, early: list) -> dict:
    """How the early-stopped episodes (rows, one per approach) decide against the 5-s ones (same
    order): `compare`, the median simulated time of the early-stopped episodes and each disagreement."""
    pairs, sim_s, listed = [], [], []
    for a, b in zip(full, early):
        if a["outcome"] in DISCARDS:
            continue
        pairs.append(((a["outcome"], a["quality"]), (b["outcome"], b["quality"])))
        sim_s.append(b["sim_time_s"])
        approach = [round(a[k], 4) for k in ("theta_rad", "phi_rad", "psi_rad")]
        if a["outcome"] != b["outcome"]:
            listed.append({"approach": approach, "5s": a["outcome"], "early": b["outcome"], "message": b["message"]})
        elif a["outcome"] == FORCE_CLOSURE and \
                quality_difference(a["quality"], b["quality"]) > GOALS["early_stop_quality_tolerance"]:
            listed.append({"approach": approach, "5s_quality": round(a["quality"], 5),
                           "early_quality": round(b["quality"], 5), "message": b["message"]})
    return {**compare(pairs), "early_sim_time_s_median": round(statistics.median(sim_s), 3) if sim_s else None,
            "disagreements": listed}


def _single(jobs, n: int) -> dict:
    """Wall and CPU time of n dynamic grasps that reach the controller (not discarded), in this process,
    and the MuJoCo-only time of each one's simulated steps (`sweep.last_mj_step_time`): the median of
    wall time / mj_step time over the grasps."""
    walls, cpus, sim_s, mj_s, over = [], [], [], [], []
    load_start = os.getloadavg()[0]
    sweep.run_job(jobs[len(jobs) // 2])  # warm-up: model compile, imports
    for job in jobs[len(jobs) // 3:]:
        start, cpu = time.perf_counter(), time.thread_time()
        rows = sweep.run_job(job)
        wall, cpu = time.perf_counter() - start, time.thread_time() - cpu
        if rows[0]["outcome"] in (FORCE_CLOSURE, FAILED):
            walls.append(wall)
            cpus.append(cpu)
            sim_s.append(rows[0]["sim_time_s"])
            mj_s.append(sweep.last_mj_step_time(job)[0])
            over.append(wall / mj_s[-1])
        if len(walls) >= n:
            break
    return {"n": len(walls), "wall_time_s_median": round(statistics.median(walls), 4) if walls else None,
            "wall_time_s_max": round(max(walls), 4) if walls else None,
            "cpu_time_s_median": round(statistics.median(cpus), 4) if cpus else None,
            "sim_time_s_mean": round(statistics.mean(sim_s), 3) if sim_s else None,
            "mj_step_time_s_median": round(statistics.median(mj_s), 4) if mj_s else None,
            "wall_over_mj_step_median": round(statistics.median(over), 3) if over else None,
            "load_avg_1min": [round(load_start, 2), round(os.getloadavg()[0], 2)]}


def bound_goals(result: dict) -> dict:
    """Each goal of BOUND_GOALS with its figure from a run's `result` (None when the run has no such
    figure, e.g. --skip-sweeps), `_goal` and `_met`; of the compared sweeps the worse figure counts."""
    compared = [result[k] for k in ("dynamic_sweep", "agreement_sweep") if k in result]
    shares = [c["agreement"]["quality_within_2pct_share"] for c in compared]
    agreements = [c["agreement"]["outcome_agreement"] for c in compared]
    sweep_ratio = None
    if "dynamic_sweep" in result:
        timed = result["dynamic_sweep"]
        sweep_ratio = round(timed["early_stop"]["wall_time_s"] / timed["five_s"]["wall_time_s"], 3)
    figures = {"early_stop_grasp_over_mj_step": result["dynamic_grasp"]["early_stop"]["wall_over_mj_step_median"],
               "early_stop_sweep_over_5s_sweep": sweep_ratio,
               "early_stop_outcome_agreement": min(agreements) if None not in agreements and agreements else None,
               "early_stop_quality_within_2pct_share": min(shares) if None not in shares and shares else None}
    out = {}
    for key, (goal, at_most) in BOUND_GOALS.items():
        value = figures[key]
        out[key] = value
        out[f"{key}_goal"] = goal
        out[f"{key}_met"] = None if value is None else (value <= goal if at_most else value >= goal)
    return out


def _compared_sweeps(args, settings, grasp: str, progress: bool, folder: Path) -> dict:
    """The dynamic sweep of `grasp` with and without early stop, and their agreement."""
    full, early = (_jobs(args, settings, grasp, DYNAMIC, stop) for stop in (False, True))
    out = {"grasp": grasp, "load_avg_1min_start": round(os.getloadavg()[0], 2)}
    out["five_s"] = _timed_sweep(full, args, progress, folder / f"{grasp}_5s.sqlite")
    out["early_stop"] = _timed_sweep(early, args, progress, folder / f"{grasp}_early.sqlite")
    out["agreement"] = agreement(_rows(folder / f"{grasp}_5s.sqlite", full),
                                 _rows(folder / f"{grasp}_early.sqlite", early))
    return out


def _noop(x):
    """The task of the overhead measurement."""
    return x


def task_overhead_ms(executor, slots: int, n: int = OVERHEAD_TASKS) -> float:
    """Wall time per no-op task [ms] through `executor`, submitted as run_sweep does (at most 4 per slot
    in flight, the next one as soon as one finishes)."""
    import concurrent.futures as cf

    for future in [executor.submit(_noop, i) for i in range(2 * slots)]:  # warm: workers up, imports done
        future.result()
    pending: set = set()
    todo = iter(range(n))
    start = time.perf_counter()
    while True:
        for i in todo:
            pending.add(executor.submit(_noop, i))
            if len(pending) >= 4 * slots:
                break
        if not pending:
            break
        done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
        for future in done:
            future.result()
    return round((time.perf_counter() - start) / n * 1e3, 3)


def dask_vs_process_pool(args, settings, progress: bool, folder: Path) -> dict:
    """The 5-s dynamic sweep of --dynamic-grasp on --workers local processes and on --scheduler, one after
    the other: attempts/s of each, their ratio (goal DASK_RATIO_GOAL), whether the rows are identical, and
    the per-task overhead of both executors (a task of the Dask sweep holds `batch` jobs)."""
    from pbd_grasp.learning import cluster

    jobs = _jobs(args, settings, args.dynamic_grasp, DYNAMIC)
    pool = _timed_sweep(jobs, args, progress, folder / "pool.sqlite", on_scheduler=False)
    dask = _timed_sweep(jobs, args, progress, folder / "dask.sqlite")
    executor = sweep.make_executor(args.workers)
    try:
        pool_ms = task_overhead_ms(executor, max(args.workers, 1))
    finally:
        executor.shutdown()
    with cluster.connect(args.scheduler) as connection:
        dask_ms = task_overhead_ms(connection.executor, connection.slots())
        batch = cluster.batch_size(len(jobs), connection.slots())
    return {"grasp": args.dynamic_grasp, "process_pool": pool, "dask": dask, "goal_ratio": DASK_RATIO_GOAL,
            "ratio": round(dask["attempts_per_s"] / pool["attempts_per_s"], 3),
            "rows_identical": _comparable(folder / "pool.sqlite", jobs) == _comparable(folder / "dask.sqlite", jobs),
            "task_overhead_ms": {"process_pool": pool_ms, "dask": dask_ms}, "dask_jobs_per_task": batch,
            "dask_overhead_per_job_ms": round(dask_ms / batch, 3),
            "load_avg_1min_end": round(os.getloadavg()[0], 2)}


def run(args) -> dict:
    settings = load_node_params("experience")
    progress = not args.json
    result = {"object": args.object, "variant": args.variant, "workers": args.workers,
              "scheduler": args.scheduler, "early_stop_rule": args.rule, "law": args.law, "goals": GOALS,
              "dynamic_grasp": {"grasp": args.dynamic_grasp,
                                "five_s": _single(_jobs(args, settings, args.dynamic_grasp, DYNAMIC), args.single),
                                "early_stop": _single(_jobs(args, settings, args.dynamic_grasp, DYNAMIC, True),
                                                      args.single)}}
    if not args.skip_sweeps:
        with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
            if args.scheduler:
                result["dask_vs_process_pool"] = dask_vs_process_pool(args, settings, progress, Path(tmp))
            result["dynamic_sweep"] = _compared_sweeps(args, settings, args.dynamic_grasp, progress, Path(tmp))
            if args.agreement_grasp != "none":
                result["agreement_sweep"] = _compared_sweeps(args, settings, args.agreement_grasp, progress,
                                                             Path(tmp))
            strategy = sweep.barrett_scheme(args.precision_grasp).strategy
            precision = _jobs(args, settings, args.precision_grasp, KINEMATIC)
            result["kinematic_precision_sweep"] = dict(
                grasp=args.precision_grasp, strategy=strategy, load_avg_1min_start=round(os.getloadavg()[0], 2),
                **_timed_sweep(precision, args, progress, Path(tmp) / "precision.sqlite"))
            if strategy != PRECISION:
                result["kinematic_precision_sweep"]["note"] = f"{args.precision_grasp} is a {POWER} grasp"
    result.update(bound_goals(result))
    result["load_avg_1min_end"] = round(os.getloadavg()[0], 2)
    return result
