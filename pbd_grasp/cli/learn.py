"""`pbd-grasp learn`: build the grasp experience of one object and Barrett grasp (paper section 4).

Tests every approach of a generator (default the paper's 9 x 17 x 9 spherical grid) in simulation,
stores each attempt in the grasp-experience database and prints the outcome counts like section 5.1.
Re-running the same command resumes: finished approaches are not run again.
"""
from __future__ import annotations

import json
import sys

from pbd_grasp.control import registry
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.learning import sweep
from pbd_grasp.learning.early_stop import NAMED_RULES
from pbd_grasp.parameters import load_node_params
from pbd_grasp.planning import approaches, experience
from pbd_grasp.vocabulary import (
    BARRETT_GRASPS,
    DISCARDED_REACH,
    DISCARDED_TABLE,
    FAILED,
    FORCE_CLOSURE,
    KINEMATIC,
    MODES,
    OBJECTS,
    SIMULATION_ERROR,
    VARIANTS,
)


def register(subparsers) -> None:
    p = subparsers.add_parser("learn", help="sweep approach vectors into the grasp-experience DB",
                              description=__doc__)
    p.add_argument("--object", required=True, choices=OBJECTS)
    p.add_argument("--grasp", required=True, choices=BARRETT_GRASPS, help="Barrett grasp")
    p.add_argument("--mode", default=KINEMATIC, choices=MODES,
                   help="kinematic: fingers close to contact; dynamic: 5 s at 1 kHz, hybrid controller")
    p.add_argument("--variant", default="detailed", choices=VARIANTS, help="object model trained on")
    p.add_argument("--generator", default="spherical", choices=("spherical", "cartesian", "random"))
    p.add_argument("--grid", type=_args.count(1, 1000), nargs=3, metavar=("N_THETA", "N_PHI", "N_PSI"),
                   help="spherical grid size (default from config/experience.yaml: 9 17 9)")
    p.add_argument("--count", type=_args.count(1, 1_000_000), default=200,
                   help="random generator: number of approaches")
    p.add_argument("--spacing", type=_args.number(0.0, 1.0, open_low=True), default=0.05,
                   help="cartesian generator: spacing [m]")
    _args.add_executor_arguments(p)
    p.add_argument("--db", type=_args.sqlite_db, help="SQLite file (default: experience.default_db_path())")
    p.add_argument("--seed", type=_args.seed, help="sweep seed (default from config/experience.yaml)")
    p.add_argument("--mapping", type=_args.in_file, help="grasp-mapping YAML (default config/grasp_mapping.yaml)")
    p.add_argument("--early-stop", nargs="?", const="default", default="", choices=tuple(NAMED_RULES),
                   metavar="RULE",
                   help="dynamic mode: end each episode once its outcome is decided (pbd_grasp.learning.early_stop) "
                        "instead of after the paper's 5 s; RULE 'default' (without RULE: the 5-s outcome in "
                        "~99 %% of the rice-box runs), 'fast' (no second look at a grasp at rest that is not "
                        "force closure: ~98 %%, ~15 %% less simulated time) or 'strict' (every grasp held with "
                        "slower joints: 99.5 %%, the slowest); `pbd-grasp bench stopping` measures them")
    registry.add_law_argument(p, "the dynamic episodes (its values of config/hybrid_controller.yaml; the "
                                 "database keeps the rows of each law and its parameters apart)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the counts as one JSON object")
    p.add_argument("--params-file", type=_args.in_file, metavar="YAML",
                   help="simulator settings over config/hand_sim.yaml: 'hand_sim: ros__parameters: {breakaway: "
                        "true, ...}' (docs/parameters.md); they enter the jobs' keys")
    p.set_defaults(func=run, check=check)


def check(args) -> None:
    """--params-file read and checked (the simulator overrides of every job); a control law other than
    the default runs dynamic episodes only."""
    if args.law != registry.DEFAULT_LAW and args.mode == KINEMATIC:
        raise ValueError(f"--law {args.law} needs --mode dynamic (kinematic closes run no control law)")
    from pbd_grasp.parameters.overlay import sweep_overlay

    args.sim = sweep_overlay(args.params_file)


def settings_from(args) -> dict:
    """config/experience.yaml with the command line's overrides."""
    settings = load_node_params("experience")
    if getattr(args, "seed", None) is not None:
        settings["seed"] = args.seed
    return settings


def make_approaches(args, settings: dict) -> list:
    """The approaches the command line asks for."""
    standoff = float(settings["standoff_m"])
    if args.generator == "spherical":
        return approaches.configured_grid(settings, args.grid)
    if args.generator == "cartesian":
        return approaches.cartesian_grid(args.spacing, standoff, settings["n_psi"])
    return approaches.random_displacements(args.count, settings["seed"], standoff)


def summary(report: sweep.SweepReport, n_approaches: int) -> str:
    """The section-5.1 style line: approaches -> discarded -> run -> outcomes."""
    c = report.counts
    discarded = c[DISCARDED_TABLE] + c[DISCARDED_REACH]
    run = c[FORCE_CLOSURE] + c[FAILED] + c[SIMULATION_ERROR]
    return (f"{n_approaches:,} approaches ({discarded + run:,} attempts) -> {discarded:,} discarded "
            f"({c[DISCARDED_TABLE]:,} table, {c[DISCARDED_REACH]:,} reach) -> {run:,} run -> "
            f"{c[FORCE_CLOSURE]:,} force closure, {c[FAILED]:,} failed, "
            f"{c[SIMULATION_ERROR]:,} simulation error(s)   "
            f"[{report.ran} jobs run now on {report.ran_on}, {report.skipped} already done, "
            f"{report.wall_time_s:.1f} s]")


def run(args) -> int:
    settings = settings_from(args)
    db = args.db or experience.default_db_path()
    todo = make_approaches(args, settings)
    jobs = sweep.learn_jobs(args.object, args.grasp, args.mode, args.variant, todo, settings,
                            args.mapping, early_stop=args.early_stop, sim=args.sim, law=args.law)
    report = sweep.run_sweep(jobs, db, workers=args.workers, scheduler=args.scheduler,
                             progress=not args.no_progress, desc=f"learn {args.object}/{args.grasp}/{args.mode}")
    if args.json:
        print(json.dumps({"db": str(db), "approaches": len(todo), "counts": report.counts,
                          "ran": report.ran, "skipped": report.skipped,
                          "wall_time_s": report.wall_time_s, "ran_on": report.ran_on}))
    else:
        print(summary(report, len(todo)))
        law = jobs[0].law_identity if jobs else ""
        best = experience.best_approach(db, args.object, args.grasp, args.variant, args.mode, law=law)
        print(f"best approach: {best}" if best else "no force-closure grasp learned", file=sys.stdout)
    return 0
