"""Table 1 with its spread: the rotation-error tolerance of the top k learned approaches of each
(object, grasp), k = 1, 5, 10 (median and range), and for the mug's precision disc the geometry that
decides it: which hand link touches the mug where (the distance of each contact from the mug's axis:
the cup's wall is 40 mm from it, the handle beyond) at each rotation error, and where a contact is lost.

The protocol is `evaluate rotation`'s (kinematic, detailed model, -max..+max deg in 1-deg steps, the
tolerance the largest k with force closure at every |e| <= k); one tolerance per approach, so the
spread says how much a cell of Table 1 hangs on which approach the grid and the quality measure picked.
"""
from __future__ import annotations

import math

import numpy as np

from pbd_grasp.experiments import common
from pbd_grasp.experiments.position import parse_case
from pbd_grasp.experiments.rotation import PAPER_DEG, PURPOSE, tolerance_deg
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.planning import experience
from pbd_grasp.vocabulary import FORCE_CLOSURE, KINEMATIC, PLACED, ObjectPlacement, TablePose

NAME = "rotation-spread"
KS = (1, 5, 10)
MUG_WALL_M = 0.040  # the mug's outer radius
HANDLE_BEYOND_M = 0.042  # a contact farther than this from the mug's axis is on the handle (2 mm margin)
GEOMETRY_CASE = ("mug", "precision_disc")
GEOMETRY_STEP_DEG = 5
GEOMETRY_MAX_DEG = 90


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--case", action="append", metavar="OBJECT:GRASP",
                   help="object and Barrett grasp (repeatable; default: Table 1 + bottle, orange)")
    p.add_argument("--max-deg", type=_args.count(1, 180), default=30, help="largest rotation error tried [deg]")
    p.add_argument("--top", type=_args.count(1, 100), default=max(KS), help="approaches per case")
    p.add_argument("--no-geometry", action="store_true", help="skip the mug precision-disc contact study")


def spread(values: list[int | None], k: int, max_deg: int) -> str:
    """'median [min-max]' of the first k tolerances ('>= max' for one that never failed, 'fails at 0'
    counted as -1)."""
    v = [(-1 if t is None else t) for t in values[:k]]
    if not v:
        return "-"

    def text(x: float) -> str:
        return "fails at 0" if x < 0 else (f">= {x:g}" if x >= max_deg else f"{x:g}")
    if len(set(v)) == 1:
        return text(v[0]) + ("" if len(v) == 1 else f" (all {len(v)})")
    return f"{text(float(np.median(v)))} [{text(min(v))}-{text(max(v))}] ({len(v)})"


def replay(sim, best: dict, object_name: str, scheme, error_rad: float):
    """The kinematic rotation trial of `best` at `error_rad` in this process, as the sweep runs it
    (place for the believed pose, retract, close); (outcome, contacts) with contacts None when the
    placement is refused."""
    from pbd_grasp.vocabulary import Approach, GraspOutcome

    sim.reset([ObjectPlacement(object_name, TablePose(0.0, 0.0))], "detailed", object_name)
    approach = Approach(best["theta"], best["phi"], best["psi"], best["standoff"])
    placed = sim.place_hand(approach, scheme.preshape_rad, TablePose(0.0, 0.0, error_rad))
    if placed != PLACED:
        return GraspOutcome(placed), None
    if best["retraction"] > 0:
        sim.retract(best["retraction"])
    outcome = sim.kinematic_close(scheme.preshape_rad)
    return outcome, outcome.contacts


def mug_geometry(ctx: common.Context, best: dict, path) -> dict:
    """Contacts of the mug precision disc's best approach over -90..90 deg: per error, the touching hand
    links and each contact's distance from the mug's axis; the figure at `path`; the summary."""
    from pbd_grasp.sim.simulator import HandSimulator

    obj, grasp = GEOMETRY_CASE
    scheme = ctx.scheme(grasp)
    sim = HandSimulator([ObjectPlacement(obj, TablePose(0.0, 0.0))], "detailed", obj)
    centre = np.array([sim.object_pose(obj).x, sim.object_pose(obj).y])  # the mug's axis (its frame's origin)
    rows = []
    for e in range(-GEOMETRY_MAX_DEG, GEOMETRY_MAX_DEG + 1, GEOMETRY_STEP_DEG):
        outcome, contacts = replay(sim, best, obj, scheme, math.radians(e))
        if contacts is None:
            rows.append({"error_deg": e, "outcome": outcome.outcome, "bodies": (), "radii_mm": ()})
            continue
        radii = tuple(float(1000 * np.linalg.norm(p[:2] - centre)) for p in contacts.positions_m)
        rows.append({"error_deg": e, "outcome": outcome.outcome, "bodies": tuple(contacts.bodies), "radii_mm": radii})
    fig = common.figure(figsize=(8, 4))
    ax = fig.add_subplot()
    bodies = sorted({b for r in rows for b in r["bodies"]})
    for i, b in enumerate(bodies):
        xs = [r["error_deg"] for r in rows for bb, _ in zip(r["bodies"], r["radii_mm"]) if bb == b]
        ys = [rad for r in rows for bb, rad in zip(r["bodies"], r["radii_mm"]) if bb == b]
        ax.plot(np.array(xs) + 0.6 * (i - len(bodies) / 2), ys, "o", ms=4, label=b)
    ax.axhline(1000 * MUG_WALL_M, color="k", ls="--", lw=1, label="mug wall (40 mm); beyond: handle")
    for r in rows:
        if r["outcome"] != FORCE_CLOSURE:
            ax.axvspan(r["error_deg"] - GEOMETRY_STEP_DEG / 2, r["error_deg"] + GEOMETRY_STEP_DEG / 2, color="tab:red",
                       alpha=0.12, lw=0)
    ax.set(xlabel="rotation error [deg] (red: no force closure)", ylabel="contact distance from the mug axis [mm]",
           title="mug / precision disc, best approach: where each link touches")
    ax.legend(fontsize=6, ncol=2)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    lost = []
    for prev, cur in zip(rows, rows[1:]):
        for side, a, b in (("+", prev, cur), ("-", cur, prev)):
            if abs(b["error_deg"]) <= abs(a["error_deg"]):
                continue
            gone = sorted(set(a["bodies"]) - set(b["bodies"]))
            if gone or a["outcome"] != b["outcome"]:
                lost.append(f"{a['error_deg']:+d} -> {b['error_deg']:+d} deg: {a['outcome']} -> {b['outcome']}"
                            + (f", loses {', '.join(gone)}" if gone else ""))
    at0 = next(r for r in rows if r["error_deg"] == 0)
    handle = sum(rad > 1000 * HANDLE_BEYOND_M for rad in at0["radii_mm"])
    return {"rows": rows, "lost": lost, "at0": at0, "handle_contacts_at0": handle}


