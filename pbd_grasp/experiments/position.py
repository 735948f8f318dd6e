"""Position error (paper section 5.2, Figs. 8 and 9): the object is displaced 0-4 cm in a random
direction on the table while the hand plans the learned best grasp for the believed position.

Success = force closure. Kinematic mode reproduces Fig. 8 (training and evaluation kinematic, with
the paper's trained pairs: the precision disc and the two-finger thumb also learned on the primitive
model and evaluated on the detailed one), dynamic mode Fig. 9 (hybrid controller, 5 s) with the
approach chosen as the paper's section 4.2 says: by quality x robustness once position-error trials
exist (`evaluate fig9` makes them for the top approaches), by quality before. The trials are stored
with purpose 'position_error' and give the learned rows their robustness for
`best_approach(..., robust=True)`.
"""
from __future__ import annotations

import numpy as np

from pbd_grasp.experiments import common
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.learning import sweep
from pbd_grasp.planning import experience
from pbd_grasp.vocabulary import BARRETT_GRASPS, DYNAMIC, FORCE_CLOSURE, KINEMATIC, MODES, OBJECTS

NAME = "position"
DEFAULT_CASES = {"kinematic": ["rice_box:two_finger_thumb", "rice_box:precision_disc",
                               "rice_box:wrap", "bottle:wrap"],
                 "dynamic": ["rice_box:two_finger_thumb"]}
