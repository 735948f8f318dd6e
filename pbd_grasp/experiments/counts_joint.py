"""Section 5.1's counts over the unknowns jointly, not fitted to the answer: box size x preshape x
table-clearance rule x arm reach, each over a range the paper leaves open, with discarded / run /
force closure / failed for every combination, the combinations within 10 % of all four of the
paper's numbers (1,035 / 342 / 171 / 170) at once, and each count's sensitivity to each factor.

- Box size and preshape change what the hand does, so each of their 3 x 3 combinations is a whole
  dynamic sweep (two-finger thumb, detailed rice box, 5-s episodes; the default one is the learning
  sweep, the one-factor ones `evaluate counts`' ablations: nothing runs twice).
- Table clearance and arm reach only discard approaches, so they are rules applied to a sweep's
  outcomes (an approach a rule discards never runs; one it keeps runs exactly as without it, as
  `evaluate counts` argues for the reach rule):
  - clearance: the simulator's own rule (the start above the table top, no hand-table contact on
    the way in), or stricter, the palm centre of the placed hand at least c above the table top
    (a margin for the arm's wrist and for the uncertainty of the table's height);
  - reach: no arm, or a shoulder beside the table (counts.REACH_MODEL's base) reaching r from the
    shoulder to the wrist centre (0.136 m behind the palm: the BarrettHand's 76 mm from palm to
    flange plus the WAM's 60 mm from flange to wrist centre).
- The default, on physical grounds and not on the match: a BarrettHand on a Barrett WAM, whose
  shoulder-to-wrist-centre distance at full stretch is 0.855 m (DH: 0.55 m upper arm, 0.30 m forearm,
  0.045 m elbow offsets), the box as modelled (140 x 60 x 190 mm), the preshape open, the
  simulator's clearance rule.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np

from pbd_grasp.experiments import common, counts
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.planning import experience
from pbd_grasp.vocabulary import DISCARDED_REACH, DISCARDED_TABLE, DYNAMIC, FAILED, FORCE_CLOSURE, PLACED

NAME = "counts-joint"
BOXES = (0.8, 1.0, 1.2)  # uniform scale of the 140 x 60 x 190 mm box
PRESHAPES_RAD = (0.0, 0.3, 0.6)  # proximal angle of the fingers before the approach
# None: the simulator's rule; else the placed palm centre at least this far above the table top [m] (a
# horizontal approach leaves it at the box's mid-height, 95 mm: 0.10 m discards those)
CLEARANCES_M = (None, 0.05, 0.10)
WAM_REACH_M = 0.855  # Barrett WAM: 0.55 m + 0.30 m links with 0.045 m elbow offsets, shoulder to wrist centre
WAM_WRIST_OFFSET_M = 0.136  # palm -> BarrettHand flange 0.076 m, flange -> WAM wrist centre 0.060 m
REACHES_M = (None, 0.65, 0.75, WAM_REACH_M)  # None: no arm
DEFAULT = {"box": 1.0, "preshape": 0.0, "clearance": None, "reach": WAM_REACH_M}
PAPER = {"discarded": 1035, "run": 342, FORCE_CLOSURE: 171, FAILED: 170}
WITHIN = 0.10
TABLE_TOP_Z_M = 0.75


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--box", type=_args.number(0.1, 5.0), nargs="+", default=list(BOXES),
                   help="box scales (each a dynamic sweep)")
    p.add_argument("--preshape-rad", type=_args.number(0.0, 1.5), nargs="+", default=list(PRESHAPES_RAD),
                   help="preshape proximal angles [rad] (each a dynamic sweep)")


def sweep_purpose(box: float, preshape: float) -> str:
    """The purpose of a (box, preshape) sweep: 'learn' for the default, `evaluate counts`' ablation names
    for one changed factor (so their rows are shared), 'ablation:box_<s>+preshape_<a>' for both."""
    parts = ([] if box == 1.0 else [f"box_{box:g}"]) + ([] if preshape == 0.0 else [f"preshape_{preshape:g}"])
    return experience.LEARN if not parts else "ablation:" + "+".join(parts)


def sweep_jobs(ctx: common.Context, box: float, preshape: float):
    """The dynamic rice-box sweep with the box scaled by `box` and the fingers curled to `preshape` [rad]."""
    sim = () if box == 1.0 else (("object_scale", (box, box, box)),)
    scheme = None
    if preshape:
        base = ctx.scheme(counts.GRASP)
        scheme = replace(base, preshape_rad=(base.preshape_rad[0], preshape, preshape, preshape))
    return ctx.learn_jobs(counts.OBJECT, counts.GRASP, counts.VARIANT, DYNAMIC, sim, scheme,
                          sweep_purpose(box, preshape))


def geometry(jobs) -> tuple[np.ndarray, np.ndarray]:
    """(n_jobs,) palm-centre height above the table top [m] of the placed hand (nan when the
    simulator discards the placement) and (n_jobs,) shoulder-to-WAM-wrist-centre distance [m] at
    the start pose. Pure geometry (the hand is placed, nothing is simulated)."""
    from pbd_grasp.robot.sim_settings import params_of
    from pbd_grasp.sim.simulator import HandSimulator
    from pbd_grasp.vocabulary import ObjectPlacement

    job = jobs[0]
    params = replace(params_of(job.settings), arm_base_m=counts.REACH_MODEL["arm_base_m"],
                     wrist_offset_m=WAM_WRIST_OFFSET_M)
    sim = HandSimulator([ObjectPlacement(job.object_name, job.object_pose)], job.variant, job.object_name, params)
    heights, reach = np.full(len(jobs), math.nan), np.zeros(len(jobs))
    for i, j in enumerate(jobs):
        reach[i] = sim.arm_distance_m(j.approach, j.believed_pose())
        if sim.place_hand(j.approach, j.scheme.preshape_rad, j.believed_pose()) == PLACED:
            heights[i] = sim.palm_pose()[0][2] - TABLE_TOP_Z_M
    return heights, reach


def apply_rules(jobs, results, heights: np.ndarray, reach: np.ndarray, clearance: float | None,
                reach_m: float | None) -> list[str]:
    """Every attempt's outcome with the rules applied: out of reach first (discarded_reach), then
    a palm below the clearance (discarded_table), else as the sweep ran it."""
    out = []
    for job, h, r in zip(jobs, heights, reach):
        rows = results.get(job.key, [])
        if reach_m is not None and r > reach_m:
            out += [DISCARDED_REACH] * len(rows)
        elif clearance is not None and not math.isnan(h) and h < clearance:
            out += [DISCARDED_TABLE] * len(rows)
        else:
            out += [row["outcome"] for row in rows]
    return out


def within(t: dict) -> bool:
    """All four of the paper's counts matched within WITHIN (relative)."""
    return all(abs(t[k] - v) <= WITHIN * v for k, v in PAPER.items())


