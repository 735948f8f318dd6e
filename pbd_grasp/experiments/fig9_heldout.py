"""Fig. 9 without selection bias: each mode's approach chosen on training trials, compared on fresh
held-out trials (paper section 5.2, "dynamic simulation and the controller yields significantly better
grasps than using purely kinematic simulation").

Decided before the run (so that the answer cannot pick the method):
- Candidates: the top N learned approaches of the rice-box fingertip sweep (two-finger thumb, detailed
  model) in each mode, by quality (volume-L1). Training trials: `--train-trials` random position errors
  per distance, the same errors for every candidate of both modes (the dynamic ones are `evaluate
  fig9`'s own trials, so nothing runs twice). Each mode's pick is the candidate with the best quality x
  force-closure rate of its training trials (the paper's section 4.2 rule, `best_approach(robust=True)`).
- Held-out trials: new error directions from their own seed (purpose 'fig9_heldout', never used for a
  choice), `--heldout-trials` per non-zero distance; at 0 cm every trial is the same position (no
  error), so it runs twice (the simulation is deterministic: both agree) and counts as one position.
  The paper's 50/14/18/18/12 trials at 0-4 cm are the first 14/18/18/12 held-out trials of each distance.
- Curves: (a) the kinematically chosen approach closed kinematically, (b) the dynamically chosen one
  closed dynamically, (c) each chosen approach closed the other way too (the paper's reading: one
  approach, both modes). Rates with Wilson 95 % intervals.
- Test: one-sided exact McNemar test of "(b) succeeds more often than (a)" over the held-out trials of
  1-4 cm pooled (the trials are paired: the same error for both), effect size the difference of the
  rates with Newcombe's 95 % interval and Cohen's h; alpha = 0.05. The same for (c): the one approach
  dynamically vs kinematically.
- Finger coupling: each model (`--coupling`) is run as its own experiment with its own sweeps, choices
  and trials: "on", the TorqueSwitch in the dynamic step and GraspIt!'s breaking-away auto-grasp in the
  kinematic close (the same model in both modes); "fixed", the fixed 1:3 relation in both (the dynamic
  step's breakaway off, the kinematic close's too: SimParams.kinematic_breakaway); "off", the cell's
  default, fixed in the dynamic step and breaking away in the kinematic close (the two modes differ).
"""
from __future__ import annotations

import math

import numpy as np

from pbd_grasp.experiments import common, stats
from pbd_grasp.experiments.fig9 import GRASP, OBJECT, VARIANT
from pbd_grasp.experiments.position import direction_seed, error_jobs
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.learning import sweep
from pbd_grasp.planning import experience
from pbd_grasp.robot import sim_settings
from pbd_grasp.vocabulary import DYNAMIC, FORCE_CLOSURE, KINEMATIC

NAME = "fig9-heldout"
TRAIN_KINEMATIC = "fig9_kinematic_train"  # purpose of the kinematic candidates' training trials
HELDOUT = "fig9_heldout"  # purpose of the held-out trials
PAPER_TRIALS = (50, 14, 18, 18, 12)  # Fig. 9's trials at 0, 1, 2, 3, 4 cm
COUPLINGS = {"on": "breakaway on (TorqueSwitch; the kinematic close breaks away too: the same model in both modes)",
             "fixed": "fixed 1:3 coupling in both modes (the dynamic step's and the kinematic close's)",
             "off": "breakaway off (fixed 1:3 coupling in the dynamic step; the kinematic close breaks away: the "
                    "cell's default, the modes differ)"}
SIMS = {"on": (("breakaway", True),), "fixed": (("breakaway", False), ("kinematic_breakaway", False)),
        "off": (("breakaway", False),)}
CURVES = (("kinematic_pick", KINEMATIC, "(a) kinematically chosen, closed kinematically"),
          ("dynamic_pick", DYNAMIC, "(b) dynamically chosen, closed dynamically"),
          ("dynamic_pick", KINEMATIC, "(c) dynamically chosen, closed kinematically"),
          ("kinematic_pick", DYNAMIC, "(c) kinematically chosen, closed dynamically"))
