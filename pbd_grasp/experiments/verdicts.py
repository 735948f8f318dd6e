"""Every claim of the paper's section 5, marked reproduced / partly / not, with the number that decides it
and the rule (fixed here, before any run) that turns the number into the verdict. Plain assembly from the
results of `evaluate all`'s steps and their CSV files; no experiment runs here.

The rules:
- 5.1 counts: reproduced when the default model (a BarrettHand on a Barrett WAM) lands within 10 % of
  all four numbers (1,035 / 342 / 171 / 170), partly when some combination of the unknowns does, else not.
- Fig. 8, power more robust than precision: reproduced when the weakest power grasp's success over 1-4 cm
  beats the strongest precision grasp's, partly when the power grasps' mean beats the precision ones'.
- Fig. 9, dynamic significantly better: on the held-out trials (`evaluate fig9-heldout`), one-sided exact
  McNemar p < 0.05 with a positive difference; reproduced when it holds for both finger-coupling models
  that are the same in both modes ("on": breaking away, "fixed": the 1:3 relation), partly for one, not
  for none (the cell's default "off", fixed dynamically and breaking away kinematically, is reported beside).
- Fig. 10: reproduced when at least two thirds of the cells reach force closure with the hand placed once.
- Table 1: per case, reproduced when the top approach's tolerance is within 5 deg of the paper's, partly
  when the paper's value lies within the range of the top 10, else not (symmetric objects: unaffected =
  at least the largest error tried).
- Primitive vs detailed, "does not decrease by much in most cases": per case the difference primitive minus
  detailed over 1-4 cm with Newcombe's 95 % interval against a threshold of -10 points: "not by much" when
  the interval's lower end is above -10, "decreased" when its upper end is below -10, else undecided;
  reproduced when more than half the cases are "not by much", partly when more than half are not
  "decreased", else not. "The solid mug causes problems for some precision grasps": reproduced when a mug
  precision grasp is "decreased", partly when one is undecided.
- Fig. 7, the finger angles converge: reproduced when the default controller ends with a spread of the
  three proximal angles below 2 deg, partly when the raised centering/stability gains do, else not.
- Fig. 6, the box slides on the proximal links to the pads: reproduced when a top approach's box moves at
  least 5 mm after the first contact and the grasp ends in force closure.
- Section 5.3: reproduced when ours is at most 5 points below the paper's accuracy.
- "250 grasps from 201 positions": the trials of one Fig.-8 case counted and their distinct errors.
"""
from __future__ import annotations

from pbd_grasp.experiments import stats
from pbd_grasp.vocabulary import FAILED, FORCE_CLOSURE

REPRODUCED, PARTLY, NOT = "reproduced", "partly", "not"
THRESHOLD = -0.10  # primitive minus detailed: "by much" is a loss of more than 10 points
CONVERGED_DEG = 2.0
SLID_MM = 5.0
SAME_COUPLING = ("on", "fixed")  # fig9_heldout's coupling models with one finger model in both modes


def _moved_counts(rows: list[dict], case: tuple) -> tuple[int, int]:
    """(force closures, trials) over the non-zero distances of one (object, grasp, trained_on)."""
    k = n = 0
    for r in rows:
        if (r["object"], r["grasp"], r["trained_on"]) == case and float(r["distance_cm"]) > 0:
            k += int(r[FORCE_CLOSURE])
            n += int(r["trials"])
    return k, n


def training_cases(rows: list[dict]) -> list[dict]:
    """Per (object, grasp) of the training CSV: counts, the difference and its interval, the case verdict."""
    out = []
    for obj, grasp in dict.fromkeys((r["object"], r["grasp"]) for r in rows):
        kp, n_p = _moved_counts(rows, (obj, grasp, "primitive"))
        kd, n_d = _moved_counts(rows, (obj, grasp, "detailed"))
        if not (n_p and n_d):
            continue
        d, low, high = stats.difference(kp, n_p, kd, n_d)
        word = "not by much" if low > THRESHOLD else ("decreased" if high < THRESHOLD else "undecided")
        out.append({"case": f"{obj} / {grasp}", "grasp": grasp, "object": obj, "primitive": (kp, n_p),
                    "detailed": (kd, n_d), "difference": d, "low": low, "high": high, "verdict": word})
    return out


