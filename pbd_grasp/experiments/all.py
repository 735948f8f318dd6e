"""Every experiment of the paper in one run, and one report with the paper's number beside each of ours.

Runs, in this order: section 5.1 (`counts`: the sweep counts, discards by theta and phi, the arm-reach
model, the box and preshape ablations), Fig. 9 over the top N approaches (`fig9`), Fig. 8 with its
trained pairs and Fig. 9 with the quality x robustness choice (`position`), Fig. 10 with the hand
placed once and, labelled apart, re-approaching (`bottle-grid`), Table 1 (`rotation`), primitive vs
detailed training (`training`), breakaway on and off (`breakaway`), the grasp- and
object-recognition accuracies (`recognition`, smaller settings than the benchmarks'), Figs. 6/7
with a snapshot of every learned best grasp (`grasp-figures`), section 5.1 over its unknowns jointly
(`counts-joint`), Fig. 9 on held-out trials (`fig9-heldout`), Table 1 over the top approaches
(`rotation-spread`) and Figs. 7, 2 and 6 measured (`dynamics-figures`). Each step resumes from the
grasp-experience database (finished jobs are not run again), so an interrupted run continues where
it stopped. Writes every step's CSV + PNG + markdown into --out, `summary.csv` (one row per number:
key, what, paper, ours) and the report (--report, default <out>/REPORT.md) with the code version
(refused when the working tree has uncommitted changes, unless --allow-dirty), the MuJoCo version,
the machine, and the wall time and load average of every step. --before adds an earlier run's
summary.csv as a column.
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import procfs, safefile
from pbd_grasp.planning import experience

NAME = "all"


@dataclass(frozen=True)
class Step:
    """One experiment run: its name in the report, module name, command line and expected wall time
    [s] on a quiet 2-core machine at the paper's sizes (the progress bar's weights)."""

    name: str
    module: str
    argv: tuple[str, ...]
    weight_s: float


def add_arguments(p) -> None:
    from pbd_grasp.experiments import common

    common.add_common_arguments(p)
    p.add_argument("--report", type=_args.out_file, help="the markdown report (default <out>/REPORT.md)")
    p.add_argument("--allow-dirty", action="store_true",
                   help="run on a working tree with uncommitted changes (the report says so)")
    p.add_argument("--before", type=_args.in_file, help="summary.csv of an earlier run: shown as a column")
    p.add_argument("--top", type=_args.count(1, 10_000), default=20, help="Fig. 9: top N dynamic approaches")
    p.add_argument("--trials", type=_args.count(1, 10_000), default=20,
                   help="Fig. 9 and the dynamic position error: random directions per distance")
    p.add_argument("--fig8-trials", type=_args.count(1, 10_000), default=50,
                   help="Fig. 8 (kinematic): random directions per distance (paper: 50)")
    p.add_argument("--training-trials", type=_args.count(1, 10_000), default=50,
                   help="primitive vs detailed: random directions per distance")
    p.add_argument("--rotation-max-deg", type=_args.count(1, 180), default=30, help="Table 1: largest error [deg]")
    p.add_argument("--bottle-half-extent-mm", type=_args.number(0.0, 200.0), default=60.0,
                   help="Fig. 10: grid half width [mm]")
    p.add_argument("--ablation", action="append", help="section 5.1 ablations to run (default all)")
    p.add_argument("--no-ablations", action="store_true", help="section 5.1 without the ablation sweeps")
    p.add_argument("--demonstrators", type=_args.count(1, 10_000), default=10,
                   help="grasp recognition: held-out demonstrators (x 10 types x 3)")
    p.add_argument("--scenes", type=_args.count(1, 100_000), default=10, help="object recognition: rendered scenes")
    p.add_argument("--heldout-trials", type=_args.count(1, 10_000), default=50,
                   help="Fig. 9 on held-out trials: fresh directions per non-zero distance (paper: 50)")
    p.add_argument("--joint-box", type=_args.number(0.1, 5.0), nargs="+", default=[0.8, 1.0, 1.2],
                   help="section 5.1 joint study: box scales (each a dynamic sweep)")
    p.add_argument("--joint-preshape-rad", type=_args.number(0.0, 1.5), nargs="+", default=[0.0, 0.3, 0.6],
                   help="section 5.1 joint study: preshape proximal angles [rad] (each a dynamic sweep)")
    p.add_argument("--spread-top", type=_args.count(1, 100), default=10,
                   help="Table 1 with its spread: approaches per case")
    p.add_argument("--sliding-top", type=_args.count(1, 100), default=10,
                   help="Fig. 6 measured: approaches searched for the sliding box")
    p.add_argument("--domain-id", type=_args.domain_id, help="ROS_DOMAIN_ID of the Fig.-7 node processes")
    p.add_argument("--no-graph", action="store_true", help="skip Fig. 7 (the run through the node processes)")


def steps(args) -> list[Step]:
    """The experiment runs of `evaluate all` with their command lines."""
    base = ["--db", str(args.db), "--out", str(args.out), "--workers", str(args.workers)]
    base += ["--grid", *map(str, args.grid)] if args.grid else []
    base += ["--seed", str(args.seed)] if args.seed is not None else []
    base += ["--mapping", str(args.mapping)] if args.mapping else []
    base += ["--no-progress"] if args.no_progress else []
    dyn = ["--trials", str(args.trials)]
    ablations = ["--no-ablations"] if args.no_ablations else [a for name in (args.ablation or [])
                                                              for a in ("--ablation", name)]
    graph = (["--no-graph"] if args.no_graph else []) + (["--domain-id", str(args.domain_id)]
                                                         if args.domain_id is not None else [])
    bottle = ["--half-extent-mm", str(args.bottle_half_extent_mm)]
    return [
        Step("section 5.1 counts", "counts", tuple(base + ablations), 240),
        Step("Fig. 9 over the top approaches", "fig9", tuple(base + dyn + ["--top", str(args.top)]), 150),
        Step("Fig. 8 (kinematic)", "position", tuple(base + ["--mode", "kinematic",
                                                             "--trials", str(args.fig8_trials)]), 60),
        Step("Fig. 9 (dynamic, quality x robustness)", "position", tuple(base + ["--mode", "dynamic"] + dyn), 5),
        Step("Fig. 10 (hand placed once)", "bottle_grid", tuple(base + bottle), 5),
        Step("Fig. 10 (hand re-approaches)", "bottle_grid", tuple(base + bottle + ["--hand", "reapproach"]), 8),
        Step("Table 1 (rotation)", "rotation", tuple(base + ["--max-deg", str(args.rotation_max_deg)]), 60),
        Step("primitive vs detailed training", "training",
             tuple(base + ["--trials", str(args.training_trials)]), 80),
        Step("breakaway on and off", "breakaway", tuple(base + dyn + ["--top", str(args.top)]), 190),
        Step("grasp and object recognition", "recognition",
             ("--out", str(args.out), "--demonstrators", str(args.demonstrators), "--scenes", str(args.scenes)), 45),
        Step("Figs. 6 and 7, best grasps", "figures", tuple(base + graph), 40),
        Step("section 5.1 joint study", "counts_joint",
             tuple(base + ["--box", *map(str, args.joint_box), "--preshape-rad", *map(str, args.joint_preshape_rad)]),
             200),
        Step("Fig. 9 on held-out trials", "fig9_heldout",
             tuple(base + ["--top", str(args.top), "--train-trials", str(args.trials),
                           "--heldout-trials", str(args.heldout_trials)]), 150),
        Step("Table 1 with its spread", "rotation_spread",
             tuple(base + ["--max-deg", str(args.rotation_max_deg), "--top", str(args.spread_top)]), 90),
        Step("Figs. 7, 2 and 6 measured", "dynamics_figures", tuple(base + ["--top", str(args.sliding_top)]), 40),
    ]


def parse_step(step: Step):
    """(module, argparse.Namespace) of a step, parsed by the experiment's own parser."""
    import importlib

    module = importlib.import_module(f"pbd_grasp.experiments.{step.module}")
    parser = argparse.ArgumentParser(prog=f"pbd-grasp evaluate {module.NAME}")
    module.add_arguments(parser)
    return module, parser.parse_args(list(step.argv))