def run(args) -> dict:
    ctx = common.Context(args)
    cases = [parse_case(c) for c in (args.case or [f"{o}:{g}" for o, g in PAPER_DEG])]
    errors_deg = list(range(-args.max_deg, args.max_deg + 1))
    rows, table, best_of = [], [], {}
    for obj, grasp in cases:
        ctx.learn(obj, grasp, "detailed", KINEMATIC)
        top = experience.ranked_approaches(ctx.db, obj, grasp, "detailed", KINEMATIC, args.top)
        if not top:
            table.append([obj, grasp, PAPER_DEG.get((obj, grasp), "-"), common.NOT_LEARNED, "", ""])
            continue
        best_of[(obj, grasp)] = top[0]
        jobs = {b["source_id"]: ctx.trials(b, obj, grasp, "detailed", KINEMATIC,
                                           [TablePose(0.0, 0.0, math.radians(e)) for e in errors_deg], PURPOSE)
                for b in top}
        results = ctx.run([j for js in jobs.values() for j in js], f"{obj}/{grasp} rotation, top {len(top)}")
        tols = []
        for rank, b in enumerate(top, start=1):
            ok = [common.success(results.get(j.key, [])) for j in jobs[b["source_id"]]]
            tol = tolerance_deg(errors_deg, ok)
            tols.append(tol)
            rows.append([obj, grasp, rank, b["source_id"], round(math.degrees(b["theta"]), 1),
                         round(math.degrees(b["phi"]), 1), round(math.degrees(b["psi"]), 1), round(b["quality"], 5),
                         "" if tol is None else tol, round(float(np.mean(ok)), 3)])
        table.append([obj, grasp, PAPER_DEG.get((obj, grasp), "-")] + [spread(tols, k, args.max_deg) for k in KS])
    md = ("# Table 1 with its spread over the top approaches\n\nRotation-error tolerance [deg] of the top k "
          f"approaches (by quality) of each case, kinematic, detailed model, -{args.max_deg}..+{args.max_deg} deg: "
          "median [range] (approaches).\n\n"
          + common.markdown_table(["object", "grasp", "paper"] + [f"k = {k}" for k in KS], table))
    fig = common.figure(figsize=(8, 4))
    ax = fig.add_subplot()
    for i, (obj, grasp) in enumerate(cases):
        tol = [r[8] for r in rows if (r[0], r[1]) == (obj, grasp)]
        tol = [-1 if t == "" else t for t in tol]
        ax.plot(np.full(len(tol), i) + np.linspace(-0.2, 0.2, len(tol)), tol, "o", ms=4)
        paper = PAPER_DEG.get((obj, grasp), "")
        if paper.isdigit():
            ax.plot([i - 0.3, i + 0.3], [int(paper)] * 2, "k-", lw=2)
    ax.set_xticks(range(len(cases)), [f"{o}\n{g}" for o, g in cases], fontsize=7)
    ax.set(ylabel="rotation tolerance [deg] (-1: fails at 0)", title="Table 1: each of the top approaches (dots), "
           "paper (bars)")
    ax.grid(alpha=0.3)
    out = common.write_outputs(ctx, "rotation_spread", ["object", "grasp", "rank", "source_id", "theta_deg", "phi_deg",
                                                        "psi_deg", "quality", "tolerance_deg", "success_share"],
                               rows, md, fig)
    if not args.no_geometry and GEOMETRY_CASE in best_of:
        geo = mug_geometry(ctx, best_of[GEOMETRY_CASE], ctx.out / "rotation_mug_precision_disc.png")
        at0 = geo["at0"]
        text = ("\n## Mug / precision disc: the geometry\n\nThe best approach at 0 deg touches with "
                + ", ".join(f"{b} ({r:.0f} mm)" for b, r in zip(at0["bodies"], at0["radii_mm"]))
                + f" from the mug's axis: {geo['handle_contacts_at0']} of {len(at0['bodies'])} contacts beyond the "
                  f"mug's 40-mm wall (more than 42 mm from its axis), on the handle. Over "
                  f"-{GEOMETRY_MAX_DEG}..+{GEOMETRY_MAX_DEG} deg in "
                  f"{GEOMETRY_STEP_DEG}-deg steps (away from 0):\n\n"
                + ("\n".join(f"- {line}" for line in geo["lost"]) or "- no contact is lost")
                + "\n\n![rotation_mug_precision_disc.png](rotation_mug_precision_disc.png)\n")
        md += text
        (ctx.out / "rotation_spread.md").write_text(md, encoding="utf-8")
        out["table"] = md
        out["geometry"] = {"lost": geo["lost"], "at0": at0, "handle_contacts_at0": geo["handle_contacts_at0"]}
    return out
