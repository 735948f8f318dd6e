"""The report of `pbd-grasp evaluate all`: the paper's number beside each of ours, the paper's claims
checked one by one (each with the experiment that decides it), every experiment's table and figure,
and how, where and on what the numbers were made. Plain text assembly from the experiments' results
and CSV files; no experiment runs here.
"""
from __future__ import annotations

import json
import math
import os
import statistics
from dataclasses import dataclass
from pathlib import Path

from pbd_grasp.experiments.step_results import (
    BREAKAWAY,
    COUNTS,
    COUNTS_JOINT,
    DYNAMICS,
    FIG8,
    FIG9,
    FIG9_HELDOUT,
    FIG9_PICK,
    FIG10,
    FIG10_RE,
    FIGURES,
    RECOGNITION,
    SEEDS,
    TABLE1,
    TABLE1_SPREAD,
    TRAINING,
    moved_mean,
    rates_by_case,
    read_csv,
)
from pbd_grasp.planning import experience
from pbd_grasp.vocabulary import DISCARDED_REACH, DISCARDED_TABLE, FAILED, FORCE_CLOSURE, SIMULATION_ERROR

PLOT_ONLY = "plot only"


@dataclass(frozen=True)
class SummaryRow:
    """One number of the summary: a stable key (to compare runs), what it is, the paper's, ours."""

    key: str
    what: str
    paper: str
    ours: str


def read_summary(path) -> dict[str, str]:
    """An earlier run's summary.csv: ours by key."""
    return {r["key"]: r["ours"] for r in read_csv(path)}


def pct(value: float) -> str:
    """A share as a whole percentage."""
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{100 * value:.0f} %"


def counts_text(t: dict) -> dict[str, str]:
    """The section-5.1 numbers of one tally as text."""
    return {"approaches": f"{t['approaches']:,}",
            "discarded": f"{t['discarded']:,} ({t[DISCARDED_TABLE]:,} table, {t[DISCARDED_REACH]:,} reach)",
            "run": f"{t['run']:,}", "fc": f"{t[FORCE_CLOSURE]:,}", "failed": f"{t[FAILED]:,}",
            "error": f"{t[SIMULATION_ERROR]:,}", "fc_share": pct(t["fc_share"])}


def curve(rates: dict[float, float]) -> str:
    """'100 / 82 / 68 / 60 / 48 %' over the distances."""
    return " / ".join(f"{100 * rates[d]:.0f}" for d in sorted(rates)) + " %"


def tolerances(rows: list[dict]) -> dict[tuple, int | None]:
    """Table 1: the rotation tolerance [deg] of each (object, grasp) of the rotation CSV."""
    from pbd_grasp.experiments.rotation import tolerance_deg

    by_case: dict[tuple, list] = {}
    for r in rows:
        by_case.setdefault((r["object"], r["grasp"]), []).append((int(r["error_deg"]), r[FORCE_CLOSURE] == "1"))
    return {case: tolerance_deg([e for e, _ in v], [ok for _, ok in v]) for case, v in by_case.items()}


def max_tried(rows: list[dict]) -> int:
    """The largest rotation error [deg] the rotation CSV tried."""
    return max((abs(int(r["error_deg"])) for r in rows), default=0)


