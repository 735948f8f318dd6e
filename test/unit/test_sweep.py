"""Sweeps on the real simulator through real spawn worker processes into real SQLite files:
deterministic, resumable, every outcome recorded, and an interrupted sweep loses nothing."""
import json
import signal
import sqlite3
import subprocess
import sys
import time
from dataclasses import replace

import pytest

from pbd_grasp.learning import sweep
from pbd_grasp.parameters import load_node_params
from pbd_grasp.planning import approaches, experience
from pbd_grasp.vocabulary import OUTCOMES, Approach, TablePose

SETTINGS = load_node_params("experience")


def jobs_for(grasp="wrap", grid=(3, 3, 3), mode="kinematic"):
    grid = approaches.spherical_grid(*grid, theta_range_rad=tuple(SETTINGS["theta_range_rad"]))
    return sweep.learn_jobs("rice_box", grasp, mode, "detailed", grid, SETTINGS)


def table(db):
    """Every stored result, comparable across runs (no ids, times or versions)."""
    with sqlite3.connect(db) as conn:
        return sorted(conn.execute(
            "SELECT job_key, attempt, outcome, round(quality, 12), final_q_rad, n_contacts, "
            "retraction_m FROM attempts"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """A 3 x 3 x 3 kinematic precision sweep (27 approaches x 6 retractions), two spawn workers."""
    db = tmp_path_factory.mktemp("ref") / "exp.sqlite"
    jobs = jobs_for("two_finger_thumb")
    report = sweep.run_sweep(jobs, db, workers=2, progress=False)
    return jobs, db, report


def test_small_sweep_lands_in_the_database_with_every_outcome(reference):
    jobs, db, report = reference
    assert report.jobs == report.ran == 27 and report.skipped == 0
    rows = table(db)
    assert len(rows) == 27 * 6 == sum(report.counts.values())
    by_outcome = {o: sum(1 for r in rows if r[2] == o) for o in OUTCOMES}
    assert by_outcome == report.counts
    # Approaches from below the table top are discarded, the others are grasped and rated.
    assert report.counts["discarded_table"] > 0
    assert report.counts["failed"] + report.counts["force_closure"] > 0
    retractions = sorted({r[6] for r in rows})
    assert retractions == pytest.approx([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    with sqlite3.connect(db) as conn:
        version = conn.execute("SELECT DISTINCT code_version FROM attempts").fetchall()
    assert version == [(experience.code_version(),)] and version[0][0] != "unknown"


def test_sweep_is_deterministic_across_worker_counts(reference, tmp_path):
    jobs, db, _ = reference
    sweep.run_sweep(list(reversed(jobs)), tmp_path / "again.sqlite", workers=1, progress=False)
    assert table(tmp_path / "again.sqlite") == table(db)


def test_finished_jobs_are_not_run_again(reference, tmp_path):
    jobs, db, _ = reference
    before = table(db)
    report = sweep.run_sweep(jobs, db, workers=2, progress=False)
    assert (report.ran, report.skipped) == (0, 27)
    assert table(db) == before
    # Extending the sweep runs only the new approaches.
    extra = sweep.learn_jobs("rice_box", "two_finger_thumb", "kinematic", "detailed",
                             [Approach(0.3, 0.2, 0.1)], SETTINGS)
    report = sweep.run_sweep(jobs + extra, db, workers=0, progress=False)
    assert (report.ran, report.skipped, report.jobs) == (1, 27, 28)


def test_a_job_that_raises_is_recorded_as_simulation_error(tmp_path):
    # a pose error that puts the believed object 5 m off the table: the simulator refuses to plan for it
    bad = [sweep.GraspJob("rice_box", "detailed", "kinematic", Approach(0.5, 0.0, 0.0), sweep.barrett_scheme("wrap"),
                          error=TablePose(5.0, 0.0, 0.0))]
    report = sweep.run_sweep(bad, tmp_path / "e.sqlite", workers=0, progress=False)
    assert report.counts["simulation_error"] == 1
    with sqlite3.connect(tmp_path / "e.sqlite") as conn:
        (message,) = conn.execute("SELECT message FROM attempts").fetchone()
    assert "believed pose" in message and "off the table" in message


def cli(*args):
    return [sys.executable, "-c", "import sys; from pbd_grasp.cli import main; sys.exit(main())",
            *args]


def test_interrupted_sweep_loses_nothing_and_resumes(tmp_path):
    db = tmp_path / "exp.sqlite"
    args = ("learn", "--object", "rice_box", "--grasp", "two_finger_thumb", "--variant", "detailed",
            "--grid", "5", "9", "5", "--workers", "2", "--db", str(db))
    # SIGINT at its default even when this test runs as a background job (which ignores it)
    proc = subprocess.Popen(cli(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # interrupt once some, not all, jobs are committed
        done = len(experience.done_job_keys(experience.connect(db))) if db.exists() else 0
        if done >= 20:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "job/s" in err  # the progress bar shows the rate
    conn = experience.connect(db)
    kept = experience.done_job_keys(conn)
    per_job = conn.execute("SELECT job_key, COUNT(*) FROM attempts GROUP BY job_key").fetchall()
    conn.close()
    assert 20 <= len(kept) < 225
    assert all(n == 6 for _, n in per_job)  # each job stored whole: all six retractions
    interrupted = table(db)
    resumed = subprocess.run(cli(*args, "--json", "--no-progress"), capture_output=True, text=True,
                             timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout)
    assert summary["skipped"] == len(kept) and summary["ran"] == 225 - len(kept)
    final = table(db)
    assert set(interrupted) <= set(final) and len(final) == 225 * 6
    # Same as one uninterrupted run of the same jobs.
    sweep.run_sweep(jobs_for("two_finger_thumb", (5, 9, 5)), tmp_path / "whole.sqlite",
                    workers=2, progress=False)
    assert final == table(tmp_path / "whole.sqlite")


def test_dynamic_sweep_runs_five_second_episodes_under_the_controller(tmp_path):
    jobs = jobs_for("two_finger_thumb", (3, 3, 2), mode="dynamic")
    report = sweep.run_sweep(jobs, tmp_path / "dyn.sqlite", workers=2, progress=False)
    assert sum(report.counts.values()) == 18  # one episode per approach
    with sqlite3.connect(tmp_path / "dyn.sqlite") as conn:
        run = conn.execute("SELECT sim_time_s, retraction_m, message FROM attempts "
                           "WHERE outcome IN ('force_closure', 'failed')").fetchall()
    assert run and all(t == pytest.approx(5.0) for t, _, _ in run)
    assert all(r == pytest.approx(0.01) for _, r, _ in run)  # one retraction step d
    assert all("controller" in m for _, _, m in run)


def test_simulator_overrides_are_checked_stored_and_dynamic_only_ones_leave_kinematic_jobs_alone():
    scheme, a = sweep.barrett_scheme("wrap"), Approach(0.0, 0.0, 0.0)
    job = lambda mode, **kw: sweep.GraspJob("rice_box", "detailed", mode, a, scheme, **kw)  # noqa: E731
    assert job("kinematic", sim={"breakaway": True}).key == job("kinematic").key  # the close breaks away anyway
    # Settings are stored as they differ from the reference model (the TorqueSwitch on, every row made before
    # sim_params existed): the default dynamic model (off) is not it, a job asking for it back is.
    on = job("dynamic", sim={"breakaway": True})
    assert job("dynamic").settings == (("breakaway", False),) and on.settings == () and on.sim == (("breakaway", True),)
    assert job("dynamic", sim={"breakaway": False}).key == job("dynamic").key != on.key
    assert replace(on, seed=3).settings == ()  # a copied job keeps its model
    with pytest.raises(ValueError, match="unknown simulator setting"):
        job("dynamic", sim={"breakaway_n": 1.0})
    with pytest.raises(ValueError, match="reach_m"):
        job("kinematic", sim={"reach_m": -1.0})
    (row,) = sweep.run_job(job("kinematic", sim={"object_scale": [0.8, 0.8, 0.8]}))
    assert row["sim_params"] == '{"object_scale": [0.8, 0.8, 0.8]}' and row["outcome"] in OUTCOMES


def test_named_early_stop_rules_are_checked_and_databases_of_the_bool_option_keep_their_keys():
    """Keys computed by 813dfc0, when early_stop was a bool: a database learned then (with or without
    --early-stop) resumes instead of running every job again beside its old rows."""
    settings = load_node_params("experience")
    grid = approaches.configured_grid(settings, (3, 4, 2))[:2]
    keys = lambda rule: [j.key for j in sweep.learn_jobs(  # noqa: E731
        "rice_box", "wrap", "dynamic", "detailed", grid, settings, early_stop=rule)]
    assert keys("") == ["98ad8cb5d49907614e816cc3", "d579d3cc8b6e0ecb17c81413"]
    assert keys("default") == ["25334a28eecf479fe6924960", "e720f2bf1ae4080b77342a37"]
    assert len(set(keys("strict")) | set(keys("default")) | set(keys(""))) == 6
    (kinematic,) = sweep.learn_jobs("rice_box", "wrap", "kinematic", "detailed", grid[:1], settings,
                                    early_stop="strict")
    assert kinematic.early_stop == "" and kinematic.key == "9c1d73bc29941e3badb0afc7"  # dynamic only
    with pytest.raises(ValueError, match="early-stop rule"):
        keys("fastest")


def test_the_law_enters_the_key_and_the_rows_and_retrieval_keeps_laws_apart(tmp_path):
    """Keys computed at 7fdf51b, before laws had names: the default law's jobs keep them (a database
    learned then resumes); another law, or other gains, gets other keys, so a position-law sweep into a
    hybrid-law database runs its jobs instead of returning the hybrid law's rows."""
    settings = load_node_params("experience")
    grid = approaches.configured_grid(settings, (3, 4, 2))[:2]
    jobs = lambda law: sweep.learn_jobs("rice_box", "wrap", "dynamic", "detailed", grid, settings, law=law)  # noqa: E731
    hybrid, position = jobs("hybrid"), jobs("position")
    assert [j.key for j in hybrid] == ["98ad8cb5d49907614e816cc3", "d579d3cc8b6e0ecb17c81413"]
    assert all(j.law == "" and j.law_identity == "" for j in hybrid)
    assert {j.law_identity for j in position} == {sweep.registry.identity("position", {})}
    assert not {j.key for j in position} & {j.key for j in hybrid}
    stiff = replace(hybrid[0], law="hybrid", law_params=sweep.law_of("hybrid", {"ramp_s": 0.5})[1])
    assert stiff.law_identity.startswith("hybrid:") and stiff.key not in {j.key for j in hybrid}
    with pytest.raises(ValueError, match="dynamic episodes only"):
        replace(hybrid[0], mode="kinematic", law="position")
    with pytest.raises(ValueError, match="no control law 'pd_plus' is installed"):
        jobs("pd_plus")

    db = tmp_path / "two_laws.sqlite"
    first = sweep.run_sweep(hybrid, db, workers=0, progress=False)
    second = sweep.run_sweep(position, db, workers=0, progress=False)
    assert (first.ran, second.ran, second.skipped) == (2, 2, 0)
    with sqlite3.connect(db) as conn:
        laws = sorted(conn.execute("SELECT law, COUNT(*) FROM attempts GROUP BY law"))
    assert laws == [("", 2), (position[0].law_identity, 2)]