ALPHA = 0.05


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--top", type=_args.count(1, 10_000), default=20, help="candidates per mode (by quality)")
    p.add_argument("--train-trials", type=_args.count(1, 10_000), default=20,
                   help="training trials per distance (random directions; evaluate fig9's for the dynamic mode)")
    p.add_argument("--heldout-trials", type=_args.count(1, 10_000), default=50,
                   help="held-out trials per non-zero distance (fresh directions)")
    p.add_argument("--distances-cm", type=_args.number(0.0, 50.0), nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--coupling", action="append", choices=sorted(COUPLINGS),
                   help="finger-coupling model(s) (repeatable; default both)")


def choose(ctx: common.Context, mode: str, top: int, trials: int, distances_cm: list[float], sim: tuple,
           train_seed: int) -> tuple[dict | None, list[dict]]:
    """Learn `mode`, run its top candidates under the training errors and return (the pick, the
    candidates each with 'train_rate' (all distances) and 'score' = quality x train_rate)."""
    ctx.learn(OBJECT, GRASP, VARIANT, mode, sim)
    sim_text = experience.sim_params_text(sim_settings.overrides(sim, mode))
    ranked = experience.ranked_approaches(ctx.db, OBJECT, GRASP, VARIANT, mode, top, sim_params=sim_text)
    purpose = experience.POSITION_ERROR if mode == DYNAMIC else TRAIN_KINEMATIC
    pairs = [error_jobs(ctx, best, OBJECT, GRASP, VARIANT, mode, distances_cm, trials, purpose, sim, train_seed)
             for best in ranked]
    results = ctx.run([j for p in pairs for _, j in p], f"Fig. 9 training, {mode}{common.sim_label(sim)}")
    candidates = []
    for rank, (best, p) in enumerate(zip(ranked, pairs), start=1):
        rate = float(np.mean([common.success(results.get(j.key, [])) for _, j in p]))
        candidates.append(dict(best, rank=rank, train_rate=rate, score=best["quality"] * rate))
    pick = max(candidates, key=lambda c: (c["score"], -c["rank"])) if candidates else None
    return pick, candidates


def heldout_jobs(ctx: common.Context, pick: dict, mode: str, distances_cm: list[float], trials: int,
                 sim: tuple) -> list[tuple[float, sweep.GraspJob]]:
    """[(distance [cm], job)]: `pick` closed in `mode` under the held-out errors (trial i of a
    distance meets the same error in every curve; 0 cm: two trials of the one position)."""
    out = []
    for d in distances_cm:
        seed = sweep.job_seed(ctx.settings["seed"], HELDOUT, OBJECT, GRASP, d)
        out += error_jobs(ctx, pick, OBJECT, GRASP, VARIANT, mode, [d], trials if d > 0 else 2, HELDOUT, sim, seed)
    return out


def outcomes_by_distance(pairs: list[tuple[float, sweep.GraspJob]], results: dict) -> dict[float, list[bool]]:
    """{distance [cm]: [success of each trial, in trial order]} of `heldout_jobs`' pairs."""
    out: dict[float, list[bool]] = {}
    for d, job in pairs:
        out.setdefault(d, []).append(common.success(results.get(job.key, [])))
    return out


def paper_subset(outcomes: dict[float, list[bool]]) -> dict[float, list[bool]]:
    """The first 14/18/18/12 held-out trials at 1-4 cm (the paper's Fig.-9 counts; 0 cm as is)."""
    counts = dict(zip((0.0, 1.0, 2.0, 3.0, 4.0), PAPER_TRIALS))
    return {d: v if d == 0 else v[:counts.get(float(d), len(v))] for d, v in outcomes.items()}


