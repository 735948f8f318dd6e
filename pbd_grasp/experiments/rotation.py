"""Rotation-error tolerance (paper section 5.2, Table 1), kinematic simulation.

The hand plans the learned best grasp for an object believed to be rotated by e about the table
normal; e runs over -max..+max degrees. The tolerance is the largest k such that every |e| <= k
still gives force closure. Symmetric objects (bottle, orange) should be unaffected.
"""
from __future__ import annotations

import math

import numpy as np

from pbd_grasp.experiments import common
from pbd_grasp.experiments.position import parse_case
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.vocabulary import FORCE_CLOSURE, KINEMATIC, SYMMETRIC_OBJECTS, TablePose

NAME = "rotation"
PURPOSE = "rotation_error"
# Table 1 of the paper [deg]; the symmetric objects are "unaffected" (text of section 5.2).
PAPER_DEG = {("zip_disc_box", "wrap"): "3", ("rice_box", "wrap"): "17", ("mug", "wrap"): "12",
             ("mug", "precision_disc"): "0", ("mug", "two_finger_thumb"): "6",
             ("bottle", "wrap"): "unaffected (symmetric)",
             ("orange", "precision_disc"): "unaffected (symmetric)"}


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--case", action="append", metavar="OBJECT:GRASP",
                   help="object and Barrett grasp (repeatable; default: Table 1 + bottle, orange)")
    p.add_argument("--max-deg", type=_args.count(0, 180), default=30, help="largest rotation error tried [deg]")
    p.add_argument("--variant", default="detailed", choices=("primitive", "detailed"))


def tolerance_deg(errors_deg: list[int], ok: list[bool]) -> int | None:
    """Largest k with success at every |e| <= k; None when even e = 0 fails."""
    by_error = dict(zip(errors_deg, ok))
    if not by_error.get(0, False):
        return None
    k = 0
    while by_error.get(k + 1, False) and by_error.get(-(k + 1), False):
        k += 1
    return k


def run(args) -> dict:
    ctx = common.Context(args)
    cases = [parse_case(c) for c in (args.case or [f"{o}:{g}" for o, g in PAPER_DEG])]
    if args.max_deg < 1:
        raise ValueError(f"--max-deg must be >= 1, got {args.max_deg}")
    errors_deg = list(range(-args.max_deg, args.max_deg + 1))
    header = ["object", "grasp", "error_deg", FORCE_CLOSURE, "quality"]
    rows, table = [], []
    fig = common.figure(figsize=(7, 4))
    ax = fig.add_subplot()
    for i, (obj, grasp) in enumerate(cases):
        best = ctx.learn(obj, grasp, args.variant, KINEMATIC)
        if best is None:
            table.append([obj, grasp, PAPER_DEG.get((obj, grasp), "-"), common.NOT_LEARNED, "-", ""])
            continue
        errors = [TablePose(0.0, 0.0, math.radians(e)) for e in errors_deg]
        jobs = ctx.trials(best, obj, grasp, args.variant, KINEMATIC, errors, PURPOSE)
        results = ctx.run(jobs, f"{obj}/{grasp} rotation")
        ok = [common.success(results.get(j.key, [])) for j in jobs]
        quality = [results[j.key][-1]["quality"] if j.key in results else 0.0 for j in jobs]
        rows += [[obj, grasp, e, int(s), round(q, 6)] for e, s, q in zip(errors_deg, ok, quality)]
        tol = tolerance_deg(errors_deg, ok)
        ours = "fails at 0" if tol is None else (f">= {tol}" if tol == args.max_deg else str(tol))
        sym = "symmetric" if obj in SYMMETRIC_OBJECTS else ""
        table.append([obj, grasp, PAPER_DEG.get((obj, grasp), "-"), ours,
                      f"{100 * np.mean(ok):.0f} %", sym])
        ax.plot(errors_deg, np.array(ok, dtype=float) + 0.04 * i, ".-", label=f"{obj} {grasp}")
    ax.set(xlabel="rotation error [deg]", ylabel="force closure (offset per case)",
           title="Rotation error (paper Table 1)")
    ax.legend(fontsize=7)
    md = ("# Rotation error tolerance (kinematic)\n\nLargest rotation error (degrees) for which every "
          f"error of that size or smaller still gives force closure; tried -{args.max_deg}.."
          f"+{args.max_deg} deg in 1-deg steps on the {args.variant} model.\n\n"
          + common.markdown_table(["object", "grasp", "paper [deg]", "ours [deg]",
                                   f"success over +-{args.max_deg} deg", "note"], table))
    return common.write_outputs(ctx, NAME, header, rows, md, fig)