def summary_rows(results: dict, args) -> list[SummaryRow]:
    """Every number of the run beside the paper's (failed steps leave theirs out)."""
    from pbd_grasp.experiments import counts, rotation

    rows: list[SummaryRow] = []
    add = lambda *a: rows.append(SummaryRow(*a))  # noqa: E731
    c = results.get(COUNTS)
    if c:
        paper = {"approaches": "1,377", "discarded": "1,035", "run": "342", "fc": "171", "failed": "170",
                 "error": "1", "fc_share": "50 %"}
        names = {"approaches": "approaches", "discarded": "discarded (table, reach)", "run": "run",
                 "fc": "force closure", "failed": "failed grasps", "error": "simulation error",
                 "fc_share": "force-closure share of the run grasps"}
        for key, text in counts_text(c["counts"]["dynamic"]).items():
            add(f"s51.{key}", f"5.1 dynamic sweep: {names[key]}", paper[key], text)
        reach = counts.REACH_MODEL["reach_m"]
        for key in ("discarded", "run", "fc", "fc_share"):
            add(f"s51.reach.{key}", f"5.1 with the arm-reach model ({reach:.2f} m): {names[key]}", paper[key],
                counts_text(c["counts"]["dynamic_reach"])[key])
        for key in ("approaches", "discarded", "fc_share"):
            add(f"s51.kinematic.{key}", f"5.1 kinematic precision sweep (x6 retractions): {names[key]}",
                "8,262" if key == "approaches" else "-", counts_text(c["counts"]["kinematic"])[key])
        for name, t in c["ablations"].items():
            for key in ("discarded", "fc_share"):
                add(f"s51.ablation.{name}.{key}", f"5.1 {counts.ABLATIONS[name]['text']}: {names[key]}",
                    paper[key], counts_text(t)[key])
    f9 = results.get(FIG9)
    if f9:
        test = f9["tests"].get("dynamic_vs_kinematic")
        add("fig9.claim", f"Fig. 9: dynamic better than kinematic over the top {args.top} (Wilcoxon, one-sided)",
            "significantly better", "-" if not test else
            f"{'yes' if test['p'] < 0.05 and test['median_difference'] > 0 else 'no'}: W = {test['W']:g}, "
            f"p = {test['p']:.3g}, median difference {100 * test['median_difference']:+.0f} points")
        by_rank = {}
        for r in read_csv(f9["csv"]):
            by_rank.setdefault((r["mode"], r["rank"]), {})[float(r["distance_cm"])] = float(r["success_rate"])
        for mode, label in (("dynamic", "dynamic"), ("kinematic", "closed kinematically")):
            per = [v for (m, rank), v in by_rank.items() if m == mode and rank != "0"]
            if per:
                med = {d: statistics.median(v[d] for v in per) for d in per[0]}
                add(f"fig9.top.{mode}", f"Fig. 9 top {len(per)}, {label}: median success 0-4 cm", PLOT_ONLY, curve(med))
    pick = read_csv((results.get(FIG9_PICK) or {}).get("csv"))
    if pick:
        r = next(iter(rates_by_case(pick).values()))
        add("fig9.pick", f"Fig. 9 with the {pick[0]['ranking'].replace('_', ' ')} choice: success 0-4 cm",
            PLOT_ONLY, curve(r))
    f8 = read_csv((results.get(FIG8) or {}).get("csv"))
    for (obj, grasp, trained), r in rates_by_case(f8).items():
        add(f"fig8.{obj}.{grasp}.{trained}", f"Fig. 8 {obj} / {grasp} (trained on {trained}): success 0-4 cm",
            PLOT_ONLY, curve(r))
    for name, key in ((FIG10, "fig10.fixed"), (FIG10_RE, "fig10.reapproach")):
        g = results.get(name)
        if g:
            add(key, f"{name}: force-closure cells", "most (plot)" if key == "fig10.fixed" else "-",
                f"{g['success']} of {g['cells']} ({pct(g['success'] / g['cells'])})")
    tol = tolerances(read_csv((results.get(TABLE1) or {}).get("csv")))
    for (obj, grasp), k in tol.items():
        ours = "fails at 0" if k is None else (f">= {k}" if k == args.rotation_max_deg else str(k))
        add(f"table1.{obj}.{grasp}", f"Table 1 {obj} / {grasp}: rotation tolerance [deg]",
            rotation.PAPER_DEG.get((obj, grasp), "-"), ours)
    for (obj, grasp, trained), r in rates_by_case(read_csv((results.get(TRAINING) or {}).get("csv"))).items():
        add(f"training.{obj}.{grasp}.{trained}", f"trained on {trained}, {obj} / {grasp}: success 0-4 cm",
            PLOT_ONLY, curve(r))
    b = results.get(BREAKAWAY)
    if b:
        for label, m in b["models"].items():
            short = "off" if "off" in label.split(" (")[0] else "on"
            add(f"breakaway.{short}.fc_share", f"5.1 with breakaway {short}: force-closure share of the run grasps",
                "50 %", pct(m["counts"]["fc_share"]))
            test = m["tests"].get("dynamic_vs_kinematic")
            if test:
                add(f"breakaway.{short}.fig9", f"Fig. 9 with breakaway {short}: dynamic better than kinematic",
                    "significantly better", f"{'yes' if test['p'] < 0.05 and test['median_difference'] > 0 else 'no'}"
                    f" (p = {test['p']:.3g})")
    rec = results.get(RECOGNITION)
    if rec:
        add("recognition.grasp", "grasp recognition, ten types", "~96 %", f"{100 * rec['grasp_accuracy']:.1f} %")
        add("recognition.object", "object recognition, five objects", "~100 %", f"{100 * rec['object_accuracy']:.1f} %")
    held = results.get(FIG9_HELDOUT)
    for key, c in (held or {}).get("couplings", {}).items():
        for name, t in c["tests"].items():
            add(f"fig9.heldout.{key}.{name}", f"Fig. 9 held-out, coupling {key}: {name.replace('_', ' ')}",
                "significantly better" if name == "dynamic_vs_kinematic" else "-",
                f"{t['k_better']}/{t['n']} vs {t['k_worse']}/{t['n']}, {100 * t['difference']:+.0f} points "
                f"[{100 * t['low']:+.0f}, {100 * t['high']:+.0f}], p = {t['p']:.3g}")
    joint = results.get(COUNTS_JOINT)
    if joint:
        add("s51.joint.within", "5.1 joint study: combinations within 10 % of all four counts", "-",
            f"{len(joint['within'])} of {joint['combinations']}")
        if joint.get("default"):
            t = joint["default"]["t"]
            add("s51.joint.default", "5.1 default (BarrettHand on a WAM): discarded / run / FC / failed",
                "1,035 / 342 / 171 / 170", f"{t['discarded']:,} / {t['run']:,} / {t[FORCE_CLOSURE]:,} / {t[FAILED]:,}")
    figs = results.get(FIGURES)
    if figs and figs.get("fig7"):
        add("fig7.outcome", "Fig. 7 run (third best approach, node processes)", "force closure",
            figs["fig7"]["outcome"])
    return rows