def compare(better: dict[float, list[bool]], worse: dict[float, list[bool]]) -> dict:
    """The held-out test of `better` > `worse` over the paired trials at the non-zero distances."""
    a = [x for d in better if d > 0 for x in better[d]]
    b = [x for d in worse if d > 0 for x in worse[d][:len(better[d])]]
    n = len(a)
    ka, kb = sum(a), sum(b)
    a_only = sum(x and not y for x, y in zip(a, b))
    b_only = sum(y and not x for x, y in zip(a, b))
    diff, low, high = stats.difference(ka, n, kb, n)
    return {"n": n, "k_better": ka, "k_worse": kb, "a_only": a_only, "b_only": b_only,
            "p": stats.mcnemar_greater(a_only, b_only), "difference": diff, "low": low, "high": high,
            "h": stats.cohens_h(ka / n, kb / n) if n else 0.0}


def test_text(t: dict, what: str) -> str:
    """A test's result in words."""
    word = "significantly better" if t["p"] < ALPHA and t["difference"] > 0 else "not significantly better"
    return (f"{what}: {word} on the held-out trials at 1-4 cm: {t['k_better']}/{t['n']} vs {t['k_worse']}/{t['n']}, "
            f"difference {100 * t['difference']:+.0f} points [95 % {100 * t['low']:+.0f}, {100 * t['high']:+.0f}], "
            f"Cohen's h {t['h']:+.2f}, one-sided exact McNemar p = {t['p']:.3g} ({t['a_only']} vs {t['b_only']} "
            "discordant pairs)")


def rate_cell(v: list[bool]) -> str:
    """'82 % [69-90] (50)': rate, Wilson 95 % interval, trials."""
    low, high = stats.wilson(sum(v), len(v))
    return f"{100 * sum(v) / len(v):.0f} % [{100 * low:.0f}-{100 * high:.0f}] ({len(v)})" if v else "-"


def coupling_run(ctx: common.Context, key: str, args) -> dict:
    """Choose, run held-out and test for one coupling model."""
    sim = SIMS[key]
    train_seed = direction_seed(ctx, experience.POSITION_ERROR, OBJECT, GRASP, DYNAMIC)
    picks, candidates = {}, {}
    for mode, name in ((DYNAMIC, "dynamic_pick"), (KINEMATIC, "kinematic_pick")):
        picks[name], candidates[name] = choose(ctx, mode, args.top, args.train_trials, args.distances_cm, sim,
                                               train_seed)
    pairs = {label: heldout_jobs(ctx, picks[pick_name], mode, args.distances_cm, args.heldout_trials, sim)
             for pick_name, mode, label in CURVES if picks[pick_name] is not None}
    results = ctx.run([j for p in pairs.values() for _, j in p], f"Fig. 9 held-out{common.sim_label(sim)}")
    curves = {label: outcomes_by_distance(p, results) for label, p in pairs.items()}
    result = {"coupling": key, "text": COUPLINGS[key], "picks": picks, "candidates": candidates,
              "curves": curves, "tests": {}, "paper_tests": {}}
    a, b, c_dyn, c_kin = (curves.get(label) for _, _, label in CURVES)
    for name, better, worse in (("dynamic_vs_kinematic", b, a), ("one_approach_dynamic_pick", b, c_dyn),
                                ("one_approach_kinematic_pick", c_kin, a)):
        if better and worse:
            result["tests"][name] = compare(better, worse)
            result["paper_tests"][name] = compare(paper_subset(better), paper_subset(worse))
    return result


TEST_WORDS = {"dynamic_vs_kinematic": "(b) the dynamic pick closed dynamically vs (a) the kinematic pick closed "
                                      "kinematically",
              "one_approach_dynamic_pick": "the dynamic pick, closed dynamically vs kinematically "
                                           "(the paper's reading)",
              "one_approach_kinematic_pick": "the kinematic pick, closed dynamically vs kinematically"}


def pick_text(p: dict) -> str:
    return (f"rank {p['rank']} ({math.degrees(p['theta']):.1f}, {math.degrees(p['phi']):.1f}, "
            f"{math.degrees(p['psi']):.0f} deg), quality {p['quality']:.3f}, training success "
            f"{100 * p['train_rate']:.0f} %")