def worst_error(t: dict) -> float:
    """The largest relative difference of the four counts from the paper's."""
    return max(abs(t[k] - v) / v for k, v in PAPER.items())


def label(factor: str, value) -> str:
    """A factor level as text."""
    if factor == "box":
        return f"x{value:g}"
    if factor == "preshape":
        return f"{value:g} rad"
    if value is None:
        return "simulator's" if factor == "clearance" else "no arm"
    return f"{value:.3f} m" if factor == "reach" else f">= {100 * value:g} cm"


def sensitivity(combos: list[dict], factors: dict[str, tuple]) -> list[list]:
    """Per (count, factor): the count at each level of the factor with the others at DEFAULT, and
    the range of the factor's main effect (the mean of the count over every other combination)."""
    rows = []
    for key in PAPER:
        for f, levels in factors.items():
            at_default = []
            means = []
            for v in levels:
                match = [c for c in combos if c[f] == v and all(c[g] == DEFAULT[g] for g in factors if g != f)]
                at_default.append(str(match[0]["t"][key]) if match else "-")
                means.append(np.mean([c["t"][key] for c in combos if c[f] == v]))
            rows.append([key, f, " / ".join(f"{label(f, v)}: {n}" for v, n in zip(levels, at_default)),
                         f"{max(means) - min(means):.0f}"])
    return rows


