"""The evaluate experiments: their rules (tolerance, grid, cases), each protocol checked on a small grid
(the Fig. 10 hand pose, the Fig. 9 set and its robust choice, the reach rule) and `evaluate all` end to
end on a tiny grid (MuJoCo + hybrid controller in spawn workers, SQLite, CSV/PNG/markdown, the report)."""
import argparse
import csv
import shutil
import sqlite3

import pytest

from pbd_grasp.cli import main
from pbd_grasp.experiments import bottle_grid, common, counts, position, rotation
from pbd_grasp.planning import experience
from pbd_grasp.vocabulary import DISCARDED_REACH, FORCE_CLOSURE, PLACED


def test_rotation_tolerance_is_the_largest_error_survived_on_both_sides():
    errors = [-3, -2, -1, 0, 1, 2, 3]
    assert rotation.tolerance_deg(errors, [True] * 7) == 3
    assert rotation.tolerance_deg(errors, [False, True, True, True, True, True, True]) == 2
    assert rotation.tolerance_deg(errors, [True, True, True, True, False, True, True]) == 0
    assert rotation.tolerance_deg(errors, [True, True, True, False, True, True, True]) is None


def test_the_paper_table_is_carried_beside_ours():
    assert rotation.PAPER_DEG[("rice_box", "wrap")] == "17"
    assert rotation.PAPER_DEG[("mug", "precision_disc")] == "0"
    assert len([k for k in rotation.PAPER_DEG if "symmetric" not in rotation.PAPER_DEG[k]]) == 5


def test_random_position_errors_have_the_requested_length():
    import numpy as np

    errors = common.random_planar_errors(0.03, 50, np.random.default_rng(1))
    assert len(errors) == 50
    assert all(abs(np.hypot(e.x, e.y) - 0.03) < 1e-12 and e.phi == 0.0 for e in errors)


@pytest.mark.parametrize("text", ["teapot:wrap", "mug:fist", "mug"])
def test_bad_case_names_the_problem(text):
    with pytest.raises(ValueError, match="OBJECT:GRASP"):
        position.parse_case(text)


def test_bottle_grid_spacing_matches_the_paper():
    assert list(bottle_grid.grid_mm(20, 40)) == [-40, -20, 0, 20, 40]