def command_line(args) -> str:
    """`pbd-grasp evaluate all` with the options of `args` that differ from their defaults."""
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    defaults = vars(parser.parse_args([]))
    words = ["pbd-grasp", "evaluate", NAME]
    for key, value in vars(args).items():
        if key not in defaults or value == defaults[key] or key == "db" and value is None:
            continue
        flag = "--" + key.replace("_", "-")
        if value is True:
            words.append(flag)
        elif key == "ablation":
            words += [w for name in value for w in (flag, name)]
        elif isinstance(value, (list, tuple)):
            words += [flag, *map(str, value)]
        else:
            words += [flag, str(value)]
    return " ".join(words)


def machine() -> dict:
    """The machine and software the run used."""
    import mujoco

    return {"cpu": procfs.cpu_model(), "cores": os.cpu_count(), "os": platform.platform(),
            "python": platform.python_version(), "mujoco": mujoco.__version__, "host": platform.node()}


def sweep_seed(args) -> int:
    """The seed S every step derives its random streams from (--seed, else config/experience.yaml's)."""
    from pbd_grasp.parameters import load_node_params

    return int(args.seed if args.seed is not None else load_node_params("experience")["seed"])


def load() -> str:
    """The 1/5/15-min load averages."""
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def run(args) -> dict:
    from tqdm import tqdm

    from pbd_grasp.experiments import common, report

    version = experience.code_version()
    if version.endswith("-dirty") and not args.allow_dirty:
        raise ValueError(f"the working tree has uncommitted changes (code version {version}); commit them so that "
                         "the report names a clean commit, or pass --allow-dirty")
    args.db = Path(args.db) if args.db else experience.default_db_path()
    out = Path(args.out)
    safefile.folder(out)
    report_path = Path(args.report) if args.report else out / "REPORT.md"
    plan = steps(args)
    started, wall_start, load_start = datetime.now(timezone.utc), time.perf_counter(), load()
    results, timing = {}, []
    bar = tqdm(total=sum(s.weight_s for s in plan), desc="evaluate all", unit="s(est)", disable=args.no_progress,
               position=0, dynamic_ncols=True, bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} est. s "
                                                           "[{elapsed}<{remaining}] {postfix}")
    try:
        for step in plan:
            bar.set_postfix_str(step.name)
            before, t0 = load(), time.perf_counter()
            module, step_args = parse_step(step)
            try:
                results[step.name] = module.run(step_args)
                error = "; ".join(results[step.name].get("failures", []))  # a part that failed, the rest kept
            except Exception as exc:  # noqa: BLE001 - reported in the report and the exit code
                results[step.name], error = None, f"{type(exc).__name__}: {exc}"
            timing.append({"step": step.name, "command": f"pbd-grasp evaluate {module.NAME} " + " ".join(step.argv),
                           "wall_s": time.perf_counter() - t0, "load_before": before, "load_after": load(),
                           "error": error})
            bar.update(step.weight_s)
            tqdm.write(f"{step.name}: {timing[-1]['wall_s']:.1f} s" + (f" FAILED ({error})" if error else ""))
    finally:
        bar.close()
    wall_s = time.perf_counter() - wall_start
    run_info = {"version": version, "started": started.strftime("%Y-%m-%d %H:%M UTC"), "wall_s": wall_s,
                "load_start": load_start, "load_end": load(), "machine": machine(), "timing": timing,
                "command": command_line(args), "db": str(args.db), "seed": sweep_seed(args)}
    summary = report.summary_rows(results, args)
    summary_path = common.write_csv(out / "summary.csv", ["key", "what", "paper", "ours"],
                                    [[r.key, r.what, r.paper, r.ours] for r in summary])
    before = report.read_summary(args.before) if args.before else None
    text = report.render(results, summary, run_info, out, report_path, before)
    safefile.write(report_path, text)
    failed = [f"{t['step']}: {t['error']}" for t in timing if t["error"]]
    return {"csv": str(summary_path), "png": "", "markdown": str(report_path), "failures": failed,
            "table": common.markdown_table(["what", "paper", "ours"], [[r.what, r.paper, r.ours] for r in summary]),
            "wall_time_s": round(wall_s, 1)}

