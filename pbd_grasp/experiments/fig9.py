"""Dynamic vs kinematic grasping under position errors over the top approaches (paper Fig. 9).

The paper's Fig. 9 re-runs one grasp (that of its Fig. 6c) under random position errors of 0-4 cm,
dynamically with the hybrid controller, and claims that "dynamic simulation and the controller
yields significantly better grasps than using purely kinematic simulation". So that the conclusion
does not hang on one hand-picked approach, this protocol takes the top N dynamically learned
approaches of the rice-box fingertip sweep (two-finger thumb, detailed model) and runs each of them
under the same random errors (a) dynamically and (b) closed kinematically, beside (c) the
kinematically trained grasp of Fig. 8 under the same protocol. The dynamic trials are position-error
trials (they give the learned rows their robustness), so the approach `best_approach(robust=True)`
chooses (quality x robustness) is among the N and is reported apart. The test statistic is a
one-sided Wilcoxon signed-rank test over the N approaches of the paired difference dynamic minus
kinematic in the mean success over the non-zero distances; a second one compares the dynamic rates
with the Fig.-8 curve's.
"""
from __future__ import annotations

import math

import numpy as np

from pbd_grasp.experiments import common
from pbd_grasp.experiments.position import direction_seed, error_jobs, rates_of
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.planning import experience
from pbd_grasp.robot import sim_settings
from pbd_grasp.vocabulary import DYNAMIC, KINEMATIC

NAME = "fig9"
OBJECT, GRASP, VARIANT = "rice_box", "two_finger_thumb", "detailed"
KINEMATIC_CLOSE = "fig9_kinematic_close"  # purpose of the kinematic closes of dynamic approaches
CLAIM = ("\"Dynamic simulation and the controller previously outlined yields significantly better grasps "
         "than using purely kinematic simulation (Fig. 9)\" (section 5.2).")


def add_protocol_arguments(p) -> None:
    """The protocol's options (also of `evaluate breakaway`): N, trials, distances."""
    common.add_common_arguments(p)
    p.add_argument("--top", type=_args.count(1, 10_000), default=20,
                   help="number N of top dynamic approaches evaluated (20: enough for the Wilcoxon test)")
    p.add_argument("--trials", type=_args.count(1, 10_000), default=20, help="random directions per distance")
    p.add_argument("--distances-cm", type=_args.number(0.0, 50.0), nargs="+", default=[0, 1, 2, 3, 4])


def add_arguments(p) -> None:
    add_protocol_arguments(p)
    p.add_argument("--breakaway", choices=("on", "off"),
                   help="the dynamic step's TorqueSwitch (default: the simulator's, off: each finger's joints in the "
                        "fixed 1:3 relation)")


def one_sided_wilcoxon(diff: np.ndarray) -> dict:
    """Wilcoxon signed-rank test of `diff` (N,) > 0: statistic W (sum of positive ranks), p value,
    the number of non-zero differences and their median; p = 1 when every difference is 0."""
    from scipy.stats import wilcoxon

    diff = np.asarray(diff, dtype=float)
    nonzero = diff[diff != 0.0]
    if len(nonzero) == 0:
        return {"W": 0.0, "p": 1.0, "n": 0, "median_difference": 0.0}
    res = wilcoxon(nonzero, alternative="greater")
    return {"W": float(res.statistic), "p": float(res.pvalue), "n": int(len(nonzero)),
            "median_difference": float(np.median(diff))}