def best_of(db, obj: str, grasp: str, variant: str, mode: str) -> str:
    """'theta, phi, psi' [deg] of the learned best approach, '' when none."""
    best = experience.best_approach(db, obj, grasp, variant, mode)
    if not best:
        return ""
    return ", ".join(f"{math.degrees(best[k]):.1f}" for k in ("theta", "phi", "psi")) + " deg"


def along_vs_sideways(db, best: dict) -> str:
    """How the kinematic position-error trials of a learned approach fared along its approach
    (error within 45 deg of the approach's direction on the table) and sideways: 'x % of n along, y %
    of m sideways'."""
    conn = experience.connect(db)
    try:
        trials = conn.execute("SELECT error_x_m, error_y_m, outcome FROM attempts WHERE source_id = ? AND purpose = ? "
                              "AND (error_x_m != 0 OR error_y_m != 0)", (best["source_id"], experience.POSITION_ERROR)
                              ).fetchall()
    finally:
        conn.close()
    along, side = [], []
    for ex, ey, outcome in trials:
        cos = abs(ex * math.cos(best["phi"]) + ey * math.sin(best["phi"])) / math.hypot(ex, ey)
        (along if cos >= math.cos(math.radians(45)) else side).append(outcome == FORCE_CLOSURE)
    return (f"{pct(sum(along) / len(along)) if along else '-'} of {len(along)} errors along the approach, "
            f"{pct(sum(side) / len(side)) if side else '-'} of {len(side)} sideways")