def table(results: dict, csvs: dict) -> list[list[str]]:
    """[[claim, verdict, deciding number, experiment]]; `results` by step name as steps.py has them,
    `csvs` the rows of the steps' CSV files by step name."""
    from pbd_grasp.experiments import step_results as steps

    rows = []
    joint = results.get(steps.COUNTS_JOINT)
    if joint and joint.get("default"):
        t = joint["default"]["t"]
        hits = joint["within"]
        verdict = REPRODUCED if all(abs(t[k] - v) <= 0.1 * v for k, v in
                                    {"discarded": 1035, "run": 342, FORCE_CLOSURE: 171, FAILED: 170}.items()) \
            else (PARTLY if hits else NOT)
        rows.append(["5.1: 1,035 discarded, 342 run, 171 force closure, 170 failed", verdict,
                     f"default (WAM): {t['discarded']:,} / {t['run']:,} / {t[FORCE_CLOSURE]:,} / {t[FAILED]:,}; "
                     f"{len(hits)} of {joint['combinations']} combinations within 10 % of all four",
                     "section 5.1 joint study"])
    f8 = steps.rates_by_case(csvs.get(steps.FIG8, []))
    if f8:
        means = {case: steps.moved_mean(r) for case, r in f8.items() if case[2] == "detailed"}
        power = [v for c, v in means.items() if c[1] == "wrap"]
        precision = [v for c, v in means.items() if c[1] != "wrap"]
        if power and precision:
            verdict = REPRODUCED if min(power) > max(precision) else (
                PARTLY if sum(power) / len(power) > sum(precision) / len(precision) else NOT)
            rows.append(["Fig. 8: power grasps more robust to position errors than precision grasps", verdict,
                         f"success over 1-4 cm: power {', '.join(f'{100 * v:.0f}' for v in power)} %, precision "
                         f"{', '.join(f'{100 * v:.0f}' for v in precision)} %", "Fig. 8 (kinematic)"])
    held = results.get(steps.FIG9_HELDOUT)
    if held:
        holds = {}
        parts = []
        for key, c in held["couplings"].items():
            t = c["tests"].get("dynamic_vs_kinematic")
            if t:
                if key in SAME_COUPLING:
                    holds[key] = t["p"] < 0.05 and t["difference"] > 0
                parts.append(f"coupling {key}: {100 * t['difference']:+.0f} points [{100 * t['low']:+.0f}, "
                             f"{100 * t['high']:+.0f}], p = {t['p']:.3g}")
        n = sum(holds.values())
        verdict = REPRODUCED if set(SAME_COUPLING) <= set(holds) and n == len(holds) else (PARTLY if n else NOT)
        rows.append(["Fig. 9: dynamic simulation with the controller significantly better than kinematic", verdict,
                     "held-out, dynamic pick vs kinematic pick: " + "; ".join(parts), "Fig. 9 on held-out trials"])
    fixed = results.get(steps.FIG10)
    if fixed:
        share = fixed["success"] / fixed["cells"]
        rows.append(["Fig. 10: the bottle's position need not be very accurate",
                     REPRODUCED if share >= 2 / 3 else NOT,
                     f"{fixed['success']} of {fixed['cells']} cells force closure, hand placed once", "Fig. 10"])
    spread = csvs.get(steps.TABLE1_SPREAD, [])
    if spread:
        from pbd_grasp.experiments.rotation import PAPER_DEG

        top = max((abs(int(r["error_deg"])) for r in csvs.get(steps.TABLE1, [])), default=30)
        for (obj, grasp), paper in PAPER_DEG.items():
            tols = [int(r["tolerance_deg"]) if r["tolerance_deg"] != "" else -1 for r in spread
                    if (r["object"], r["grasp"]) == (obj, grasp)]
            if not tols:
                continue
            if paper.isdigit():
                p = int(paper)
                verdict = REPRODUCED if abs(tols[0] - p) <= 5 else (PARTLY if min(tols) <= p <= max(tols) else NOT)
            else:
                verdict = REPRODUCED if tols[0] >= top else NOT
            rows.append([f"Table 1: {obj} / {grasp} rotation tolerance {paper} deg", verdict,
                         f"top approach {tols[0]} deg, top {len(tols)}: {min(tols)}-{max(tols)} deg (-1: fails at 0)",
                         "Table 1 with its spread"])
    cases = training_cases(csvs.get(steps.TRAINING, []))
    if cases:
        good = sum(c["verdict"] == "not by much" for c in cases)
        bad = sum(c["verdict"] == "decreased" for c in cases)
        verdict = REPRODUCED if 2 * good > len(cases) else (PARTLY if 2 * (len(cases) - bad) > len(cases) else NOT)
        listed = "; ".join(f"{c['case']} {100 * c['difference']:+.0f} [{100 * c['low']:+.0f}, {100 * c['high']:+.0f}] "
                           f"{c['verdict']}" for c in cases)
        rows.append(["training on primitives does not decrease success by much in most cases", verdict,
                     f"primitive minus detailed over 1-4 cm, points [95 %], threshold -10: {listed}",
                     "primitive vs detailed training"])
        mug = [c for c in cases if c["object"] == "mug" and c["grasp"] != "wrap"]
        if mug:
            verdict = REPRODUCED if any(c["verdict"] == "decreased" for c in mug) else (
                PARTLY if any(c["verdict"] == "undecided" for c in mug) else NOT)
            rows.append(["the solid mug primitive causes problems for some precision grasps", verdict,
                         "; ".join(f"{c['case']} {100 * c['difference']:+.0f} points" for c in mug),
                         "primitive vs detailed training"])
    dyn = results.get(steps.DYNAMICS)
    if dyn:
        default, raised = dyn["convergence"][0], dyn["convergence"][-1]
        verdict = REPRODUCED if default["final_spread_deg"] < CONVERGED_DEG else (
            PARTLY if raised["final_spread_deg"] < CONVERGED_DEG else NOT)
        rows.append(["Fig. 7: the joint angles converge during the grasp", verdict,
                     f"final spread of the proximal angles: default {default['final_spread_deg']:.1f} deg, "
                     f"{raised['setting']} {raised['final_spread_deg']:.1f} deg (converged: < {CONVERGED_DEG:g})",
                     "Figs. 7, 2 and 6 measured"])
        s = dyn.get("sliding")
        if s:
            verdict = REPRODUCED if s["moved_mm"] >= SLID_MM and s["outcome"] == FORCE_CLOSURE else NOT
            rows.append(["Fig. 6: the box slides on the low-friction links until it reaches the pads", verdict,
                         f"rank {s['rank']}: box moved {s['moved_mm']:.1f} mm after first contact, {s['outcome']}",
                         "Figs. 7, 2 and 6 measured"])
    rec = results.get(steps.RECOGNITION)
    if rec:
        for what, paper, ours in (("object recognition ~100 %", 1.0, rec["object_accuracy"]),
                                  ("grasp recognition ~96 %", 0.96, rec["grasp_accuracy"])):
            rows.append([f"5.3: {what}", REPRODUCED if ours >= paper - 0.05 else NOT, f"{100 * ours:.1f} %",
                         "grasp and object recognition"])
    f8rows = csvs.get(steps.FIG8, [])
    if f8rows:
        case = (f8rows[0]["object"], f8rows[0]["grasp"], f8rows[0]["trained_on"])
        trials = sum(int(r["trials"]) for r in f8rows if (r["object"], r["grasp"], r["trained_on"]) == case)
        at_zero = sum(int(r["trials"]) for r in f8rows if (r["object"], r["grasp"], r["trained_on"]) == case
                      and float(r["distance_cm"]) == 0)
        positions = trials - at_zero + (1 if at_zero else 0)
        rows.append(["5.2: 250 grasps from 201 positions", REPRODUCED if (trials, positions) == (250, 201) else PARTLY,
                     f"{trials} trials per case ({', '.join(sorted({r['trials'] for r in f8rows}))} per distance) from "
                     f"{positions} positions: the {at_zero} trials at 0 cm share one",
                     "Fig. 8 (kinematic)"])
    return rows

