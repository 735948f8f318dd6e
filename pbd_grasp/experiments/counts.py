"""Section 5.1: the rice-box fingertip sweep counted as the paper counts it, and what moves the count.

The paper: of 1,377 approach vectors, 1,035 were discarded "because the hand interfered with the table
upon which the box is placed while approaching the object, or that the object was obviously out of
reach"; the remaining 342 gave 171 force-closure grasps, 170 failed attempts and one simulation
error. Here the dynamic sweep (two-finger thumb, detailed model, 5-s episodes) and the kinematic one
(x6 retractions) are counted the same way; the discards are broken down by theta and phi; and the
unknowns are varied to see which factor moves the count toward 1,035:
- the arm-reach model (`REACH_MODEL`): the paper's "obviously out of reach" as an arm whose shoulder
  stands beside the table and whose wrist must reach the start pose. It is pure geometry of the
  start pose (`HandSimulator.arm_distance_m`): an approach it discards never runs, one it keeps runs
  exactly as without it, so its counts are the sweep's outcomes with the rule applied (a test checks
  this against the simulator's own reach check). Also as a curve over the reach;
- the rice box's dimensions (not given by the paper): the box scaled (`SimParams.object_scale`);
- the preshape's opening (not given either): the fingers curled by a proximal angle before the
  approach.
Each variant is a whole dynamic sweep (purpose 'ablation:<name>', never counted as learned grasps);
the force-closure share is over the grasps that ran.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from pbd_grasp.experiments import common
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import (
    DISCARDED_REACH,
    DISCARDED_TABLE,
    DISCARDS,
    DYNAMIC,
    FAILED,
    FORCE_CLOSURE,
    KINEMATIC,
    SIMULATION_ERROR,
)

NAME = "counts"
OBJECT, GRASP, VARIANT = "rice_box", "two_finger_thumb", "detailed"
PAPER = {"approaches": 1377, "discarded": 1035, "run": 342, FORCE_CLOSURE: 171, FAILED: 170, SIMULATION_ERROR: 1}
# The arm-reach model (decision: the paper names no arm). Shoulder beside the table's long edge at the
# height of its top (limits.ARM_BASE_M: 15 cm beyond the edge, in line with the table centre), reach
# measured at the BH8-280's wrist flange 76 mm behind the palm (models/barrett_hand/README.md, DH Dw);
# reach 0.70 m: the value at which the default sweep's discard count comes nearest the paper's
# (the curve over the reach is part of this experiment's output).
REACH_MODEL = {"arm_base_m": limits.ARM_BASE_M, "wrist_offset_m": 0.076, "reach_m": 0.70}
REACH_CURVE_M = (0.60, 0.65, 0.70, 0.75, 0.80, 0.85, 0.90)
# The unknowns varied (each a whole dynamic sweep): the box scaled uniformly (its 140 x 60 x 190 mm
# and 0.5 kg are a plausible pack, not the paper's), and the fingers' proximal angle before the approach.
ABLATIONS = {
    "box_0.8": {"sim": (("object_scale", (0.8, 0.8, 0.8)),), "text": "rice box x0.8 (112 x 48 x 152 mm)"},
    "box_1.2": {"sim": (("object_scale", (1.2, 1.2, 1.2)),), "text": "rice box x1.2 (168 x 72 x 228 mm)"},
    "preshape_0.3": {"proximal_rad": 0.3, "text": "preshape: fingers curled 0.3 rad (17 deg)"},
    "preshape_0.6": {"proximal_rad": 0.6, "text": "preshape: fingers curled 0.6 rad (34 deg)"},
}


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--ablation", action="append", choices=sorted(ABLATIONS),
                   help=f"variant sweeps to run (repeatable; default all: {', '.join(sorted(ABLATIONS))})")
    p.add_argument("--no-ablations", action="store_true", help="count the default sweeps only")
    p.add_argument("--reach-m", type=_args.number(0.0, limits.MAX_REACH_M, open_low=True),
                   default=REACH_MODEL["reach_m"], help="reach of the arm-reach model [m]")


def tally(outcomes: list[str]) -> dict:
    """The section-5.1 counts of a list of outcomes: approaches, discarded (table, reach), run, the
    run outcomes and the force-closure share of the run grasps."""
    n = {o: outcomes.count(o) for o in (FORCE_CLOSURE, FAILED, SIMULATION_ERROR, DISCARDED_TABLE, DISCARDED_REACH)}
    run = n[FORCE_CLOSURE] + n[FAILED] + n[SIMULATION_ERROR]
    return {"approaches": len(outcomes), "discarded": n[DISCARDED_TABLE] + n[DISCARDED_REACH], "run": run,
            "fc_share": n[FORCE_CLOSURE] / run if run else 0.0, **n}


def outcomes_of(jobs, results) -> list[str]:
    """The outcome of every attempt of `jobs` (rows by job key), in job order."""
    return [r["outcome"] for j in jobs for r in results.get(j.key, [])]


def arm_distances(jobs) -> np.ndarray:
    """(n_jobs,) distance [m] from the reach model's shoulder to the wrist at each job's start pose."""
    from dataclasses import replace as with_fields

    from pbd_grasp.robot.sim_settings import params_of
    from pbd_grasp.sim.simulator import HandSimulator
    from pbd_grasp.vocabulary import ObjectPlacement

    job = jobs[0]
    params = with_fields(params_of(job.settings), **{k: v for k, v in REACH_MODEL.items() if k != "reach_m"})
    sim = HandSimulator([ObjectPlacement(job.object_name, job.object_pose)], job.variant, job.object_name, params)
    return np.array([sim.arm_distance_m(j.approach, j.believed_pose()) for j in jobs])


def with_reach(jobs, results, distances: np.ndarray, reach_m: float) -> list[str]:
    """The attempts' outcomes with the reach rule applied: a job out of reach is one discarded_reach
    row per attempt it would have had, the others keep their outcomes."""
    out = []
    for job, far in zip(jobs, distances > reach_m):
        rows = results.get(job.key, [])
        out += [DISCARDED_REACH if far else r["outcome"] for r in rows]
    return out


def discards_by_angle(jobs, outcomes_per_job: list[list[str]]) -> tuple[list[float], list[float], np.ndarray]:
    """theta values, phi values [deg] and the (n_theta, n_phi) count of discarded attempts."""
    thetas = sorted({round(math.degrees(j.approach.theta), 1) for j in jobs})
    phis = sorted({round(math.degrees(j.approach.phi), 1) for j in jobs})
    grid = np.zeros((len(thetas), len(phis)), dtype=int)
    for job, outcomes in zip(jobs, outcomes_per_job):
        i = thetas.index(round(math.degrees(job.approach.theta), 1))
        k = phis.index(round(math.degrees(job.approach.phi), 1))
        grid[i, k] += sum(o in DISCARDS for o in outcomes)
    return thetas, phis, grid


def ablation_jobs(ctx: common.Context, name: str):
    """The dynamic sweep of one ablation (ABLATIONS[name])."""
    spec = ABLATIONS[name]
    scheme = None
    if "proximal_rad" in spec:
        base = ctx.scheme(GRASP)
        a = spec["proximal_rad"]
        scheme = replace(base, preshape_rad=(base.preshape_rad[0], a, a, a))
    return ctx.learn_jobs(OBJECT, GRASP, VARIANT, DYNAMIC, spec.get("sim", ()), scheme, f"ablation:{name}")


def row_of(label: str, t: dict, paper: bool = False) -> list:
    """One markdown row of counts."""
    def share(v):
        return f"{100 * v:.0f} %"
    return [label, f"{t['approaches']:,}", f"{t['discarded']:,} ({t[DISCARDED_TABLE]:,} table, "
            f"{t[DISCARDED_REACH]:,} reach)" if not paper else f"{t['discarded']:,}", f"{t['run']:,}",
            f"{t[FORCE_CLOSURE]:,}", f"{t[FAILED]:,}", f"{t[SIMULATION_ERROR]:,}", share(t["fc_share"])]


def run(args) -> dict:
    ctx = common.Context(args)
    reach_m = args.reach_m
    dyn_jobs = ctx.learn_jobs(OBJECT, GRASP, VARIANT, DYNAMIC)
    dyn = ctx.run(dyn_jobs, "learn rice_box/two_finger_thumb/dynamic")
    kin_jobs = ctx.learn_jobs(OBJECT, GRASP, VARIANT, KINEMATIC)
    kin = ctx.run(kin_jobs, "learn rice_box/two_finger_thumb/kinematic")
    dist = arm_distances(dyn_jobs)
    kin_dist = arm_distances(kin_jobs)
    paper = dict(PAPER, **{DISCARDED_TABLE: 0, DISCARDED_REACH: 0, "fc_share": 171 / 342})
    counts = {"paper": paper, "dynamic": tally(outcomes_of(dyn_jobs, dyn)),
              "dynamic_reach": tally(with_reach(dyn_jobs, dyn, dist, reach_m)),
              "kinematic": tally(outcomes_of(kin_jobs, kin)),
              "kinematic_reach": tally(with_reach(kin_jobs, kin, kin_dist, reach_m))}
    curve = [(r, tally(with_reach(dyn_jobs, dyn, dist, r))) for r in REACH_CURVE_M]
    ablations = [] if args.no_ablations else (args.ablation or sorted(ABLATIONS))
    variant_counts = []
    for name in ablations:
        jobs = ablation_jobs(ctx, name)
        results = ctx.run(jobs, f"ablation {name}")
        variant_counts.append((name, tally(outcomes_of(jobs, results)),
                               tally(with_reach(jobs, results, arm_distances(jobs), reach_m))))
    thetas, phis, grid = discards_by_angle(dyn_jobs, [[r["outcome"] for r in dyn.get(j.key, [])] for j in dyn_jobs])
    reach_per_job = [[DISCARDED_REACH] * len(dyn.get(j.key, [])) if d > reach_m else
                     [r["outcome"] for r in dyn.get(j.key, [])] for j, d in zip(dyn_jobs, dist)]
    _, _, grid_reach = discards_by_angle(dyn_jobs, reach_per_job)

    header = ["", "approaches / attempts", "discarded", "run", "force closure", "failed grasps", "simulation error",
              "FC share of run"]
    reach_text = f"arm-reach model on ({reach_m:.2f} m)"
    table = [row_of("paper (dynamic, GraspIt!)", paper, paper=True),
             row_of("ours, dynamic (5 s, hybrid controller)", counts["dynamic"]),
             row_of(f"ours, dynamic, {reach_text}", counts["dynamic_reach"]),
             row_of("ours, kinematic precision (x6 retractions)", counts["kinematic"]),
             row_of(f"ours, kinematic, {reach_text}", counts["kinematic_reach"])]
    variants = [row_of(ABLATIONS[n]["text"], t) for n, t, _ in variant_counts]
    variants += [row_of(ABLATIONS[n]["text"] + f", {reach_text}", t) for n, _, t in variant_counts]
    curve_table = [[f"{r:.2f}", f"{t['discarded']:,}", f"{t[DISCARDED_REACH]:,}", f"{t['run']:,}",
                    f"{t[FORCE_CLOSURE]:,}", f"{100 * t['fc_share']:.0f} %"] for r, t in curve]
    by_angle = [[f"{t:g}"] + [str(v) for v in grid[i]] + [str(grid[i].sum()), str(grid_reach[i].sum())]
                for i, t in enumerate(thetas)]

    rows = [["counts", k, "", "", v["approaches"], v["discarded"], v[DISCARDED_TABLE], v[DISCARDED_REACH], v["run"],
             v[FORCE_CLOSURE], v[FAILED], v[SIMULATION_ERROR]] for k, v in counts.items()]
    rows += [["ablation", n, "", "", t["approaches"], t["discarded"], t[DISCARDED_TABLE], t[DISCARDED_REACH],
              t["run"], t[FORCE_CLOSURE], t[FAILED], t[SIMULATION_ERROR]] for n, t, _ in variant_counts]
    rows += [["ablation_reach", n, "", "", t["approaches"], t["discarded"], t[DISCARDED_TABLE],
              t[DISCARDED_REACH], t["run"], t[FORCE_CLOSURE], t[FAILED], t[SIMULATION_ERROR]]
             for n, _, t in variant_counts]
    rows += [["reach_curve", f"{r:.2f}", "", "", t["approaches"], t["discarded"], t[DISCARDED_TABLE],
              t[DISCARDED_REACH], t["run"], t[FORCE_CLOSURE], t[FAILED], t[SIMULATION_ERROR]] for r, t in curve]
    rows += [["discards_by_angle", "", thetas[i], phis[k], ctx.settings["n_psi"], int(grid[i, k]), "",
              int(grid_reach[i, k]), "", "", "", ""] for i in range(len(thetas)) for k in range(len(phis))]
    csv_header = ["table", "case", "theta_deg", "phi_deg", "attempts", "discarded", DISCARDED_TABLE,
                  DISCARDED_REACH, "run", FORCE_CLOSURE, FAILED, SIMULATION_ERROR]

    fig = common.figure(figsize=(15, 4))
    ax0, ax1, ax2 = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1.2, 1.2, 1]})
    for ax, counts_grid, title in ((ax0, grid, "discarded (of the psi values), dynamic sweep"),
                                   (ax1, grid_reach, f"... with the arm-reach model ({reach_m:.2f} m)")):
        im = ax.imshow(counts_grid, origin="upper", cmap="Reds", aspect="auto", vmin=0,
                       vmax=max(1, ctx.settings["n_psi"]))
        ax.set_xticks(range(len(phis)), [f"{p:.0f}" for p in phis], rotation=90, fontsize=7)
        ax.set_yticks(range(len(thetas)), [f"{t:g}" for t in thetas], fontsize=7)
        ax.set(xlabel="phi [deg] (the arm's shoulder is at phi = 90)", ylabel="theta [deg]", title=title)
    fig.colorbar(im, ax=ax1)
    ax2.plot([r for r, _ in curve], [t["discarded"] for _, t in curve], "o-", label="discarded, ours")
    ax2.axhline(PAPER["discarded"], color="k", ls="--", label="paper: 1,035")
    ax2.axhline(counts["dynamic"]["discarded"], color="grey", ls=":", label="ours without the reach model")
    for k, (n, t, with_r) in enumerate(variant_counts):
        line = ax2.plot([max(REACH_CURVE_M) + 0.02 + 0.01 * k], [t["discarded"]], "s", label=f"{n}, no reach model")
        ax2.plot([reach_m + 0.005 * (k + 1)], [with_r["discarded"]], "^", color=line[0].get_color(),
                 label=f"{n}, reach {reach_m:.2f} m")
    ax2.set(xlabel="arm reach [m] (wrist, shoulder beside the table)", ylabel="discarded approaches",
            title="What moves the count")
    ax2.legend(fontsize=7)
    ax2.grid(alpha=0.3)

    grid_text = " x ".join(str(ctx.settings[k]) for k in ("n_theta", "n_phi", "n_psi"))
    md = ("# Section 5.1: the rice-box fingertip sweep\n\nTwo-finger thumb on the detailed rice box, a "
          f"{grid_text} grid of approaches (the paper's: 9 x 17 x 9; theta pole to pole, so approaches from below "
          "the table are discarded as in the paper). Arm-reach model: shoulder at "
          f"{tuple(REACH_MODEL['arm_base_m'])} m (world; the table top is at z = 0.75 m, its long edge at y = 0.4 m), "
          f"reach measured {REACH_MODEL['wrist_offset_m']} m behind the palm (the wrist flange).\n\n"
          + common.markdown_table(header, table)
          + f"\nDiscarded attempts of the dynamic sweep by approach angle (each cell: of the {ctx.settings['n_psi']} "
            "hand rolls psi; last columns: the row's sum, without and with the arm-reach model):\n\n"
          + common.markdown_table(["theta \\ phi [deg]"] + [f"{p:.0f}" for p in phis] + ["sum", "with reach"],
                                  by_angle)
          + "\nThe arm-reach model over its reach (dynamic sweep):\n\n"
          + common.markdown_table(["reach [m]", "discarded", "of which reach", "run", "force closure",
                                   "FC share"], curve_table)
          + ("\nThe unknowns varied (each a whole dynamic sweep):\n\n" + common.markdown_table(header, variants)
             if variants else ""))
    out = common.write_outputs(ctx, NAME, csv_header, rows, md, fig)
    out.update(counts=counts, ablations={n: t for n, t, _ in variant_counts},
               ablations_reach={n: t for n, _, t in variant_counts}, reach_curve=dict(curve))
    return out