def contact_radii_mm(db, best: dict) -> list[float]:
    """Distances [mm] of the learned grasp's contacts from the object's vertical axis (object at the table
    centre, as the sweeps place it)."""
    conn = experience.connect(db)
    try:
        (contacts,) = conn.execute("SELECT contacts FROM attempts WHERE id = ?", (best["source_id"],)).fetchone()
    finally:
        conn.close()
    return [1000 * math.hypot(x, y) for x, y, _ in json.loads(contacts)["positions_m"]]


def claims(results: dict, db) -> list[str]:
    """The paper's claims, each checked against our numbers, with the experiment that decides it."""
    from pbd_grasp.experiments import counts

    out = []
    c = results.get(COUNTS)
    if c:
        dyn, reach = c["counts"]["dynamic"], c["counts"]["dynamic_reach"]
        nearest = min(c["ablations"].items(), key=lambda kv: abs(kv[1]["discarded"] - 1035), default=None)
        text = (f"**Section 5.1, 1,035 of 1,377 discarded**: ours {dyn['discarded']:,} "
                f"({dyn[DISCARDED_TABLE]:,} by the table"
                + (": without an arm model nothing is out of reach at the table centre" if not dyn[DISCARDED_REACH]
                   else "") + "). With the arm-reach model (shoulder beside the table, reach "
                f"{counts.REACH_MODEL['reach_m']:.2f} m at the wrist) {reach['discarded']:,} are discarded")
        if nearest:
            name, t = nearest
            others = ", ".join(f"{counts.ABLATIONS[n]['text']} {v['discarded']:,}"
                               for n, v in c["ablations"].items() if n != name)
            text += (f"; of the unknowns varied, {counts.ABLATIONS[name]['text']} moves the count nearest the "
                     f"paper's, to {t['discarded']:,}" + (f" (the others: {others})" if others else ""))
        text += (f". The force-closure share of the grasps that ran is {pct(dyn['fc_share'])} "
                 f"({pct(reach['fc_share'])} with the reach model) against the paper's 50 % (section 5.1 counts).")
        out.append(text)
    f9 = results.get(FIG9)
    if f9:
        from pbd_grasp.experiments.fig9 import verdict

        test = f9["tests"].get("dynamic_vs_kinematic")
        holds = bool(test) and test["p"] < 0.05 and test["median_difference"] > 0
        by_rank: dict[int, list[float]] = {}
        for r in read_csv(f9["csv"]):
            if r["mode"] == "dynamic" and r["rank"] != "0" and float(r["distance_cm"]) > 0:
                by_rank.setdefault(int(r["rank"]), []).append(float(r["success_rate"]))
        mean_of = {k: sum(v) / len(v) for k, v in by_rank.items()}
        pick = read_csv((results.get(FIG9_PICK) or {}).get("csv"))
        ranks = {int(r["rank"]): r["source_id"] for r in read_csv(f9["csv"]) if r["rank"] != "0"}
        picked = next((k for k, sid in ranks.items() if pick and sid == pick[0]["source_id"]), None)
        spread = (f" Over 1-4 cm the top-quality approach (rank 1) reaches {pct(mean_of.get(1))} under the controller"
                  + (f", the quality x robustness pick (rank {picked}) {pct(mean_of.get(picked))}" if picked else "")
                  + f"; the top {len(mean_of)} range from {pct(min(mean_of.values()))} to {pct(max(mean_of.values()))}."
                  if mean_of else "")
        out.append(f"**Fig. 9, \"dynamic simulation and the controller yields significantly better grasps than "
                   f"purely kinematic simulation\"**: {'holds' if holds else 'does not hold'} over the top approaches. "
                   f"{verdict(f9['tests'])}{spread} (Fig. 9 over the top approaches.)")
    f8 = rates_by_case(read_csv((results.get(FIG8) or {}).get("csv")))
    if f8:
        means = {case: moved_mean(r) for case, r in f8.items() if case[2] == "detailed"}
        power = {k: v for k, v in means.items() if k[1] == "wrap"}
        precision = {k: v for k, v in means.items() if k[1] != "wrap"}
        if power and precision:
            worst_power = min(power.items(), key=lambda kv: kv[1])
            best_precision = max(precision.items(), key=lambda kv: kv[1])
            holds = worst_power[1] > best_precision[1]
            text = (f"**Fig. 8, \"power grasps are more robust to position errors than precision grasps\"**: "
                    f"{'holds' if holds else 'does not hold for every case'}; mean success over 1-4 cm: "
                    + ", ".join(f"{o} / {g} {pct(v)}" for (o, g, _), v in sorted(means.items(), key=lambda kv: -kv[1])))
            if not holds:
                o, g, _ = worst_power[0]
                best = experience.best_approach(db, o, g, "detailed", "kinematic")
                text += (f". The weakest power grasp, {o} / {g}, is learned from "
                         f"({best_of(db, o, g, 'detailed', 'kinematic')}); its trials reach force closure for "
                         f"{along_vs_sideways(db, best)}: an error along the approach is taken up by the "
                         "approach search, which moves the hand to contact, a sideways one shifts the palm on the "
                         "face it was learned on (Fig. 8)")
            out.append(text + ".")
    fixed = results.get(FIG10)
    if fixed:
        share = fixed["success"] / fixed["cells"]
        re = results.get(FIG10_RE)
        out.append(f"**Fig. 10, \"the position of the bottle does not need to be very accurate\"**: "
                   f"{'holds' if share >= 2 / 3 else 'holds only in part'} with the paper's protocol (hand placed once "
                   f"for the nominal bottle): {fixed['success']} of {fixed['cells']} cells reach force closure"
                   + (f"; re-approaching the displaced bottle (not the paper's protocol): {re['success']} of "
                      f"{re['cells']}" if re else "") + " (Fig. 10).")
    tol = tolerances(read_csv((results.get(TABLE1) or {}).get("csv")))
    if tol:
        from pbd_grasp.experiments.rotation import PAPER_DEG

        off, top = [], max_tried(read_csv((results.get(TABLE1) or {}).get("csv")))
        for (o, g), k in tol.items():
            paper = PAPER_DEG.get((o, g), "")
            ours = "fails at 0" if k is None else (f">= {k}" if k == top else str(k))
            if paper.isdigit() and (k is None or abs(k - int(paper)) > 5 and not (k == top and top < int(paper))):
                off.append(f"{o} / {g} (paper {paper} deg, ours {ours} deg; learned approach "
                           f"{best_of(db, o, g, 'detailed', 'kinematic')})")
        mug = experience.best_approach(db, "mug", "precision_disc", "detailed", "kinematic")
        handle = ""
        if mug and any(c.startswith("mug / precision_disc") for c in off):
            radii = contact_radii_mm(db, mug)
            touches = any(r > 42.0 for r in radii)  # the detailed mug's wall ends 40 mm from its axis
            handle = (f" The learned mug precision disc's contacts lie {min(radii):.0f}-{max(radii):.0f} mm from the "
                      f"mug's axis: it {'touches' if touches else 'does not touch'} the handle (beyond 40 mm)"
                      + ("." if touches else ", so turning the mug changes nothing; the paper's precision grasps "
                         "\"target details of an object, e.g. ... the ear of the mug\", and a handle grasp does not "
                         "win on quality on our grid.")) if radii else ""
        same = "within 5 deg of the paper for every case (or at least as tolerant as the errors tried)."
        differ = ("differ by more than 5 deg for " + "; ".join(off) + ". A tolerance belongs to the approach the "
                  "quality measure picked on our grid (Table 1).")
        out.append("**Table 1, rotation tolerances**: " + (differ if off else same) + handle
                   + " The symmetric bottle and orange are unaffected, as in the paper.")
    tr = rates_by_case(read_csv((results.get(TRAINING) or {}).get("csv")))
    if tr:
        diffs = {(o, g): moved_mean(tr[(o, g, "primitive")]) - moved_mean(tr[(o, g, "detailed")])
                 for o, g, t in tr if t == "primitive" and (o, g, "detailed") in tr}
        small = sum(d >= -0.1 for d in diffs.values())
        listed = ", ".join(f"{o} / {g} {100 * d:+.0f}" for (o, g), d in diffs.items())
        out.append("**\"Training using the primitive models does not decrease the grasp success rate by much in most "
                   f"cases\"**: {'holds' if small * 2 >= len(diffs) else 'does not hold'} ({small} of {len(diffs)} "
                   f"cases within 10 points over 1-4 cm; {listed} points, primitive minus detailed; primitive vs "
                   "detailed training).")
    b = results.get(BREAKAWAY)
    if b:
        from pbd_grasp.robot.sim_settings import SimParams

        on, off = list(b["models"].values())[:2]

        def fig9_holds(model: dict) -> str:
            test = model["tests"].get("dynamic_vs_kinematic")
            if not test:
                return "not tested"
            holds = test["p"] < 0.05 and test["median_difference"] > 0
            return f"{'holds' if holds else 'does not hold'} (p = {test['p']:.3g})"

        closer = "the fixed coupling" if abs(off["counts"]["fc_share"] - 0.5) < abs(on["counts"]["fc_share"] - 0.5) \
            else "the TorqueSwitch"
        out.append(f"**Breakaway** (the paper's controller model keeps each finger's two joints in a fixed relation): "
                   f"force-closure share of the run grasps {pct(on['counts']['fc_share'])} with the TorqueSwitch, "
                   f"{pct(off['counts']['fc_share'])} with the fixed coupling (paper 50 %; {closer} is closer); the "
                   f"Fig.-9 claim over each model's top approaches {fig9_holds(on)} with the TorqueSwitch and "
                   f"{fig9_holds(off)} with the fixed coupling. The simulator's default is breakaway "
                   f"{'on' if SimParams().breakaway else 'off'} (SimParams.breakaway; breakaway on and off).")
    rec = results.get(RECOGNITION)
    if rec:
        out.append(f"**Section 5.3, object recognition ~100 %, grasp recognition ~96 %**: ours "
                   f"{100 * rec['object_accuracy']:.1f} % and {100 * rec['grasp_accuracy']:.1f} % on simulated "
                   "demonstrations and rendered scenes (grasp and object recognition).")
    return out


