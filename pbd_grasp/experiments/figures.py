"""Figs. 6 and 7: the top three approaches of the rice-box fingertip sweep with their final grasps, the
grasp log of a real run, and a Fig.-6-style snapshot of every learned best grasp.

- Fig. 6 (`fig6.png`): the three best dynamically learned approaches of the two-finger thumb on the
  detailed rice box, each as the hand stands after its approach (and retraction) and as the grasp ends
  after the 5-s episode, re-run in this process.
- Fig. 7 (`fig7.png`): pad forces, closure force and joint angles of the third best of them (the one
  the paper logs), executed by the cell itself: hand_sim and hybrid_controller as two node processes
  in the 1 kHz lockstep loop (pbd_grasp.graph.grasp), plotted from the controller's episode log; its
  outcome is compared with the sweep's.
- `best_grasps.png`: the final grasp of the best learned approach of every (object, grasp, model,
  mode) the database holds with the simulator's default settings, re-run: dynamically under the controller or
  closed kinematically, as it was learned.
"""
from __future__ import annotations

import math
from pathlib import Path

from pbd_grasp.experiments import common
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import safefile
from pbd_grasp.planning import experience
from pbd_grasp.vocabulary import DYNAMIC, PLACED, Approach, ObjectPlacement, TablePose

NAME = "grasp-figures"
OBJECT, GRASP, VARIANT = "rice_box", "two_finger_thumb", "detailed"
SNAPSHOT_PX = (320, 240)


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--domain-id", type=_args.domain_id,
                   help="ROS_DOMAIN_ID of the Fig.-7 node processes (default: a private random one)")
    p.add_argument("--no-graph", action="store_true", help="skip Fig. 7 (the run through the node processes)")


def plan_of(best: dict, object_name: str, grasp: str, scheme):
    """The PlannedGrasp that re-runs a learned approach as the sweep ran it (its retraction)."""
    from pbd_grasp.planning.mapping import PlannedGrasp

    approach = Approach(best["theta"], best["phi"], best["psi"], best["standoff"])
    return PlannedGrasp(scheme, object_name, approach, TablePose(0.0, 0.0, 0.0)).with_retraction(best["retraction"])


def rerun(sim, plan, mode: str):
    """Re-run `plan` on the (reset) simulator in `mode`; the outcome (the final grasp stays in `sim`)."""
    from pbd_grasp.learning.execution import approach_object, run_episode

    if mode == DYNAMIC:
        from pbd_grasp.learning.sweep import process_controller

        return run_episode(sim, plan, controller=process_controller())[0]
    placed = approach_object(sim, plan)
    if placed != PLACED:
        from pbd_grasp.vocabulary import GraspOutcome

        return GraspOutcome(placed)
    return sim.kinematic_close(plan.scheme.preshape_rad)


def simulator(object_name: str, variant: str):
    """A simulator with the object alone at the table centre (as the sweeps run it)."""
    from pbd_grasp.sim.simulator import HandSimulator

    return HandSimulator([ObjectPlacement(object_name, TablePose(0.0, 0.0))], variant, object_name)


def angles(best: dict) -> str:
    """'theta, phi, psi deg' of a learned approach."""
    return ", ".join(f"{math.degrees(best[k]):.1f}" for k in ("theta", "phi", "psi")) + " deg"


def fig6(ctx: common.Context, top: list[dict]):
    """The Fig.-6 montage: approach position (top row) and final grasp (bottom row) of each approach."""
    from pbd_grasp.learning.execution import approach_object

    sim = simulator(OBJECT, VARIANT)
    scheme = ctx.scheme(GRASP)
    fig = common.figure(figsize=(3.2 * max(len(top), 1), 5.2))
    axes = fig.subplots(2, max(len(top), 1), squeeze=False)
    outcomes = []
    for k, best in enumerate(top):
        plan = plan_of(best, OBJECT, GRASP, scheme)
        sim.reset([ObjectPlacement(OBJECT, TablePose(0.0, 0.0))], VARIANT, OBJECT)
        approach_object(sim, plan)
        start = sim.snapshot(*SNAPSHOT_PX)
        sim.reset([ObjectPlacement(OBJECT, TablePose(0.0, 0.0))], VARIANT, OBJECT)
        outcome = rerun(sim, plan, DYNAMIC)
        outcomes.append(outcome.outcome)
        for row, image, text in ((0, start, f"{'abc'[k]}) rank {k + 1}: {angles(best)}"),
                                 (1, sim.snapshot(*SNAPSHOT_PX), f"{'def'[k]}) {outcome.outcome}, "
                                                                 f"volume-L1 {outcome.volume_l1:.3f}")):
            axes[row, k].imshow(image)
            axes[row, k].set_title(text, fontsize=8)
            axes[row, k].axis("off")
    fig.suptitle("Fig. 6: top three approaches (top) and final grasps (bottom), rice box, two-finger thumb",
                 fontsize=9)
    return fig, outcomes