# Fig. 8's legend pairs each precision grasp with its "trained" curve: here the same grasp learned
# on the primitive model, evaluated on the detailed one.
DEFAULT_PRIMITIVE_PAIRS = {"kinematic": ["rice_box:precision_disc", "rice_box:two_finger_thumb"], "dynamic": []}
PAPER = {"kinematic": "Fig. 8 gives the rates only as a plot (legend: precision disc, precision disc trained, "
                      "two-finger thumb, two-finger thumb trained, ...); the paper states that power grasps "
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


def direction_seed(ctx: common.Context, purpose: str, obj: str, grasp: str, mode: str) -> int:
    """The seed of the random error directions of (purpose, object, grasp, mode): trials that share
    it meet the same errors (a paired comparison)."""
    return sweep.job_seed(ctx.settings["seed"], purpose, obj, grasp, mode)


def error_jobs(ctx: common.Context, best: dict, obj: str, grasp: str, variant: str, mode: str,
               distances_cm: list[float], trials: int, purpose: str, sim: tuple = (),
               seed: int | None = None) -> list[tuple[float, sweep.GraspJob]]:
    """[(distance [cm], job)]: `best` re-run on `variant` in `mode` (simulator overrides `sim`) under
    `trials` random position errors per distance, drawn from `seed` (default `direction_seed(ctx,
    purpose, obj, grasp, mode)`), so a re-run repeats (and resumes) them and every approach given
    the same seed meets the same errors."""
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    rng = np.random.default_rng(direction_seed(ctx, purpose, obj, grasp, mode) if seed is None else seed)
    out = []
    for d_cm in distances_cm:
        errors = common.random_planar_errors(d_cm / 100.0, trials, rng)
        out += [(d_cm, job) for job in ctx.trials(best, obj, grasp, variant, mode, errors, purpose, sim=sim)]
    return out


def rates_of(pairs: list[tuple[float, sweep.GraspJob]], results: dict) -> list[tuple[float, int, int]]:
    """[(distance [cm], trials, force-closure count)] of `error_jobs`' pairs from their rows."""
    distances = list(dict.fromkeys(d for d, _ in pairs))
    return [(d, sum(1 for dd, _ in pairs if dd == d),
             sum(common.success(results.get(j.key, [])) for dd, j in pairs if dd == d)) for d in distances]


def success_by_distance(ctx: common.Context, best: dict, obj: str, grasp: str, variant: str,
                        mode: str, distances_cm: list[float], trials: int, purpose: str,
                        sim: tuple = (), seed: int | None = None) -> list[tuple[float, int, int]]:
    """Run `error_jobs` (one sweep) and return `rates_of` them."""
    pairs = error_jobs(ctx, best, obj, grasp, variant, mode, distances_cm, trials, purpose, sim, seed)
    results = ctx.run([j for _, j in pairs], f"{obj}/{grasp} {mode} position error{common.sim_label(sim)}")
    return rates_of(pairs, results)


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--mode", default=KINEMATIC, choices=MODES)
    p.add_argument("--variant", default="detailed", choices=("primitive", "detailed"))
    p.add_argument("--case", action="append", metavar="OBJECT:GRASP",
                   help="object and Barrett grasp (repeatable; default depends on --mode)")
    p.add_argument("--primitive-pair", action="append", metavar="OBJECT:GRASP",
                   help="also learn this case on the primitive model and evaluate it on --variant "
                        "(repeatable; default: Fig. 8's precision disc and two-finger thumb in kinematic mode)")
    p.add_argument("--trials", type=_args.count(1, 10_000), default=50, help="random directions per distance")
    p.add_argument("--distances-cm", type=_args.number(0.0, 50.0), nargs="+", default=[0, 1, 2, 3, 4])


def run(args) -> dict:
    ctx = common.Context(args)
    cases = [parse_case(c) for c in (args.case or DEFAULT_CASES[args.mode])]
    pairs = [parse_case(c) for c in (args.primitive_pair if args.primitive_pair is not None
                                     else DEFAULT_PRIMITIVE_PAIRS[args.mode])]
    runs = [(obj, grasp, args.variant) for obj, grasp in cases]
    runs += [(obj, grasp, "primitive") for obj, grasp in pairs if args.variant != "primitive"]
    header = ["object", "grasp", "trained_on", "evaluated_on", "mode", "distance_cm", "trials", FORCE_CLOSURE,
              "success_rate", "source_id", "learned_quality", "ranking"]
    rows, table = [], []
    fig = common.figure(figsize=(6.5, 4.2))
    ax = fig.add_subplot()
    for obj, grasp, trained_on in runs:
        label = f"{obj} / {grasp}" + (" (trained on primitive)" if trained_on != args.variant else "")
        best = ctx.learn(obj, grasp, trained_on, args.mode, robust=args.mode == DYNAMIC)
        if best is None:
            table.append([label, common.NOT_LEARNED] + [""] * (len(args.distances_cm) - 1))
            continue
        rates = success_by_distance(ctx, best, obj, grasp, args.variant, args.mode, args.distances_cm,
                                    args.trials, experience.POSITION_ERROR)
        rows += [[obj, grasp, trained_on, args.variant, args.mode, d, n, k, round(k / n, 3), best["source_id"],
                  round(best["quality"], 5), best["ranking"]] for d, n, k in rates]
        table.append([label] + [f"{100 * k / n:.0f} % ({n})" for _, n, k in rates])
        ax.plot([d for d, _, _ in rates], [100 * k / n for _, n, k in rates],
                "o-" if trained_on == args.variant else "s--", label=label)
    ax.set(xlabel="position error [cm]", ylabel="force-closure grasps [%]", ylim=(-5, 105),
           title=f"Position error, {args.mode} (paper Fig. {8 if args.mode == KINEMATIC else 9})")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    distances = [f"{d:g} cm" for d in args.distances_cm]
    chosen = ("the learned best grasp" if args.mode == KINEMATIC else
              "the learned grasp with the best quality x robustness (position-error force-closure rate; by "
              "quality alone while no trials exist: see the CSV's ranking column)")
    md = (f"# Position error, {args.mode} simulation\n\nSuccess rate (force closure) of {chosen} "
          f"({args.variant} model) under a random position error (trials in brackets).\n\n"
          + common.markdown_table(["case"] + distances, table)
          + f"\nPaper: {PAPER[args.mode]}\n")
    return common.write_outputs(ctx, f"{NAME}_{args.mode}", header, rows, md, fig)
