"""Bottle wrap grasp from positions on a 20 mm grid in front of the palm (paper section 5.2, Fig. 10).

The paper: "In the initial position, the bottle was centered with respect to the palm and a fraction
of a millimeter away. It was then repositioned at positions in a grid with 20 mm spacing and another
grasp was performed." So (`--hand fixed`, the default) the hand is placed once, by the approach
search against the bottle at its nominal pose (the mapping's default side approach), and stays there
while the bottle stands displaced by (x, y) in the palm frame: x across the palm, y along the approach
away from the palm (y >= 0: a cell with y < 0 would put the bottle inside the palm). `--hand
reapproach` is this cell's earlier variant: the hand plans for the nominal pose but moves along its
approach until (just before) contact with the bottle where it really stands, so a displacement along
y is taken up by the approach; its grid spans y < 0 too.
"""
from __future__ import annotations

import math

import numpy as np

from pbd_grasp.experiments import common
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.learning import sweep
from pbd_grasp.vocabulary import DISCARDED_REACH, DYNAMIC, FORCE_CLOSURE, MODES, TablePose

NAME = "bottle-grid"
PURPOSE = "bottle_grid"  # --hand reapproach
PURPOSE_FIXED = "bottle_grid_fixed_hand"  # --hand fixed (the paper's protocol)
FIXED, REAPPROACH = "fixed", "reapproach"
PAPER = ("Paper (Fig. 10, plot only): success = force closure as a function of the bottle position; "
         "(0, 0) is right in front of the palm, a fraction of a millimetre away; \"the position of the "
         "bottle does not need to be very accurate\"; the inset shows the final grasp from (40, 40) mm.")


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--mode", default=DYNAMIC, choices=MODES)
    p.add_argument("--variant", default="detailed", choices=("primitive", "detailed"))
    p.add_argument("--spacing-mm", type=_args.number(0.0, 200.0, open_low=True), default=20.0,
                   help="grid spacing [mm] (paper: 20)")
    p.add_argument("--half-extent-mm", type=_args.number(0.0, 200.0), default=60.0,
                   help="grid half width [mm] (x in +-this; y in 0..this with --hand fixed, else +-this)")
    p.add_argument("--hand", default=FIXED, choices=(FIXED, REAPPROACH),
                   help="fixed: the hand placed once for the nominal bottle (paper); reapproach: the hand "
                        "moves to contact with the displaced bottle")


def grid_mm(spacing_mm: float, half_extent_mm: float) -> np.ndarray:
    """(n,) grid coordinates [mm]: multiples of the spacing in [-half_extent, half_extent]."""
    if not (spacing_mm > 0 and half_extent_mm >= 0):
        raise ValueError(f"need spacing_mm > 0 and half_extent_mm >= 0, got {spacing_mm}, "
                         f"{half_extent_mm}")
    k = int(math.floor(half_extent_mm / spacing_mm + 1e-9))
    return spacing_mm * np.arange(-k, k + 1)


def grid_jobs(ctx: common.Context, mode: str, variant: str, spacing_mm: float, half_extent_mm: float,
              hand: str) -> tuple[np.ndarray, np.ndarray, list[tuple[float, float]], list[sweep.GraspJob]]:
    """The grid's x and y values [mm], its cells (x, y) and one job per cell: the bottle truly at the
    nominal pose shifted by (x, y) in the palm frame, the hand planning for the nominal pose (error =
    -shift), placed once for it (hand 'fixed') or re-approaching (hand 'reapproach')."""
    from pbd_grasp.planning.mapping import GraspMapping

    approach = GraspMapping.load(ctx.mapping).defaults[("bottle", "wrap")]
    nominal = TablePose(*(float(v) for v in ctx.settings["object_pose"]))
    # Palm frame on the table: u points from the bottle to the palm, lateral = e_phi (rotated by the
    # nominal pose's phi: the approach is in the bottle's frame).
    az = approach.phi + nominal.phi
    u, lateral = np.array([math.cos(az), math.sin(az)]), np.array([-math.sin(az), math.cos(az)])
    xs = grid_mm(spacing_mm, half_extent_mm)
    ys = xs[xs >= 0] if hand == FIXED else xs
    purpose = PURPOSE_FIXED if hand == FIXED else PURPOSE
    scheme = ctx.scheme("wrap")
    cells, jobs = [], []
    for y in ys:
        for x in xs:
            shift = (x * lateral - y * u) / 1000.0  # [m]: y > 0 moves the bottle away from the palm
            true = TablePose(nominal.x + shift[0], nominal.y + shift[1], nominal.phi)
            jobs.append(sweep.GraspJob("bottle", variant, mode, approach, scheme,
                                       sweep.learn_retractions(scheme, mode, 1), true,
                                       TablePose(-shift[0], -shift[1], 0.0), purpose=purpose,
                                       seed=sweep.job_seed(ctx.settings["seed"], PURPOSE, x, y),
                                       fixed_hand=hand == FIXED))
            cells.append((float(x), float(y)))
    return xs, ys, cells, jobs