def run(args) -> dict:
    ctx = common.Context(args)
    factors = {"box": tuple(args.box), "preshape": tuple(args.preshape_rad), "clearance": CLEARANCES_M,
               "reach": REACHES_M}
    combos = []
    for box, pre in itertools.product(factors["box"], factors["preshape"]):
        jobs = sweep_jobs(ctx, box, pre)
        results = ctx.run(jobs, f"5.1 sweep box x{box:g}, preshape {pre:g} rad")
        heights, reach = geometry(jobs)
        for clearance, reach_m in itertools.product(CLEARANCES_M, REACHES_M):
            t = counts.tally(apply_rules(jobs, results, heights, reach, clearance, reach_m))
            combos.append({"box": box, "preshape": pre, "clearance": clearance, "reach": reach_m, "t": t})
    header = ["box", "preshape_rad", "clearance_m", "reach_m", "discarded", DISCARDED_TABLE, DISCARDED_REACH, "run",
              FORCE_CLOSURE, FAILED, "within_10_percent"]
    rows = [[c["box"], c["preshape"], "" if c["clearance"] is None else c["clearance"],
             "" if c["reach"] is None else c["reach"], c["t"]["discarded"], c["t"][DISCARDED_TABLE],
             c["t"][DISCARDED_REACH], c["t"]["run"], c["t"][FORCE_CLOSURE], c["t"][FAILED], int(within(c["t"]))]
            for c in combos]

    def line(c):
        t = c["t"]
        return [label("box", c["box"]), label("preshape", c["preshape"]), label("clearance", c["clearance"]),
                label("reach", c["reach"]), f"{t['discarded']:,}", f"{t['run']:,}", f"{t[FORCE_CLOSURE]:,}",
                f"{t[FAILED]:,}", "yes" if within(t) else ""]

    cols = ["box", "preshape", "clearance", "reach", "discarded", "run", "force closure", "failed grasps",
            "within 10 %"]
    hits = [c for c in combos if within(c["t"])]
    default = next((c for c in combos if all(c[f] == DEFAULT[f] for f in factors)), None)
    fig = common.figure(figsize=(11, 4.2))
    axes = fig.subplots(1, 4, sharey=True)
    for ax, key in zip(axes, PAPER):
        values = [c["t"][key] for c in combos]
        ax.hist(values, bins=20, color="tab:blue", alpha=0.7)
        ax.axvspan(PAPER[key] * (1 - WITHIN), PAPER[key] * (1 + WITHIN), color="tab:green", alpha=0.2,
                   label="paper +-10 %")
        if default is not None:
            ax.axvline(default["t"][key], color="k", ls="--", label="default (WAM)")
        ax.set(xlabel=key, title=f"{key} over {len(combos)} combinations")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("combinations")
    md = ("# Section 5.1 over the unknowns jointly\n\n"
          f"{len(combos)} combinations: box {', '.join(label('box', v) for v in factors['box'])} x preshape "
          f"{', '.join(label('preshape', v) for v in factors['preshape'])} (each a dynamic sweep of "
          f"{len(jobs):,} approaches) x table clearance {', '.join(label('clearance', v) for v in CLEARANCES_M)} "
          f"(palm centre above the table top) x arm reach {', '.join(label('reach', v) for v in REACHES_M)} "
          "(shoulder beside the table to the WAM wrist centre). Paper: 1,035 discarded, 342 run, 171 force "
          "closure, 170 failed.\n\n"
          + (f"Default (a BarrettHand on a Barrett WAM, reach {WAM_REACH_M} m; the box as modelled, preshape open, "
             "the simulator's clearance rule):\n\n" + common.markdown_table(cols, [line(default)]) if default else "")
          + f"\nCombinations within 10 % of all four of the paper's numbers at once: **{len(hits)} of {len(combos)}**"
          + (":\n\n" + common.markdown_table(cols, [line(c) for c in hits]) if hits else ".\n")
          + "\nNearest to the paper (the smallest largest relative difference of the four counts):\n\n"
          + common.markdown_table(cols + ["largest difference"],
                                  [line(c) + [f"{100 * worst_error(c['t']):.0f} %"]
                                   for c in sorted(combos, key=lambda c: worst_error(c["t"]))[:3]])
          + "\nSensitivity: each count at every level of one factor with the others at the default, and the "
            "range of the factor's main effect (the mean over all other combinations):\n\n"
          + common.markdown_table(["count", "factor", "at the default of the others", "main-effect range"],
                                  sensitivity(combos, factors))
          + "\nEvery combination (the CSV has them all):\n\n" + common.markdown_table(cols, [line(c) for c in combos]))
    out = common.write_outputs(ctx, "counts_joint", header, rows, md, fig)
    out.update(combinations=len(combos), within=[{k: c[k] for k in factors} | {"t": c["t"]} for c in hits],
               default=default)
    return out
