"""Position error (paper section 5.2, Figs. 8 and 9): the object is displaced 0-4 cm in a random
direction on the table while the hand plans the learned best grasp for the believed position.

Success = force closure. Kinematic mode reproduces Fig. 8 (training and evaluation kinematic),
dynamic mode Fig. 9 (hybrid controller, 5 s). The trials are stored with purpose 'position_error'
and give the learned rows their robustness for `best_approach(..., robust=True)`.
"""
from __future__ import annotations

import numpy as np

from pbd_grasp import argtypes as _args
from pbd_grasp import experience, sweep
from pbd_grasp.experiments import common
from pbd_grasp.vocabulary import BARRETT_GRASPS, FORCE_CLOSURE, KINEMATIC, MODES, OBJECTS

NAME = "position"
DEFAULT_CASES = {"kinematic": ["rice_box:two_finger_thumb", "rice_box:precision_disc",
                               "rice_box:wrap", "bottle:wrap"],
                 "dynamic": ["rice_box:two_finger_thumb"]}
PAPER = {"kinematic": "Fig. 8 gives the rates only as a plot; the paper states that power grasps "
                      "are more robust to position errors than precision grasps.",
         "dynamic": "Fig. 9 gives the rates only as a plot, from 50, 14, 18, 18 and 12 trials at 0, 1, "
                    "2, 3, 4 cm; the paper states that dynamic simulation with the controller yields "
                    "significantly better grasps than kinematic simulation (Fig. 8)."}


def parse_case(text: str) -> tuple[str, str]:
    """'object:grasp' -> (object, grasp), with a clear error for unknown names."""
    obj, _, grasp = text.partition(":")
    if obj not in OBJECTS or grasp not in BARRETT_GRASPS:
        raise ValueError(f"case {text!r} must be OBJECT:GRASP with OBJECT in {OBJECTS} and GRASP in "
                         f"{BARRETT_GRASPS}")
    return obj, grasp


def success_by_distance(ctx: common.Context, best: dict, obj: str, grasp: str, variant: str,
                        mode: str, distances_cm: list[float], trials: int, purpose: str
                        ) -> list[tuple[float, int, int]]:
    """Re-run `best` on `variant` under `trials` random position errors per distance.

    Returns [(distance [cm], trials, force-closure count)]; the directions are drawn from a seed
    fixed by (sweep seed, object, grasp, mode, purpose), so a re-run repeats (and resumes) them."""
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    rng = np.random.default_rng(sweep.job_seed(ctx.settings["seed"], purpose, obj, grasp, mode))
    out = []
    for d_cm in distances_cm:
        errors = common.random_planar_errors(d_cm / 100.0, trials, rng)
        jobs = ctx.trials(best, obj, grasp, variant, mode, errors, purpose)
        results = ctx.run(jobs, f"{obj}/{grasp} {d_cm:g} cm")
        out.append((d_cm, len(jobs), sum(common.success(results.get(j.key, [])) for j in jobs)))
    return out


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--mode", default=KINEMATIC, choices=MODES)
    p.add_argument("--variant", default="detailed", choices=("primitive", "detailed"))
    p.add_argument("--case", action="append", metavar="OBJECT:GRASP",
                   help="object and Barrett grasp (repeatable; default depends on --mode)")
    p.add_argument("--trials", type=_args.count(1, 10_000), default=50, help="random directions per distance")
    p.add_argument("--distances-cm", type=_args.number(0.0, 50.0), nargs="+", default=[0, 1, 2, 3, 4])


def run(args) -> dict:
    ctx = common.Context(args)
    cases = [parse_case(c) for c in (args.case or DEFAULT_CASES[args.mode])]
    header = ["object", "grasp", "mode", "distance_cm", "trials", FORCE_CLOSURE, "success_rate",
              "source_id", "learned_quality"]
    rows = []
    for obj, grasp in cases:
        best = ctx.learn(obj, grasp, args.variant, args.mode)
        if best is None:
            continue
        for d_cm, n, n_ok in success_by_distance(ctx, best, obj, grasp, args.variant, args.mode,
                                                  args.distances_cm, args.trials,
                                                  experience.POSITION_ERROR):
            rows.append([obj, grasp, args.mode, d_cm, n, n_ok, round(n_ok / n, 3),
                         best["source_id"], round(best["quality"], 5)])
    fig = common.figure(figsize=(6, 4))
    ax = fig.add_subplot()
    for obj, grasp in cases:
        mine = [r for r in rows if (r[0], r[1]) == (obj, grasp)]
        ax.plot([r[3] for r in mine], [100 * r[6] for r in mine], "o-", label=f"{obj} {grasp}")
    ax.set(xlabel="position error [cm]", ylabel="force-closure grasps [%]", ylim=(-5, 105),
           title=f"Position error, {args.mode} (paper Fig. {8 if args.mode == 'kinematic' else 9})")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    distances = [f"{d:g} cm" for d in args.distances_cm]
    table = [[f"{obj} / {grasp}"] + ([f"{100 * r[6]:.0f} % ({r[4]})" for r in rows
                                      if (r[0], r[1]) == (obj, grasp)] or [common.NOT_LEARNED])
             for obj, grasp in cases]
    md = (f"# Position error, {args.mode} simulation\n\nSuccess rate (force closure) of the learned "
          f"best grasp ({args.variant} model) under a random position error (trials in brackets).\n\n"
          + common.markdown_table(["case"] + distances, table)
          + f"\nPaper: {PAPER[args.mode]}\n")
    return common.write_outputs(ctx, f"{NAME}_{args.mode}", header, rows, md, fig)