def protocol(ctx: common.Context, top: int, trials: int, distances_cm: list[float], sim: tuple = ()) -> dict:
    """Learn the rice-box fingertip sweep dynamically (simulator overrides `sim`), run the N best
    approaches under `trials` random errors per distance dynamically and kinematically (the same
    errors for every approach and both modes), and the kinematically learned best grasp likewise.

    Returns {'approaches': [{'rank', 'best' (experience dict), 'dynamic', 'kinematic' (rates (D,))}],
    'robust': the best_approach(robust=True) dict, 'fig8': rates (D,) of the kinematically trained
    grasp or None, 'distances_cm', 'trials', 'tests': {'dynamic_vs_kinematic', 'dynamic_vs_fig8'}}."""
    sim_text = experience.sim_params_text(sim_settings.overrides(sim, DYNAMIC))
    ctx.learn(OBJECT, GRASP, VARIANT, DYNAMIC, sim)
    ranked = experience.ranked_approaches(ctx.db, OBJECT, GRASP, VARIANT, DYNAMIC, top, sim_params=sim_text)
    seed = direction_seed(ctx, experience.POSITION_ERROR, OBJECT, GRASP, DYNAMIC)
    trained = ctx.learn(OBJECT, GRASP, VARIANT, KINEMATIC, sim)
    runs = [(i, mode, purpose, best) for i, best in enumerate(ranked)
            for mode, purpose in ((DYNAMIC, experience.POSITION_ERROR), (KINEMATIC, KINEMATIC_CLOSE))]
    if trained is not None:
        runs.append((None, KINEMATIC, experience.POSITION_ERROR, trained))
    pairs = {(i, mode): error_jobs(ctx, best, OBJECT, GRASP, VARIANT, mode, distances_cm, trials, purpose, sim,
                                   seed) for i, mode, purpose, best in runs}
    results = ctx.run([j for p in pairs.values() for _, j in p], f"Fig. 9 protocol{common.sim_label(sim)}")
    rates = {key: np.array([k / n for _, n, k in rates_of(p, results)]) for key, p in pairs.items()}
    rows = [{"rank": i + 1, "best": best, "dynamic": rates[(i, DYNAMIC)], "kinematic": rates[(i, KINEMATIC)]}
            for i, best in enumerate(ranked)]
    robust = experience.best_approach(ctx.db, OBJECT, GRASP, VARIANT, DYNAMIC, robust=True, sim_params=sim_text)
    fig8 = rates.get((None, KINEMATIC))
    moved = np.array([d > 0 for d in distances_cm])
    tests = {}
    if rows and moved.any():
        dyn = np.array([r["dynamic"][moved].mean() for r in rows])
        kin = np.array([r["kinematic"][moved].mean() for r in rows])
        tests["dynamic_vs_kinematic"] = one_sided_wilcoxon(dyn - kin)
        if fig8 is not None:
            tests["dynamic_vs_fig8"] = one_sided_wilcoxon(dyn - fig8[moved].mean())
    return {"approaches": rows, "robust": robust, "fig8": fig8, "distances_cm": list(distances_cm),
            "trials": trials, "tests": tests, "sim": sim}


def quartiles(values: np.ndarray) -> tuple[float, float, float]:
    """(25th, 50th, 75th) percentile of (N,) values."""
    q1, q2, q3 = np.percentile(values, [25, 50, 75])
    return float(q1), float(q2), float(q3)


def verdict(tests: dict) -> str:
    """Whether the distribution supports the paper's claim, in words with the statistics."""
    test = tests.get("dynamic_vs_kinematic")
    if test is None:
        return "no test: no approach or no non-zero distance"
    word = "supports" if test["p"] < 0.05 and test["median_difference"] > 0 else "does not support"
    text = (f"The distribution {word} the claim against the same approaches closed kinematically: one-sided "
            f"Wilcoxon signed-rank W = {test['W']:g}, p = {test['p']:.3g} (n = {test['n']} non-zero paired "
            f"differences, median difference {100 * test['median_difference']:+.0f} points of mean success "
            "over 1-4 cm).")
    fig8 = tests.get("dynamic_vs_fig8")
    if fig8 is not None:
        word = "higher" if fig8["p"] < 0.05 and fig8["median_difference"] > 0 else "not significantly higher"
        text += (f" Against the kinematically trained curve of Fig. 8 the dynamic rates are {word}: W = "
                 f"{fig8['W']:g}, p = {fig8['p']:.3g}, median difference {100 * fig8['median_difference']:+.0f} "
                 "points.")
    return text


def summary_table(result: dict) -> tuple[list[str], list[list]]:
    """The markdown table of one protocol run: median [quartiles] per distance of each curve."""
    rows = result["approaches"]
    header = ["curve"] + [f"{d:g} cm" for d in result["distances_cm"]]

    def spread(key: str) -> list[str]:
        values = np.array([r[key] for r in rows])
        return [f"{100 * q2:.0f} % [{100 * q1:.0f}-{100 * q3:.0f}]"
                for q1, q2, q3 in (quartiles(values[:, j]) for j in range(values.shape[1]))]

    table = []
    if rows:
        table.append([f"top {len(rows)}, dynamic: median [quartiles]"] + spread("dynamic"))
        table.append([f"top {len(rows)}, closed kinematically"] + spread("kinematic"))
    robust = result["robust"]
    match = next((r for r in rows if r["best"]["source_id"] == robust["source_id"]), None) if robust else None
    if match is not None:
        a = robust
        name = (f"quality x robustness pick (rank {match['rank']}: {math.degrees(a['theta']):.1f}, "
                f"{math.degrees(a['phi']):.1f}, {math.degrees(a['psi']):.0f} deg)")
        table.append([name + ", dynamic"] + [f"{100 * v:.0f} %" for v in match["dynamic"]])
        table.append([name + ", kinematic"] + [f"{100 * v:.0f} %" for v in match["kinematic"]])
    if rows:
        table.append(["top-quality approach (rank 1), dynamic"] + [f"{100 * v:.0f} %" for v in rows[0]["dynamic"]])
    if result["fig8"] is not None:
        table.append(["kinematically trained best (Fig. 8)"] + [f"{100 * v:.0f} %" for v in result["fig8"]])
    return header, table