def verdict(results: list[dict]) -> str:
    """Whether 'dynamic is significantly better' survives, per coupling model, in one sentence each."""
    out = []
    for r in results:
        t, tp = r["tests"].get("dynamic_vs_kinematic"), r["paper_tests"].get("dynamic_vs_kinematic")
        if t is None:
            out.append(f"{r['text']}: no test (no approach learned)")
            continue
        holds = t["p"] < ALPHA and t["difference"] > 0
        holds_paper = tp["p"] < ALPHA and tp["difference"] > 0
        out.append(f"{r['text']}: {'survives' if holds else 'does not survive'} with {t['n']} held-out trials "
                   f"(p = {t['p']:.3g}, {100 * t['difference']:+.0f} points), "
                   f"{'survives' if holds_paper else 'does not survive'} with the paper's {tp['n']} "
                   f"(p = {tp['p']:.3g}, {100 * tp['difference']:+.0f} points)")
    return "; ".join(out) + "."


def run(args) -> dict:
    ctx = common.Context(args)
    results = [coupling_run(ctx, key, args) for key in (args.coupling or list(COUPLINGS))]
    header = ["curve"] + [f"{d:g} cm" for d in args.distances_cm]
    rows, sections = [], []
    fig = common.figure(figsize=(6 * len(results), 4.3))
    axes = np.atleast_1d(fig.subplots(1, len(results), sharey=True))
    for ax, r in zip(axes, results):
        table = []
        for label, curve in r["curves"].items():
            table.append([label] + [rate_cell(curve[d]) for d in args.distances_cm])
            ks = [sum(curve[d]) for d in args.distances_cm]
            ns = [len(curve[d]) for d in args.distances_cm]
            rows += [[r["coupling"], label, d, n, k, round(k / n, 4), *(round(v, 4) for v in stats.wilson(k, n))]
                     for d, n, k in zip(args.distances_cm, ns, ks)]
            lows, highs = zip(*(stats.wilson(k, n) for k, n in zip(ks, ns)))
            rate = np.array(ks) / np.array(ns)
            line = ax.errorbar(np.array(args.distances_cm) + 0.04 * len(ax.lines), 100 * rate,
                               yerr=np.clip([100 * (rate - np.array(lows)), 100 * (np.array(highs) - rate)], 0, None),
                               fmt="o-" if "(c)" not in label else "s:", capsize=3, label=label)
            del line
        ax.set(xlabel="position error [cm]", ylabel="force closure, held-out [%]", ylim=(-5, 105),
               title=f"coupling {r['coupling']}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        picks = "; ".join(f"{n.replace('_', ' ')}: {pick_text(p)}" for n, p in r["picks"].items() if p)
        tests = "\n".join(f"- {test_text(t, TEST_WORDS[n])}." for n, t in r["tests"].items())
        paper = "\n".join(f"- with the paper's trial counts: {test_text(t, TEST_WORDS[n])}."
                          for n, t in r["paper_tests"].items())
        sections.append(f"### {r['text']}\n\nChosen on the training trials: {picks}.\n\n"
                        + common.markdown_table(header, table) + f"\n{tests}\n{paper}\n")
    md = (f"# Fig. 9 on held-out trials\n\nRice box, two-finger thumb, detailed model. Candidates: top {args.top} "
          f"per mode by quality; training: {args.train_trials} directions per distance; held-out: "
          f"{args.heldout_trials} fresh directions per non-zero distance (0 cm: one position, run twice). "
          "Cells: force-closure rate [Wilson 95 %] (trials).\n\n" + "\n".join(sections)
          + f"\n**Verdict**: {verdict(results)}\n")
    out = common.write_outputs(ctx, "fig9_heldout", ["coupling", "curve", "distance_cm", "trials", FORCE_CLOSURE,
                                                     "success_rate", "wilson_low", "wilson_high"], rows, md, fig)
    out["couplings"] = {r["coupling"]: {"tests": r["tests"], "paper_tests": r["paper_tests"], "text": r["text"]}
                        for r in results}
    out["verdict"] = verdict(results)
    return out
