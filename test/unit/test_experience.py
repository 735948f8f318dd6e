"""The grasp-experience database on real SQLite files: schema, indexes, retrieval by quality and by
quality x robustness, outcome counts, bad input."""
import sqlite3

import numpy as np
import pytest

from pbd_grasp.planning import experience as X
from pbd_grasp.vocabulary import DISCARDED_TABLE, FAILED, FORCE_CLOSURE, Contacts, GraspOutcome


def row(key, theta, outcome, eps=0.0, vol=0.0, strategy="power", grasp="wrap", purpose=X.LEARN,
        source_id=None, variant="primitive", mode="kinematic", attempt=0):
    """One complete database row for the rice box, as a sweep would write it."""
    r = {"job_key": key, "attempt": attempt, "purpose": purpose, "source_id": source_id,
         "object": "rice_box", "variant": variant, "grasp": grasp, "strategy": strategy,
         "mode": mode, "theta_rad": theta, "phi_rad": 0.5, "psi_rad": 0.25, "standoff_m": 0.25,
         "retraction_m": 0.0, "object_x_m": 0.0, "object_y_m": 0.0, "object_phi_rad": 0.0,
         "error_x_m": 0.0, "error_y_m": 0.0, "error_phi_rad": 0.0, "seed": 1, "sim_params": "",
         "code_version": "t"}
    contacts = Contacts(np.zeros((2, 3)), np.tile([0, 0, 1.0], (2, 1)), np.full(2, 1.0), ("a", "b"),
                        np.array([1.0, 2.0]))
    r.update(X.outcome_row(GraspOutcome(outcome, epsilon_l1=eps, volume_l1=vol,
                                        final_q_rad=np.array([0, 1, 1, 1.0]), contacts=contacts),
                           strategy))
    return r


@pytest.fixture
def db(tmp_path):
    path = tmp_path / "sub" / "exp.sqlite"
    conn = X.connect(path)
    ids = X.insert_rows(conn, [row("a", 0.1, FORCE_CLOSURE, eps=0.30),
                               row("b", 0.2, FORCE_CLOSURE, eps=0.20),
                               row("c", 0.3, FAILED),
                               row("d", 0.4, DISCARDED_TABLE),
                               row("e", 0.5, FORCE_CLOSURE, eps=0.9, variant="detailed")])
    conn.close()
    return path, ids


def test_best_approach_returns_the_highest_quality_force_closure_row(db):
    path, ids = db
    best = X.best_approach(path, "rice_box", "wrap", variant="primitive")
    assert best["source_id"] == ids[0] and best["theta"] == pytest.approx(0.1)
    assert best["quality"] == pytest.approx(0.30) and best["quality_measure"] == "epsilon_l1"
    assert (best["phi"], best["psi"], best["standoff"]) == (0.5, 0.25, 0.25)
    assert best["ranking"] == "quality" and best["robustness"] is None
    # Without a variant filter the detailed model's better row wins.
    assert X.best_approach(path, "rice_box", "wrap")["source_id"] == ids[4]
    # Nothing learned for this grasp / mode / file.
    assert X.best_approach(path, "rice_box", "precision_disc") is None
    assert X.best_approach(path, "rice_box", "wrap", mode="dynamic") is None
    assert X.best_approach(path.parent / "missing.sqlite", "rice_box", "wrap") is None


def test_robust_ranking_uses_position_error_success_rate(db):
    path, ids = db
    conn = X.connect(path)
    # Row a (quality 0.30) survives 1 of 4 pose errors, row b (0.20) all 4: 0.075 < 0.20.
    trials = [row(f"ta{i}", 0.1, FORCE_CLOSURE if i == 0 else FAILED, eps=0.3,
                  purpose=X.POSITION_ERROR, source_id=ids[0]) for i in range(4)]
    trials += [row(f"tb{i}", 0.2, FORCE_CLOSURE, eps=0.2, purpose=X.POSITION_ERROR,
                   source_id=ids[1]) for i in range(4)]
    X.insert_rows(conn, trials)
    conn.close()
    best = X.best_approach(path, "rice_box", "wrap", variant="primitive", robust=True)
    assert best["source_id"] == ids[1]
    assert best["robustness"] == pytest.approx(1.0) and best["score"] == pytest.approx(0.20)
    assert best["ranking"] == "quality_x_robustness"
    # Trials never count as learned grasps.
    assert X.best_approach(path, "rice_box", "wrap", variant="primitive")["source_id"] == ids[0]