def plot(ax, result: dict, title: str) -> None:
    """Median and quartile band per distance of both modes, the robust pick and the Fig.-8 curve."""
    d = np.array(result["distances_cm"], dtype=float)
    rows = result["approaches"]
    for key, colour, label in (("dynamic", "tab:blue", "dynamic"), ("kinematic", "tab:orange", "closed kinematically")):
        if not rows:
            continue
        values = 100 * np.array([r[key] for r in rows])
        q1, q2, q3 = np.percentile(values, [25, 50, 75], axis=0)
        ax.fill_between(d, q1, q3, color=colour, alpha=0.2)
        ax.plot(d, q2, "o-", color=colour, label=f"top {len(rows)} {label}: median, quartiles")
    robust = result["robust"]
    match = next((r for r in rows if robust and r["best"]["source_id"] == robust["source_id"]), None)
    if match is not None:
        ax.plot(d, 100 * match["dynamic"], "^:", color="tab:blue", label=f"quality x robustness pick (rank "
                f"{match['rank']}), dynamic")
    if result["fig8"] is not None:
        ax.plot(d, 100 * result["fig8"], "s--", color="tab:green", label="kinematically trained (Fig. 8)")
    ax.set(xlabel="position error [cm]", ylabel="force-closure grasps [%]", ylim=(-5, 105), title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def csv_rows(result: dict, label: str) -> list[list]:
    """One CSV row per (approach, mode, distance), plus the Fig.-8 curve (rank 0)."""
    out = []
    for r in result["approaches"]:
        b = r["best"]
        for mode in (DYNAMIC, KINEMATIC):
            out += [[label, r["rank"], b["source_id"], round(math.degrees(b["theta"]), 2),
                     round(math.degrees(b["phi"]), 2), round(math.degrees(b["psi"]), 2), round(b["quality"], 5),
                     mode, d, result["trials"], round(float(v), 4)]
                    for d, v in zip(result["distances_cm"], r[mode])]
    if result["fig8"] is not None:
        out += [[label, 0, "", "", "", "", "", "kinematic (trained kinematically)", d, result["trials"],
                 round(float(v), 4)] for d, v in zip(result["distances_cm"], result["fig8"])]
    return out


CSV_HEADER = ["simulator", "rank", "source_id", "theta_deg", "phi_deg", "psi_deg", "quality", "mode",
              "distance_cm", "trials", "success_rate"]


def run(args) -> dict:
    ctx = common.Context(args)
    sim = (("breakaway", args.breakaway == "on"),) if args.breakaway else ()
    result = protocol(ctx, args.top, args.trials, args.distances_cm, sim)
    default = sim_settings.SimParams().breakaway
    on = dict(sim).get("breakaway", default)
    label = f"breakaway {'on' if on else 'off'}" + (" (the default)" if on == default else " (not the default)")
    header, table = summary_table(result)
    fig = common.figure(figsize=(7, 4.5))
    plot(fig.add_subplot(), result, f"Fig. 9 protocol, top {len(result['approaches'])} dynamic approaches")
    md = (f"# Fig. 9: dynamic vs kinematic over the top {len(result['approaches'])} approaches ({label})\n\n"
          f"Rice box, two-finger thumb, detailed model; {args.trials} random directions per distance, the same "
          "for every approach and both modes. Success = force closure.\n\n"
          + common.markdown_table(header, table)
          + f"\nPaper: {CLAIM}\n\n{verdict(result['tests'])}\n")
    suffix = "" if on == default else f"_breakaway_{'on' if on else 'off'}"
    out = common.write_outputs(ctx, f"{NAME}{suffix}", CSV_HEADER, csv_rows(result, label), md, fig)
    out["tests"] = result["tests"]
    return out