def run(args) -> dict:
    ctx = common.Context(args)
    xs, ys, cells, jobs = grid_jobs(ctx, args.mode, args.variant, args.spacing_mm, args.half_extent_mm, args.hand)
    results = ctx.run(jobs, f"bottle grid ({args.hand} hand)")
    header = ["x_mm", "y_mm", "outcome", "epsilon_l1", FORCE_CLOSURE]
    rows, ok, inside = [], {}, set()
    for (x, y), job in zip(cells, jobs):
        r = results[job.key][-1]
        ok[(x, y)] = r["outcome"] == FORCE_CLOSURE
        if r["outcome"] == DISCARDED_REACH:  # the bottle there would stand inside the open fingers
            inside.add((x, y))
        rows.append([x, y, r["outcome"], round(r["epsilon_l1"], 6), int(ok[(x, y)])])
    fig = common.figure(figsize=(5, 4.5 * len(ys) / len(xs) + 1))
    ax = fig.add_subplot()
    image = np.array([[np.nan if (x, y) in inside else float(ok[(x, y)]) for x in xs] for y in ys])
    half = args.spacing_mm / 2
    ax.imshow(np.ma.masked_invalid(image), origin="lower", cmap="RdYlGn", vmin=0, vmax=1,
              extent=(xs[0] - half, xs[-1] + half, ys[0] - half, ys[-1] + half))
    label = "hand placed once for (0, 0)" if args.hand == FIXED else "hand re-approaches"
    ax.set(xlabel="x across the palm [mm]", ylabel="y away from the palm [mm]", facecolor="0.8",
           title=f"Bottle wrap, {args.mode}, {label}:\nforce closure green, inside the hand grey (paper Fig. 10)")
    table = [[f"y = {y:g}"] + ["in hand" if (x, y) in inside else "FC" if ok[(x, y)] else "-" for x in xs]
             for y in ys[::-1]]
    n_ok, n_run = sum(ok.values()), len(ok) - len(inside)
    protocol = ("The hand is placed once, for the bottle at (0, 0), and stays there (the paper's protocol)."
                if args.hand == FIXED else "The hand plans for (0, 0) but re-approaches the displaced bottle "
                "until contact (not the paper's protocol).")
    excluded = (f" {len(inside)} cells would put the bottle inside the open hand (its fingers stand in front of "
                "the palm), so they are not grasped (\"in hand\")." if inside else "")
    md = (f"# Bottle wrap grasp on a {args.spacing_mm:g} mm grid ({args.mode}, {label})\n\n{protocol}{excluded} "
          f"FC = force closure. {n_ok} of {n_run} positions succeed ({100 * n_ok / max(n_run, 1):.0f} %).\n\n"
          + common.markdown_table(["[mm]"] + [f"x = {x:g}" for x in xs], table)
          + f"\n{PAPER}\n")
    suffix = "" if args.hand == FIXED else "_reapproach"
    out = common.write_outputs(ctx, f"bottle_grid_{args.mode}{suffix}", header, rows, md, fig)
    out.update(success=n_ok, cells=n_run, inside_hand=len(inside))
    return out
