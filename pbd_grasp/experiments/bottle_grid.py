"""Bottle wrap grasp from positions on a 20 mm grid around the palm (paper section 5.2, Fig. 10).

The hand plans the wrap for the bottle centred in front of the palm (the mapping's default side
approach) while the bottle actually stands displaced by (x, y) in the palm frame: x across the palm,
y along the approach away from the palm. Note: as everywhere in this cell, the hand moves along its
approach until (just before) contact, so a displacement along y is partly taken up by the approach;
the paper's Fig. 10 keeps the hand where it was for (0, 0).
"""
from __future__ import annotations

import math

import numpy as np

from pbd_grasp import argtypes as _args
from pbd_grasp import sweep
from pbd_grasp.experiments import common
from pbd_grasp.vocabulary import DYNAMIC, FORCE_CLOSURE, MODES, TablePose

NAME = "bottle-grid"
PURPOSE = "bottle_grid"
PAPER = ("Paper (Fig. 10, plot only): success = force closure as a function of the bottle position; "
         "(0, 0) is right in front of the palm, a fraction of a millimetre away; \"the position of the "
         "bottle does not need to be very accurate\"; the inset shows the final grasp from (40, 40) mm.")


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--mode", default=DYNAMIC, choices=MODES)
    p.add_argument("--variant", default="detailed", choices=("primitive", "detailed"))
    p.add_argument("--spacing-mm", type=_args.number(0.0, 200.0, open_low=True), default=20.0,
                   help="grid spacing [mm] (paper: 20)")
    p.add_argument("--half-extent-mm", type=_args.number(0.0, 200.0), default=60.0, help="grid half width [mm]")


def grid_mm(spacing_mm: float, half_extent_mm: float) -> np.ndarray:
    """(n,) grid coordinates [mm]: multiples of the spacing in [-half_extent, half_extent]."""
    if not (spacing_mm > 0 and half_extent_mm >= 0):
        raise ValueError(f"need spacing_mm > 0 and half_extent_mm >= 0, got {spacing_mm}, "
                         f"{half_extent_mm}")
    k = int(math.floor(half_extent_mm / spacing_mm + 1e-9))
    return spacing_mm * np.arange(-k, k + 1)


def run(args) -> dict:
    from pbd_grasp.mapping import GraspMapping

    ctx = common.Context(args)
    approach = GraspMapping.load().defaults[("bottle", "wrap")]
    nominal = TablePose(*(float(v) for v in ctx.settings["object_pose"]))
    # Palm frame on the table: u points from the bottle to the palm, lateral = e_phi (rotated by the
    # nominal pose's phi: the approach is in the bottle's frame).
    az = approach.phi + nominal.phi
    u, lateral = np.array([math.cos(az), math.sin(az)]), np.array([-math.sin(az), math.cos(az)])
    xs = grid_mm(args.spacing_mm, args.half_extent_mm)
    cells, jobs = [], []
    scheme = ctx.scheme("wrap")
    for y in xs:
        for x in xs:
            shift = (x * lateral - y * u) / 1000.0  # [m]: y > 0 moves the bottle away from the palm
            true = TablePose(nominal.x + shift[0], nominal.y + shift[1], nominal.phi)
            job = sweep.GraspJob("bottle", args.variant, args.mode, approach, scheme,
                                 sweep.learn_retractions(scheme, args.mode, 1), true,
                                 TablePose(-shift[0], -shift[1], 0.0), purpose=PURPOSE,
                                 seed=sweep.job_seed(ctx.settings["seed"], PURPOSE, x, y))
            cells.append((x, y))
            jobs.append(job)
    results = ctx.run(jobs, "bottle grid")
    header = ["x_mm", "y_mm", "outcome", "epsilon_l1", FORCE_CLOSURE]
    rows, ok = [], {}
    for (x, y), job in zip(cells, jobs):
        r = results[job.key][-1]
        ok[(x, y)] = r["outcome"] == FORCE_CLOSURE
        rows.append([x, y, r["outcome"], round(r["epsilon_l1"], 6), int(ok[(x, y)])])
    fig = common.figure(figsize=(5, 4.5))
    ax = fig.add_subplot()
    image = np.array([[ok[(x, y)] for x in xs] for y in xs], dtype=float)
    half = args.spacing_mm / 2
    ax.imshow(image, origin="lower", cmap="RdYlGn", vmin=0, vmax=1,
              extent=(xs[0] - half, xs[-1] + half, xs[0] - half, xs[-1] + half))
    ax.set(xlabel="x across the palm [mm]", ylabel="y away from the palm [mm]",
           title=f"Bottle wrap, {args.mode}: force closure (green) (paper Fig. 10)")
    table = [[f"y = {y:g}"] + ["FC" if ok[(x, y)] else "-" for x in xs] for y in xs[::-1]]
    n_ok = sum(ok.values())
    md = (f"# Bottle wrap grasp on a {args.spacing_mm:g} mm grid ({args.mode})\n\n"
          f"FC = force closure. {n_ok} of {len(ok)} positions succeed "
          f"({100 * n_ok / len(ok):.0f} %).\n\n"
          + common.markdown_table(["[mm]"] + [f"x = {x:g}" for x in xs], table)
          + f"\n{PAPER}\n")
    return common.write_outputs(ctx, f"bottle_grid_{args.mode}", header, rows, md, fig)
