"""Breakaway on and off, side by side: the section-5.1 sweep and the Fig.-9 protocol (paper section 3).

The paper's controller model couples each finger's two joints by a fixed relation ("the BarrettHand
is modeled such that the two joint angles of each finger have a fixed relation"); this cell's hand
has the BH8-280's TorqueSwitch: once a proximal link is pressed by more than breakaway_force_n, it
stops and the distal link closes on alone. `SimParams(breakaway=False)` keeps the 1:3 coupling at any
force in the dynamic step (the paper's model); the kinematic closes stay GraspIt!'s auto-grasp, whose
Barrett fingers break away (as the paper's kinematic simulations did in GraspIt!). Both models run the
rice-box fingertip sweep (counts as section 5.1) and the Fig.-9 protocol (`evaluate fig9`) over their
own top approaches.
"""
from __future__ import annotations

from pbd_grasp.experiments import common, counts, fig9
from pbd_grasp.robot.sim_settings import SimParams
from pbd_grasp.vocabulary import DYNAMIC, FAILED, FORCE_CLOSURE, SIMULATION_ERROR

NAME = "breakaway"
MODELS = (("breakaway on (the BH8-280's TorqueSwitch)", (("breakaway", True),)),
          ("breakaway off (fixed 1:3 coupling, the paper's model)", (("breakaway", False),)))


def add_arguments(p) -> None:
    fig9.add_protocol_arguments(p)


def run(args) -> dict:
    ctx = common.Context(args)
    header = ["", "discarded", "run", "force closure", "failed grasps", "simulation error", "FC share of run"]
    paper = counts.PAPER
    table = [["paper", f"{paper['discarded']:,}", f"{paper['run']:,}", f"{paper[FORCE_CLOSURE]}",
              f"{paper[FAILED]}", f"{paper[SIMULATION_ERROR]}", "50 %"]]
    protocol_rows, csv_rows, results = [], [], {}
    fig = common.figure(figsize=(12, 4.5))
    axes = fig.subplots(1, 2, sharey=True)
    default = SimParams().breakaway
    for ax, (name, sim) in zip(axes, MODELS):
        label = name + (" (default)" if dict(sim)["breakaway"] == default else "")
        jobs = ctx.learn_jobs(counts.OBJECT, counts.GRASP, counts.VARIANT, DYNAMIC, sim)
        t = counts.tally(counts.outcomes_of(jobs, ctx.run(jobs, f"learn rice_box{common.sim_label(sim)}")))
        table.append([label, f"{t['discarded']:,}", f"{t['run']:,}", f"{t[FORCE_CLOSURE]:,}", f"{t[FAILED]:,}",
                      f"{t[SIMULATION_ERROR]:,}", f"{100 * t['fc_share']:.0f} %"])
        result = fig9.protocol(ctx, args.top, args.trials, args.distances_cm, sim)
        head, rows = fig9.summary_table(result)
        protocol_rows += [[label + ": " + r[0]] + r[1:] for r in rows]
        csv_rows += fig9.csv_rows(result, label)
        fig9.plot(ax, result, label.split(" (")[0])
        results[label] = {"counts": t, "tests": result["tests"], "verdict": fig9.verdict(result["tests"])}
    md = ("# Breakaway on and off (section 5.1 sweep and Fig. 9 protocol)\n\n"
          + common.markdown_table(header, table)
          + f"\nFig. 9 protocol, top {args.top}, {args.trials} random directions per distance:\n\n"
          + common.markdown_table(["curve"] + head[1:], protocol_rows)
          + "\n" + "\n".join(f"- {label}: {r['verdict']}" for label, r in results.items()) + "\n")
    out = common.write_outputs(ctx, NAME, fig9.CSV_HEADER, csv_rows, md, fig)
    out["models"] = results
    return out
