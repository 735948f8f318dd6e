"""Training on primitive vs detailed object models, evaluated on the detailed model (paper 5.2).

For each case the best approach is learned once on the primitive model and once on the detailed
model; both are then re-run on the detailed model under random position errors. The paper: training
on primitives "does not decrease the grasp success rate by much in most cases", but the solid
primitive of the (hollow) mug "causes problems for some of the precision grasps".
"""
from __future__ import annotations

from pbd_grasp.experiments import common
from pbd_grasp.experiments.position import parse_case, success_by_distance
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.vocabulary import FORCE_CLOSURE, KINEMATIC, MODES, VARIANTS

NAME = "training"
PURPOSE = "training_transfer"
DEFAULT_CASES = ["bottle:wrap", "mug:wrap", "mug:precision_disc", "mug:two_finger_thumb"]
PAPER = ("Paper (section 5.2, values only in Fig. 8): training on the primitive models does not "
         "decrease the success rate by much in most cases; the solid mug primitive causes problems "
         "for some precision grasps.")


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--mode", default=KINEMATIC, choices=MODES)
    p.add_argument("--case", action="append", metavar="OBJECT:GRASP",
                   help=f"object and Barrett grasp (repeatable; default {DEFAULT_CASES})")
    p.add_argument("--trials", type=_args.count(1, 10_000), default=20, help="random directions per distance")
    p.add_argument("--distances-cm", type=_args.number(0.0, 50.0), nargs="+", default=[0, 1, 2, 3, 4])


def run(args) -> dict:
    ctx = common.Context(args)
    cases = [parse_case(c) for c in (args.case or DEFAULT_CASES)]
    header = ["object", "grasp", "trained_on", "evaluated_on", "mode", "distance_cm", "trials",
              FORCE_CLOSURE, "success_rate", "source_id"]
    rows, table = [], []
    fig = common.figure(figsize=(7, 4))
    ax = fig.add_subplot()
    for obj, grasp in cases:
        for trained_on in VARIANTS:
            best = ctx.learn(obj, grasp, trained_on, args.mode)
            if best is None:
                table.append([f"{obj} / {grasp}", trained_on, common.NOT_LEARNED])
                continue
            rates = success_by_distance(ctx, best, obj, grasp, "detailed", args.mode,
                                        args.distances_cm, args.trials, PURPOSE)
            rows += [[obj, grasp, trained_on, "detailed", args.mode, d, n, k, round(k / n, 3),
                      best["source_id"]] for d, n, k in rates]
            table.append([f"{obj} / {grasp}", trained_on]
                         + [f"{100 * k / n:.0f} %" for _, n, k in rates])
            ax.plot([d for d, _, _ in rates], [100 * k / n for _, n, k in rates],
                    "o-" if trained_on == "detailed" else "s--", label=f"{obj} {grasp} ({trained_on})")
    ax.set(xlabel="position error [cm]", ylabel="force-closure grasps [%]", ylim=(-5, 105),
           title="Trained on primitive vs detailed, evaluated on detailed")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    md = (f"# Training on primitive vs detailed models ({args.mode})\n\nSuccess rate on the detailed "
          f"model of the best approach learned on each variant, {args.trials} random position errors "
          "per distance.\n\n"
          + common.markdown_table(["case", "trained on"] + [f"{d:g} cm" for d in args.distances_cm],
                                  table)
          + f"\n{PAPER}\n")
    return common.write_outputs(ctx, f"{NAME}_{args.mode}", header, rows, md, fig)