def demoted(markdown: str) -> str:
    """A step's markdown with every heading one level lower (embedded under the report's sections)."""
    return "\n".join("#" + line if line.startswith("#") else line for line in markdown.splitlines())


def render(results: dict, summary: list[SummaryRow], run: dict, out: Path, report_path: Path,
           before: dict | None) -> str:
    """The whole report as markdown; links relative to the report's folder."""
    rel = lambda p: os.path.relpath(Path(p), report_path.parent)  # noqa: E731
    m = run["machine"]
    dirty = run["version"].endswith("-dirty")
    lines = ["# Results: the paper's experiments in this cell", "",
             "This file is written by `pbd-grasp evaluate all` (`make results`); do not edit it by hand. The paper is "
             "Tegin, Ekvall, Kragic, Wikander, Iliev: *Demonstration-based learning and control for automatic "
             "grasping* (Intelligent Service Robotics, 2009).", "",
             f"- Code version **{run['version']}**" + (" (**uncommitted changes: not a result to cite**)" if dirty
                                                      else " (a clean commit)") + f", MuJoCo {m['mujoco']}, Python "
             f"{m['python']}", f"- Machine: {m['cpu']}, {m['cores']} cores, {m['os']}",
             f"- Started {run['started']}; wall time **{run['wall_s'] / 60:.1f} min**; load average (1/5/15 min) "
             f"{run['load_start']} at the start, {run['load_end']} at the end",
             f"- Command: `{run['command']}`; database `{run['db']}`; sweep seed S = {run.get('seed', '-')}"]
    conn = experience.connect(run["db"])
    try:
        versions = conn.execute("SELECT code_version, COUNT(*) FROM attempts GROUP BY code_version "
                                "ORDER BY COUNT(*) DESC").fetchall()
    finally:
        conn.close()
    lines.append("- Database rows by the code version that made them: "
                 + ", ".join(f"{v} ({n:,})" for v, n in versions)
                 + ("" if len(versions) == 1 else " (**resumed from rows of other versions**)"))
    lines += ["", "## The paper's numbers beside ours", ""]
    header = ["what", "paper", "ours"] + (["before"] if before is not None else [])
    table = [[r.what, r.paper, r.ours] + ([before.get(r.key, "-")] if before is not None else []) for r in summary]
    from pbd_grasp.experiments.common import markdown_table

    lines += [markdown_table(header, table), "## The paper's claims, checked", ""]
    lines += [f"- {c}" for c in claims(results, run["db"])]
    from pbd_grasp.experiments import verdicts

    csvs = {name: read_csv((results.get(name) or {}).get("csv")) for name in (FIG8, TABLE1, TABLE1_SPREAD, TRAINING)}
    lines += ["", "## Section 5, claim by claim", "",
              "Each claim with its verdict and the number that decides it; the rules are fixed before the run "
              "(pbd_grasp/experiments/verdicts.py).", "",
              markdown_table(["claim", "verdict", "deciding number", "experiment"], verdicts.table(results, csvs))]
    sections = [(COUNTS, "Section 5.1: the sweep counts"), (FIG9, "Fig. 9 over the top approaches"),
                (BREAKAWAY, "Breakaway on and off"), (FIG8, "Fig. 8: position error, kinematic"),
                (FIG9_PICK, "Fig. 9: position error, dynamic, one approach"), (FIG10, "Fig. 10: the bottle grid"),
                (FIG10_RE, "Fig. 10 variant: the hand re-approaches"), (TABLE1, "Table 1: rotation error"),
                (TRAINING, "Primitive vs detailed training"), (RECOGNITION, "Grasp and object recognition"),
                (FIGURES, "Figs. 6 and 7, and every learned best grasp"),
                (COUNTS_JOINT, "Section 5.1 over the unknowns jointly"), (FIG9_HELDOUT, "Fig. 9 on held-out trials"),
                (TABLE1_SPREAD, "Table 1 with its spread"), (DYNAMICS, "Figs. 7, 2 and 6 measured")]
    for name, title in sections:
        lines.append("")
        result = results.get(name)
        error = next((t["error"] for t in run["timing"] if t["step"] == name), "")
        if not result:
            lines += [f"## {title}", "", f"**This step failed**: {error or 'not run'}"]
            continue
        lines.append(demoted(Path(result["markdown"]).read_text(encoding="utf-8")))
        if error:
            lines += ["", f"**Part of this step failed**: {error}"]
        if name == FIGURES:
            for png in ("fig6.png", "fig7.png", "best_grasps.png"):
                if (out / png).is_file():
                    lines += ["", f"![{png}]({rel(out / png)})"]
        elif name == DYNAMICS:
            for png in ("fig7_convergence.png", "fig2_centering.png", "fig6_sliding.png"):
                if (out / png).is_file():
                    lines += ["", f"![{png}]({rel(out / png)})"]
        elif result.get("png"):
            lines += ["", f"![{Path(result['png']).name}]({rel(result['png'])})"]
        if result.get("csv"):
            lines += ["", f"Data: [{Path(result['csv']).name}]({rel(result['csv'])})"]
    lines += ["", "## Wall time, load average and seeds per step", ""]
    lines.append(markdown_table(["step", "command", "wall [s]", "load before -> after", "seeds"],
                                [[t["step"] + (f" (**failed**: {t['error']})" if t["error"] else ""),
                                  f"`{t['command']}`", f"{t['wall_s']:.1f}",
                                  f"{t['load_before']} -> {t['load_after']}", SEEDS.get(t["step"], "-")]
                                 for t in run["timing"]]))
    return "\n".join(lines) + "\n"