def fig7(ctx: common.Context, best: dict, domain_id: int | None, path: Path) -> dict:
    """Execute `best` through the node processes and plot its episode log to `path`; the summary."""
    import os

    from pbd_grasp.graph.grasp import execute
    from pbd_grasp.learning.execution import EpisodeLog
    from pbd_grasp.ros.messages import plan_message
    from pbd_grasp.viz.plots import plot_episode

    plan = plan_message(plan_of(best, OBJECT, GRASP, ctx.scheme(GRASP)), f"fig7_{os.getpid()}", VARIANT)
    out = execute(plan, domain_id=domain_id)
    if not out["episode_log"]:
        raise RuntimeError("the controller wrote no episode log for the Fig.-7 run")
    plot_episode(path, EpisodeLog.load(out["episode_log"]),
                 f"Fig. 7: third best approach ({angles(best)}), node processes: {out['outcome']}")
    return out


def best_grasps(ctx: common.Context):
    """The montage of the final grasp of every learned best approach in the database."""
    conn = experience.connect(ctx.db)
    try:
        cases = conn.execute("SELECT DISTINCT object, grasp, variant, mode FROM attempts WHERE purpose = ? "
                             "ORDER BY object, grasp, variant, mode", (experience.LEARN,)).fetchall()
    finally:
        conn.close()
    found = []
    for obj, grasp, variant, mode in cases:
        best = experience.best_approach(ctx.db, obj, grasp, variant, mode)
        if best is None:
            continue
        sim = simulator(obj, variant)
        outcome = rerun(sim, plan_of(best, obj, grasp, ctx.scheme(grasp)), mode)
        found.append((f"{obj} / {grasp}\n{variant}, {mode}: {outcome.outcome}", sim.snapshot(*SNAPSHOT_PX)))
    columns = 4
    n_rows = max(1, math.ceil(len(found) / columns))
    fig = common.figure(figsize=(3.2 * columns, 2.8 * n_rows))
    axes = fig.subplots(n_rows, columns, squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (text, image) in zip(axes.flat, found):
        ax.imshow(image)
        ax.set_title(text, fontsize=8)
    return fig, [t.replace("\n", " ") for t, _ in found]


def run(args) -> dict:
    ctx = common.Context(args)
    ctx.learn(OBJECT, GRASP, VARIANT, DYNAMIC)
    top = experience.ranked_approaches(ctx.db, OBJECT, GRASP, VARIANT, DYNAMIC, 3)
    safefile.folder(ctx.out)
    figure6, outcomes = fig6(ctx, top)
    safefile.figure(figure6, ctx.out / "fig6.png", root=ctx.out, dpi=100, bbox_inches="tight")
    lines = [f"- Fig. 6 (fig6.png): ranks 1-{len(top)} re-run here: {', '.join(outcomes)}."]
    figure_best, cases = best_grasps(ctx)
    safefile.figure(figure_best, ctx.out / "best_grasps.png", root=ctx.out, dpi=100, bbox_inches="tight")
    graph, failed = None, []
    if not args.no_graph and len(top) >= 3:
        try:
            graph = fig7(ctx, top[2], args.domain_id, ctx.out / "fig7.png")
        except (RuntimeError, TimeoutError, ValueError) as exc:  # NodeDied, GraphTimeout, a refused plan
            failed.append(f"Fig. 7 (node processes): {type(exc).__name__}: {exc}")
            lines.append(f"- Fig. 7: **the run through the node processes failed**: {exc}")
    if graph:
        lines.append(f"- Fig. 7 (fig7.png): rank 3 through hand_sim + hybrid_controller (lockstep): "
                     f"{graph['outcome']}, volume-L1 {graph['volume_l1']:.3f}, contact force "
                     f"{graph['contact_force_n']:.2f} N, {graph['tick_timeouts']} tick timeouts (each a tick "
                     f"stepped on the previous command); the sweep stored {top[2]['outcome']} with volume-L1 "
                     f"{top[2]['quality']:.3f}.")
    lines.append(f"- Every learned best grasp (best_grasps.png): {'; '.join(cases)}.")
    md = "# Figs. 6 and 7\n\n" + "\n".join(lines) + "\n"
    md_path = ctx.out / "grasp_figures.md"
    safefile.write(md_path, md, root=ctx.out)
    return {"markdown": str(md_path), "csv": "", "png": str(ctx.out / "fig6.png"), "table": md,
            "fig6_outcomes": outcomes, "fig7": graph, "best_grasps": cases, "failures": failed}