def test_bottle_grid_writes_csv_png_and_markdown_from_the_database(tmp_path, capsys):
    db = tmp_path / "exp.sqlite"
    code = main(["evaluate", "bottle-grid", "--db", str(db), "--out", str(tmp_path),
                 "--half-extent-mm", "20", "--no-progress", "--mode", "kinematic"])
    assert code == 0
    with open(tmp_path / "bottle_grid_kinematic.csv") as f:
        rows = list(csv.DictReader(f))
    # The paper's protocol: the grid in front of the palm only (y >= 0), the hand placed once.
    assert len(rows) == 6 and {(float(r["x_mm"]), float(r["y_mm"])) for r in rows} == {
        (x, y) for x in (-20.0, 0.0, 20.0) for y in (0.0, 20.0)}
    with sqlite3.connect(db) as conn:
        stored = sorted(conn.execute("SELECT outcome FROM attempts WHERE purpose = 'bottle_grid_fixed_hand'"))
    assert sorted((r["outcome"],) for r in rows) == stored
    md = (tmp_path / "bottle_grid_kinematic.md").read_text()
    assert "Paper (Fig. 10" in md and "| y = 20 |" in md and "placed once" in md
    assert (tmp_path / "bottle_grid_kinematic.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Bottle errors are the negated displacement: the hand plans for the nominal position.
    with sqlite3.connect(db) as conn:
        offsets = conn.execute("SELECT object_x_m + error_x_m, object_y_m + error_y_m "
                               "FROM attempts").fetchall()
    assert all(abs(x) < 1e-12 and abs(y) < 1e-12 for x, y in offsets)
    # The earlier variant stays available, labelled: the hand re-approaches, the grid spans y < 0 too.
    assert main(["evaluate", "bottle-grid", "--db", str(db), "--out", str(tmp_path), "--half-extent-mm", "20",
                 "--no-progress", "--mode", "kinematic", "--hand", "reapproach"]) == 0
    assert "re-approaches" in (tmp_path / "bottle_grid_kinematic_reapproach.md").read_text()
    assert len(read_csv(tmp_path / "bottle_grid_kinematic_reapproach.csv")) == 9


def parsed(module, *argv):
    """The experiment's own command line parsed (what `pbd-grasp evaluate <name>` hands to run)."""
    parser = argparse.ArgumentParser()
    module.add_arguments(parser)
    return parser.parse_args([str(a) for a in argv])


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_the_fig10_hand_pose_is_the_same_in_every_cell(tmp_path):
    from pbd_grasp.sim import HandSimulator
    from pbd_grasp.vocabulary import ObjectPlacement

    ctx = common.Context(parsed(bottle_grid, "--db", tmp_path / "e.sqlite", "--out", tmp_path))

    def palms(hand):
        xs, ys, cells, jobs = bottle_grid.grid_jobs(ctx, "dynamic", "detailed", 20.0, 40.0, hand)
        out = []
        for job in jobs:
            sim = HandSimulator([ObjectPlacement("bottle", job.object_pose)], "detailed")
            placed = sim.place_hand(job.approach, job.scheme.preshape_rad, job.believed_pose(), job.fixed_hand)
            out.append((placed, *(tuple(v) for v in sim.palm_pose())))
        return cells, out

    cells, fixed = palms(bottle_grid.FIXED)
    assert len(cells) == 5 * 3 and min(y for _, y in cells) == 0.0  # no cell puts the bottle in the palm
    assert len({(pos, quat) for _, pos, quat in fixed}) == 1
    # Cells close to the palm and far to the side would put the bottle into the open fingers: refused.
    assert PLACED in {p for p, _, _ in fixed} and {p for p, _, _ in fixed} <= {PLACED, DISCARDED_REACH}
    _, moving = palms(bottle_grid.REAPPROACH)
    assert len({pos for _, pos, _ in moving}) > 1  # the other variant follows the bottle


def test_fig9_protocol_runs_the_top_n_under_the_same_errors_and_picks_the_best_product(tmp_path):
    db, out = tmp_path / "e.sqlite", tmp_path / "out"
    small = ["--db", db, "--out", out, "--grid", 3, 5, 3, "--trials", 2, "--distances-cm", 0, 2, "--no-progress"]
    assert main(["evaluate", "fig9", "--top", "3", *map(str, small)]) == 0
    top = experience.ranked_approaches(db, "rice_box", "two_finger_thumb", "detailed", "dynamic", 3)
    assert len(top) == 3
    rows = [r for r in read_csv(out / "fig9.csv") if r["rank"] != "0"]
    for mode in ("dynamic", "kinematic"):
        assert sorted({(int(r["rank"]), int(r["source_id"])) for r in rows if r["mode"] == mode}) == [
            (i + 1, b["source_id"]) for i, b in enumerate(top)]
    with sqlite3.connect(db) as conn:
        trials = conn.execute("SELECT source_id, mode, error_x_m, error_y_m, outcome, purpose FROM attempts "
                              "WHERE purpose != 'learn'").fetchall()
    errors = {}
    for source, mode, ex, ey, _, _ in trials:
        errors.setdefault((source, mode), set()).add((round(ex, 12), round(ey, 12)))
    assert len(set(map(frozenset, errors.values()))) == 1  # every approach, both modes: the same errors
    # Robust selection: the approach with the best quality x (force-closure rate of its dynamic trials).
    rate = {b["source_id"]: sum(o == FORCE_CLOSURE for s, m, _, _, o, p in trials
                                if s == b["source_id"] and m == "dynamic" and p == "position_error") / 4
            for b in top}
    product = {b["source_id"]: b["quality"] * rate[b["source_id"]] for b in top}
    robust = experience.best_approach(db, "rice_box", "two_finger_thumb", "detailed", "dynamic", robust=True)
    assert robust["source_id"] == max(product, key=product.get) and robust["ranking"] == "quality_x_robustness"
    assert robust["score"] == pytest.approx(max(product.values()))
    # `evaluate position --mode dynamic` takes that approach and re-uses its trials (nothing runs again).
    before = len(experience.done_job_keys(experience.connect(db)))
    assert main(["evaluate", "position", "--mode", "dynamic", *map(str, small)]) == 0
    picked = read_csv(out / "position_dynamic.csv")
    assert {int(r["source_id"]) for r in picked} == {robust["source_id"]}
    assert {r["ranking"] for r in picked} == {"quality_x_robustness"}
    assert len(experience.done_job_keys(experience.connect(db))) == before
    md = (out / "fig9.md").read_text()
    assert "significantly better" in md and "Wilcoxon" in md and "quality x robustness pick" in md


def test_the_reach_rule_applied_to_a_sweep_equals_the_simulators_reach_check(tmp_path):
    ctx = common.Context(parsed(counts, "--db", tmp_path / "e.sqlite", "--out", tmp_path, "--grid", 3, 9, 2,
                                "--no-progress"))
    plain = ctx.learn_jobs(counts.OBJECT, counts.GRASP, counts.VARIANT, "kinematic")
    reach = ctx.learn_jobs(counts.OBJECT, counts.GRASP, counts.VARIANT, "kinematic", tuple(counts.REACH_MODEL.items()))
    plain_rows, reach_rows = ctx.run(plain, "plain"), ctx.run(reach, "reach")
    filtered = counts.with_reach(plain, plain_rows, counts.arm_distances(plain), counts.REACH_MODEL["reach_m"])
    simulated = counts.outcomes_of(reach, reach_rows)
    assert filtered == simulated and "discarded_reach" in simulated
    t = counts.tally(simulated)
    assert t["approaches"] == 3 * 9 * 2 * 6 and t["discarded"] + t["run"] == t["approaches"]


def test_the_steps_of_evaluate_all_pass_their_options_on(tmp_path):
    from pbd_grasp.experiments import all as everything

    args = parsed(everything, "--db", tmp_path / "e.sqlite", "--out", tmp_path, "--grid", 3, 5, 3, "--top", 7,
                  "--trials", 4, "--no-ablations", "--no-graph")
    plan = everything.steps(args)
    assert len(plan) == 15 and len({s.name for s in plan}) == 15
    for step in plan:
        module, step_args = everything.parse_step(step)
        assert step_args.out == tmp_path
        if hasattr(step_args, "grid"):
            assert step_args.grid == [3, 5, 3] and step_args.db == tmp_path / "e.sqlite"
        if module.NAME in ("fig9", "breakaway"):
            assert (step_args.top, step_args.trials) == (7, 4)
    assert "--top 7" in everything.command_line(args) and "--no-graph" in everything.command_line(args)


# The steps of issue 25 at their smallest: the joint study on the sweeps the other steps make already.
SMALL_NEW = ["--heldout-trials", "1", "--spread-top", "2", "--sliding-top", "1", "--joint-box", "1.0",
             "--joint-preshape-rad", "0.0", "0.6"]


def test_evaluate_all_on_a_small_grid_writes_the_report(tmp_path):
    db, out = tmp_path / "e.sqlite", tmp_path / "results"
    report = tmp_path / "RESULTS.md"
    code = main(["evaluate", "all", "--db", str(db), "--out", str(out), "--report", str(report), "--grid", "2", "3",
                 "2", "--top", "2", "--trials", "1", "--fig8-trials", "1", "--training-trials", "1",
                 "--rotation-max-deg", "1", "--bottle-half-extent-mm", "20", "--ablation", "preshape_0.6",
                 "--demonstrators", "1", "--scenes", "1", "--no-graph", "--allow-dirty", "--no-progress", *SMALL_NEW])
    assert code == 0
    text = report.read_text()
    for needle in ("Code version", "MuJoCo", "wall time", "## The paper's numbers beside ours",
                   "## The paper's claims, checked", "1,035", "Fig. 9", "Fig. 10", "Table 1", "Breakaway",
                   "recognition", "Wall time, load average and seeds per step", "](results/fig6.png)",
                   "## Section 5, claim by claim", "Fig. 9 on held-out trials", "over the unknowns jointly",
                   "Table 1 with its spread", "](results/fig7_convergence.png)"):
        assert needle in text, needle
    keys = {r["key"] for r in read_csv(out / "summary.csv")}
    assert {"s51.discarded", "s51.reach.discarded", "s51.ablation.preshape_0.6.discarded", "fig9.claim",
            "fig10.fixed", "fig10.reapproach", "table1.mug.precision_disc", "recognition.grasp",
            "breakaway.off.fc_share", "s51.joint.within", "fig9.heldout.on.dynamic_vs_kinematic"} <= keys
    # Resumable: a second run finds every job in the database and adds a column from the first.
    shutil.copy(out / "summary.csv", tmp_path / "before.csv")
    jobs = len(experience.done_job_keys(experience.connect(db)))
    code = main(["evaluate", "all", "--db", str(db), "--out", str(out), "--report", str(report), "--grid", "2", "3",
                 "2", "--top", "2", "--trials", "1", "--fig8-trials", "1", "--training-trials", "1",
                 "--rotation-max-deg", "1", "--bottle-half-extent-mm", "20", "--ablation", "preshape_0.6",
                 "--demonstrators", "1", "--scenes", "1", "--no-graph", "--allow-dirty", "--no-progress", *SMALL_NEW,
                 "--before", str(tmp_path / "before.csv")])
    assert code == 0 and len(experience.done_job_keys(experience.connect(db))) == jobs
    assert "| what | paper | ours | before |" in report.read_text()


def test_wilson_and_newcombe_intervals_match_their_published_values():
    from pbd_grasp.experiments import stats

    # Newcombe (1998), Table I: 81/263 -> 0.2553-0.3662; 0/10 -> 0-0.2775; and the difference 56/70 - 48/80
    # (Table II, example (a)) -> 0.0524-0.3339.
    assert stats.wilson(81, 263) == pytest.approx((0.2553, 0.3662), abs=1e-4)
    assert stats.wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    d, low, high = stats.difference(56, 70, 48, 80)
    assert (d, low, high) == pytest.approx((0.2, 0.0524, 0.3339), abs=1e-4)
    assert stats.mcnemar_greater(9, 1) == pytest.approx(11 / 1024)  # P(X >= 9), X ~ Bin(10, 1/2)
    assert stats.mcnemar_greater(0, 0) == 1.0
    with pytest.raises(ValueError, match="successes"):
        stats.wilson(11, 10)


def test_fig9_heldout_chooses_on_training_trials_and_tests_on_fresh_ones(tmp_path):
    from pbd_grasp.experiments import fig9_heldout
    from pbd_grasp.robot import sim_settings

    db, out = tmp_path / "e.sqlite", tmp_path / "out"
    assert main(["evaluate", "fig9-heldout", "--db", str(db), "--out", str(out), "--grid", "3", "5", "3", "--top", "2",
                 "--train-trials", "2", "--heldout-trials", "3", "--distances-cm", "0", "2", "--coupling", "on",
                 "--no-progress"]) == 0
    with sqlite3.connect(db) as conn:
        trials = conn.execute("SELECT purpose, mode, source_id, error_x_m, error_y_m, outcome FROM attempts "
                              "WHERE purpose != 'learn'").fetchall()
    train = {(round(x, 12), round(y, 12)) for p, *_, x, y, _ in trials if p != fig9_heldout.HELDOUT}
    held = {(round(x, 12), round(y, 12)) for p, *_, x, y, _ in trials if p == fig9_heldout.HELDOUT}
    assert (0.0, 0.0) in held and len(held - {(0.0, 0.0)}) == 3 and not (held - {(0.0, 0.0)}) & train
    # Each mode's pick is its best candidate by quality x training success, found in the rows.
    for mode, purpose in (("dynamic", "position_error"), ("kinematic", fig9_heldout.TRAIN_KINEMATIC)):
        sim_text = experience.sim_params_text(sim_settings.overrides((("breakaway", True),), mode))
        top = experience.ranked_approaches(db, "rice_box", "two_finger_thumb", "detailed", mode, 2, sim_params=sim_text)
        score = {b["source_id"]: b["quality"] * sum(o == FORCE_CLOSURE for p, m, s, _, _, o in trials
                                                    if p == purpose and m == mode and s == b["source_id"]) / 4
                 for b in top}
        picked = {s for p, m, s, *_ in trials if p == fig9_heldout.HELDOUT and m == mode}
        assert max(score, key=score.get) in picked
    rows = read_csv(out / "fig9_heldout.csv")
    assert {r["curve"] for r in rows} == {label for _, _, label in fig9_heldout.CURVES}
    assert {(r["distance_cm"], r["trials"]) for r in rows} == {("0.0", "2"), ("2.0", "3")}
    md = (out / "fig9_heldout.md").read_text()
    assert "McNemar" in md and "Wilson" in md and "**Verdict**" in md


def test_the_joint_study_without_rules_is_the_sweep_and_its_rules_only_discard(tmp_path):
    from pbd_grasp.experiments import counts_joint

    ctx = common.Context(parsed(counts_joint, "--db", tmp_path / "e.sqlite", "--out", tmp_path, "--grid", 3, 9, 2,
                                "--no-progress"))
    jobs = counts_joint.sweep_jobs(ctx, 1.0, 0.0)
    assert jobs == ctx.learn_jobs(counts.OBJECT, counts.GRASP, counts.VARIANT, "dynamic")  # the learning sweep
    assert counts_joint.sweep_jobs(ctx, 0.8, 0.0)[0].purpose == "ablation:box_0.8"  # evaluate counts' ablation
    results = ctx.run(jobs, "joint")
    heights, reach = counts_joint.geometry(jobs)
    plain = counts.tally(counts.outcomes_of(jobs, results))
    assert counts.tally(counts_joint.apply_rules(jobs, results, heights, reach, None, None)) == plain
    strict = counts.tally(counts_joint.apply_rules(jobs, results, heights, reach, 0.08, 0.65))
    assert strict["discarded"] >= plain["discarded"] and strict[FORCE_CLOSURE] <= plain[FORCE_CLOSURE]
    assert strict["approaches"] == plain["approaches"]
    # An approach the simulator placed has its palm above the table; a refused one has no height.
    placed = [j for j, h in zip(jobs, heights) if h == h]
    assert placed and all(h > 0 for h in heights if h == h)