def test_robust_falls_back_to_quality_without_trials(db):
    path, ids = db
    best = X.best_approach(path, "rice_box", "wrap", variant="primitive", robust=True)
    assert best["source_id"] == ids[0] and best["ranking"] == "quality"


def test_precision_rows_rank_by_volume(tmp_path):
    path = tmp_path / "p.sqlite"
    conn = X.connect(path)
    ids = X.insert_rows(conn, [row("p", 0.1, FORCE_CLOSURE, eps=0.5, vol=0.01, strategy="precision",
                                   grasp="two_finger_thumb"),
                               row("q", 0.2, FORCE_CLOSURE, eps=0.1, vol=0.02, strategy="precision",
                                   grasp="two_finger_thumb")])
    conn.close()
    best = X.best_approach(path, "rice_box", "two_finger_thumb")
    assert best["source_id"] == ids[1] and best["quality_measure"] == "volume_l1"


def test_rows_keep_joint_angles_and_contacts_and_retrieval_uses_the_index(db):
    path, ids = db
    conn = X.connect(path)
    r = conn.execute("SELECT * FROM attempts WHERE id = ?", (ids[0],)).fetchone()
    assert r["final_q_rad"] == "[0.0, 1.0, 1.0, 1.0]" and r["n_contacts"] == 2
    plan = " ".join(str(p[-1]) for p in conn.execute(
        "EXPLAIN QUERY PLAN SELECT * FROM attempts WHERE purpose='learn' AND object='rice_box' "
        "AND grasp='wrap' AND outcome='force_closure' ORDER BY quality DESC"))
    assert "attempts_best" in plan
    counts = X.outcome_counts(conn, purpose=X.LEARN)
    assert counts == {"force_closure": 3, "failed": 1, "simulation_error": 0,
                      "discarded_table": 1, "discarded_reach": 0}
    assert X.outcome_counts(conn, job_keys=["c", "d"])["failed"] == 1
    assert X.done_job_keys(conn) == {"a", "b", "c", "d", "e"}
    conn.close()


def test_a_job_is_stored_all_or_nothing(tmp_path):
    conn = X.connect(tmp_path / "x.sqlite")
    X.insert_rows(conn, [row("a", 0.1, FAILED)])
    broken = row("b", 0.2, FAILED, attempt=1)
    broken["outcome"] = "exploded"  # violates the outcome CHECK constraint
    with pytest.raises(sqlite3.IntegrityError):
        X.insert_rows(conn, [row("b", 0.2, FAILED), broken])
    assert X.done_job_keys(conn) == {"a"}
    with pytest.raises(ValueError, match="lacks columns"):
        X.insert_rows(conn, [{"job_key": "z"}])


@pytest.mark.parametrize("kwargs, word", [
    ({"object_name": "teapot"}, "unknown object"),
    ({"barrett_grasp": "fist"}, "unknown Barrett grasp"),
    ({"variant": "cad"}, "unknown variant"),
    ({"mode": "fast"}, "unknown mode"),
])
def test_retrieval_rejects_unknown_names(db, kwargs, word):
    args = {"object_name": "rice_box", "barrett_grasp": "wrap", **kwargs}
    with pytest.raises(ValueError, match=word):
        X.best_approach(db[0], **args)


def test_default_path_honours_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("PBD_GRASP_EXPERIENCE_DB", str(tmp_path / "e.sqlite"))
    assert X.default_db_path() == tmp_path / "e.sqlite"
    monkeypatch.delenv("PBD_GRASP_EXPERIENCE_DB")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    assert X.default_db_path() == tmp_path / "pbd_grasp" / "experience.sqlite"


def test_ranked_approaches_lists_the_top_n_and_robustness_counts_own_mode_and_settings_only(db):
    path, ids = db
    assert [b["source_id"] for b in X.ranked_approaches(path, "rice_box", "wrap", "primitive", count=5)] == ids[:2]
    assert [b["source_id"] for b in X.ranked_approaches(path, "rice_box", "wrap", count=1)] == [ids[4]]
    conn = X.connect(path)
    # Row a fails every dynamic trial but survives its kinematic ones and those of another simulator: only
    # trials in its own mode and settings count.
    trials = [row(f"k{i}", 0.1, FORCE_CLOSURE, purpose=X.POSITION_ERROR, source_id=ids[0]) for i in range(3)]
    trials += [row(f"d{i}", 0.1, FAILED, purpose=X.POSITION_ERROR, source_id=ids[0], mode="dynamic")
               for i in range(3)]
    other = row("s", 0.1, FAILED, purpose=X.POSITION_ERROR, source_id=ids[1])
    other["sim_params"] = X.sim_params_text((("breakaway", False),))
    X.insert_rows(conn, trials + [other])
    conn.close()
    best = X.best_approach(path, "rice_box", "wrap", "primitive", robust=True)
    assert (best["source_id"], best["robustness"], best["trials"]) == (ids[0], 1.0, 3)
    # Rows learned with other simulator settings are their own experience.
    assert X.best_approach(path, "rice_box", "wrap", sim_params='{"breakaway": false}') is None
    with pytest.raises(ValueError, match="count"):
        X.ranked_approaches(path, "rice_box", "wrap", count=0)


def test_a_database_made_before_sim_params_is_migrated(tmp_path):
    path = tmp_path / "old.sqlite"
    with sqlite3.connect(path) as conn:
        conn.executescript(X.SCHEMA.replace("    sim_params TEXT NOT NULL DEFAULT '',  -- JSON of the simulator "
                                            "settings that differ from the defaults\n", ""))
        assert "sim_params" not in {r[1] for r in conn.execute("PRAGMA table_info(attempts)")}
    conn = X.connect(path)
    X.insert_rows(conn, [row("a", 0.1, FORCE_CLOSURE, eps=0.3)])
    conn.close()
    assert X.best_approach(path, "rice_box", "wrap")["sim_params"] == ""


def test_an_approach_learned_twice_is_ranked_once(db):
    path, ids = db
    conn = X.connect(path)
    (again,) = X.insert_rows(conn, [row("a2", 0.1, FORCE_CLOSURE, eps=0.30)])  # row a, learned again
    conn.close()
    ranked = X.ranked_approaches(path, "rice_box", "wrap", "primitive", count=3)
    assert [b["source_id"] for b in ranked] == ids[:2] and again not in [b["source_id"] for b in ranked]


def test_retrieval_never_mixes_control_laws_unless_asked(tmp_path):
    path = tmp_path / "laws.sqlite"
    conn = X.connect(path)
    hybrid, position = X.insert_rows(conn, [row("h", 0.1, FORCE_CLOSURE, eps=0.2)]
                                     + [dict(row("p", 0.2, FORCE_CLOSURE, eps=0.5),
                                             law="position:0123456789ab")])
    conn.close()
    assert X.best_approach(path, "rice_box", "wrap")["source_id"] == hybrid  # the default law's rows only
    best = X.best_approach(path, "rice_box", "wrap", law="position:0123456789ab")
    assert best["source_id"] == position and best["law"] == "position:0123456789ab"
    assert X.best_approach(path, "rice_box", "wrap", law=None)["source_id"] == position  # asked: mixed


def test_a_database_made_before_the_law_column_gets_it_with_the_default_law(tmp_path):
    path = tmp_path / "old.sqlite"
    with sqlite3.connect(path) as conn:  # the schema of before (no law column), one learned row
        conn.executescript(X.SCHEMA.replace("    law TEXT NOT NULL DEFAULT '',", "").split("CREATE INDEX")[0])
        old = {k: v for k, v in row("a", 0.1, FORCE_CLOSURE, eps=0.3).items()}
        conn.execute(f"INSERT INTO attempts ({', '.join(old)}) VALUES ({', '.join('?' * len(old))})",
                     list(old.values()))
    assert X.best_approach(path, "rice_box", "wrap")["law"] == ""
