"""The grasp-experience database (paper section 4): one SQLite row per evaluated grasp attempt.

Learning sweeps (`purpose = 'learn'`) store every approach they tried with its outcome and quality;
the pose-error experiments store their trials with `purpose` naming the experiment and `source_id`
pointing at the learned row whose approach they re-ran under a pose error. Retrieval (section 4.2)
returns the approach of the best learned grasp, by quality or by quality x robustness, where robustness
is the force-closure rate of that row's position-error trials.

Units: angles [rad], lengths [m], forces [N], times [s]. Arrays are stored as JSON lists.
The database file is safe to read while a sweep writes it (WAL journal).
"""
from __future__ import annotations

import json
import math
import os
import sqlite3
import subprocess
from functools import lru_cache
from pathlib import Path
from typing import Iterable

import numpy as np

from pbd_grasp.parameters import load_node_params
from pbd_grasp.vocabulary import (
    BARRETT_GRASPS,
    DYNAMIC,
    FORCE_CLOSURE,
    KINEMATIC,
    MODES,
    OBJECTS,
    OUTCOMES,
    PRECISION,
    VARIANTS,
    GraspOutcome,
)

LEARN = "learn"
POSITION_ERROR = "position_error"

_OUTCOME_SQL = ", ".join(f"'{o}'" for o in OUTCOMES)
SCHEMA = f"""
CREATE TABLE IF NOT EXISTS attempts (
    id INTEGER PRIMARY KEY,
    job_key TEXT NOT NULL,            -- identity of the job that produced the row (resume)
    attempt INTEGER NOT NULL,         -- index of the attempt within its job (precision retractions)
    purpose TEXT NOT NULL,            -- 'learn' or the experiment's name
    source_id INTEGER REFERENCES attempts(id),  -- learned row re-run by an experiment trial
    object TEXT NOT NULL,
    variant TEXT NOT NULL,
    grasp TEXT NOT NULL,              -- Barrett grasp
    strategy TEXT NOT NULL,           -- power | precision
    mode TEXT NOT NULL CHECK (mode IN ('{KINEMATIC}', '{DYNAMIC}')),
    theta_rad REAL NOT NULL, phi_rad REAL NOT NULL, psi_rad REAL NOT NULL, standoff_m REAL NOT NULL,
    retraction_m REAL NOT NULL,       -- total retraction after contact (0 for power grasps)
    object_x_m REAL NOT NULL, object_y_m REAL NOT NULL, object_phi_rad REAL NOT NULL,  -- true pose
    error_x_m REAL NOT NULL, error_y_m REAL NOT NULL, error_phi_rad REAL NOT NULL,  -- believed - true
    outcome TEXT NOT NULL CHECK (outcome IN ({_OUTCOME_SQL})),
    epsilon_l1 REAL NOT NULL, volume_l1 REAL NOT NULL,
    quality REAL NOT NULL,            -- epsilon_l1 for power grasps, volume_l1 for precision grasps
    grasp_force_n REAL NOT NULL,
    final_q_rad TEXT NOT NULL,        -- JSON (4,) spread, f1, f2, f3
    contacts TEXT NOT NULL,           -- JSON {{positions_m (N,3), normals (N,3), mu (N,), bodies, normal_force_n}}
    n_contacts INTEGER NOT NULL,
    sim_time_s REAL NOT NULL, wall_time_s REAL NOT NULL,
    seed INTEGER NOT NULL,
    sim_params TEXT NOT NULL DEFAULT '',  -- JSON of the simulator settings that differ from the defaults
    law TEXT NOT NULL DEFAULT '',     -- control law of a dynamic row: '' = hybrid at its defaults, else name:hash
    code_version TEXT NOT NULL,
    message TEXT NOT NULL DEFAULT '',
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    UNIQUE (job_key, attempt)
);
CREATE INDEX IF NOT EXISTS attempts_best
    ON attempts (purpose, object, grasp, outcome, quality DESC);
CREATE INDEX IF NOT EXISTS attempts_source ON attempts (source_id, purpose);
"""

COLUMNS = ("job_key", "attempt", "purpose", "source_id", "object", "variant", "grasp", "strategy",
           "mode", "theta_rad", "phi_rad", "psi_rad", "standoff_m", "retraction_m", "object_x_m",
           "object_y_m", "object_phi_rad", "error_x_m", "error_y_m", "error_phi_rad", "outcome",
           "epsilon_l1", "volume_l1", "quality", "grasp_force_n", "final_q_rad", "contacts",
           "n_contacts", "sim_time_s", "wall_time_s", "seed", "sim_params", "law", "code_version", "message")
# Columns a row may leave out (rows made before they existed): their values then.
OPTIONAL = {"law": ""}
_INSERT = (f"INSERT OR REPLACE INTO attempts ({', '.join(COLUMNS)}) "
           f"VALUES ({', '.join('?' * len(COLUMNS))})")


def default_db_path() -> Path:
    """The database file: $PBD_GRASP_EXPERIENCE_DB, else `db_path` of config/experience.yaml, else
    $XDG_DATA_HOME/pbd_grasp/experience.sqlite (~/.local/share/... when XDG_DATA_HOME is unset)."""
    override = os.environ.get("PBD_GRASP_EXPERIENCE_DB")
    if override:
        return Path(override)
    configured = load_node_params("experience").get("db_path") or ""
    if configured:
        return Path(configured).expanduser()
    data_home = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(data_home) / "pbd_grasp" / "experience.sqlite"


LOCK_TIMEOUT_S = 10.0  # waiting for another process's lock on the database [s]
# Columns added after the first databases were made (filled with '': the defaults of their time).
ADDED_COLUMNS = ("sim_params", "law")


class DatabaseRefused(ValueError):
    """The database file is not one to use: a link, not SQLite, damaged, another program's, read-only or
    locked. The message names the file and why; the file was not modified."""


def _refusal(path: Path, exc: sqlite3.Error) -> DatabaseRefused:
    text = str(exc)
    if "locked" in text or "busy" in text:
        return DatabaseRefused(f"{path}: locked by another process for {LOCK_TIMEOUT_S:g} s ({text}); "
                               "wait for it to finish or use another --db")
    if "readonly" in text or "read-only" in text or "unable to open" in text:
        return DatabaseRefused(f"{path}: cannot be written ({text}): the file and its folder must be writable")
    return DatabaseRefused(f"{path}: not a usable SQLite database ({text}); nothing was changed")


def check_database(path: Path, write: bool = True) -> None:
    """Refuse what `connect` must not open or change, before any write: a link (dangling or not), not a
    regular file, not SQLite or damaged, another program's database (tables but no `attempts`, or an
    `attempts` table of other columns), read-only (for `write`), locked for LOCK_TIMEOUT_S. The existing
    file is opened read-only for the check (no journal-mode switch, no schema written)."""
    if os.path.islink(path):
        raise DatabaseRefused(f"{path}: a symbolic link (to {os.readlink(path)}); name the database file itself")
    if not path.exists():
        return
    if not path.is_file():
        raise DatabaseRefused(f"{path}: not a regular file")
    if write and not (os.access(path, os.W_OK) and os.access(path.parent, os.W_OK)):
        raise DatabaseRefused(f"{path}: read-only (the database and its folder must be writable); nothing was "
                              "changed")
    try:
        probe = sqlite3.connect(path.absolute().as_uri() + "?mode=ro", uri=True, timeout=LOCK_TIMEOUT_S)
        try:
            tables = {r[0] for r in probe.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            columns = {r[1] for r in probe.execute("PRAGMA table_info(attempts)")}
        finally:
            probe.close()
    except sqlite3.Error as exc:
        raise _refusal(path, exc) from None
    if tables and "attempts" not in tables:
        raise DatabaseRefused(f"{path}: another program's database (tables {sorted(tables)[:8]}, no 'attempts'); "
                              "use another --db; nothing was changed")
    missing = set(COLUMNS) - set(ADDED_COLUMNS) - columns  # ADDED_COLUMNS are added to databases made before them
    if "attempts" in tables and missing:
        raise DatabaseRefused(f"{path}: its 'attempts' table is not this project's (no {sorted(missing)[:6]}); "
                              "use another --db; nothing was changed")


def connect(db_path: str | os.PathLike, write: bool = True) -> sqlite3.Connection:
    """Open the database at `db_path`: with `write`, creating file, parent folder and schema if needed;
    else read-only (a missing file is refused). DatabaseRefused (`check_database`) for a file that is not
    this project's database or cannot be used, before anything in it is changed."""
    path = Path(db_path)
    check_database(path, write)
    try:
        if write:
            path.parent.mkdir(parents=True, exist_ok=True)
            conn = sqlite3.connect(path, timeout=LOCK_TIMEOUT_S)
        else:
            if not path.is_file():
                raise DatabaseRefused(f"{path}: no such database")
            conn = sqlite3.connect(path.absolute().as_uri() + "?mode=ro", uri=True, timeout=LOCK_TIMEOUT_S)
        conn.row_factory = sqlite3.Row
        columns = {r[1] for r in conn.execute("PRAGMA table_info(attempts)")}
        if not write:
            missing = [c for c in ADDED_COLUMNS if c not in columns]
            if missing:  # made before them: read through a view with their defaults (the file is not changed)
                extra = ", ".join(f"'' AS {c}" for c in missing)
                conn.execute(f"CREATE TEMP VIEW attempts AS SELECT *, {extra} FROM main.attempts")
            return conn
        conn.execute("BEGIN IMMEDIATE")  # the write lock within LOCK_TIMEOUT_S, or refused now (not at a job's commit)
        conn.execute("ROLLBACK")
        conn.execute("PRAGMA journal_mode=WAL")
        conn.execute("PRAGMA synchronous=NORMAL")
        conn.executescript(SCHEMA)
        columns = {r[1] for r in conn.execute("PRAGMA table_info(attempts)")}
        for column in ADDED_COLUMNS:
            if column not in columns:
                with conn:  # a database made before the column existed: its rows ran on the defaults
                    conn.execute(f"ALTER TABLE attempts ADD COLUMN {column} TEXT NOT NULL DEFAULT ''")
    except sqlite3.Error as exc:
        raise _refusal(path, exc) from None
    return conn


def sim_params_text(overrides) -> str:
    """The sim_params column of a job's settings (GraspJob.settings: (name, value) pairs of SimParams
    fields where they differ from pbd_grasp.robot.sim_settings.REFERENCE): sorted JSON, '' for none."""
    pairs = dict(overrides)
    return json.dumps({k: (list(v) if isinstance(v, tuple) else v) for k, v in sorted(pairs.items())}) \
        if pairs else ""


def outcome_row(outcome: GraspOutcome, strategy: str) -> dict:
    """The result columns of one attempt from a GraspOutcome (the job columns come from the job)."""
    if outcome.outcome not in OUTCOMES:
        raise ValueError(f"unknown outcome {outcome.outcome!r}; expected one of {OUTCOMES}")
    c = outcome.contacts
    contacts = {"positions_m": [], "normals": [], "mu": [], "bodies": [], "normal_force_n": []}
    if c is not None:
        contacts = {"positions_m": np.asarray(c.positions_m).tolist(),
                    "normals": np.asarray(c.normals).tolist(), "mu": np.asarray(c.mu).tolist(),
                    "bodies": list(c.bodies), "normal_force_n": np.asarray(c.normal_force_n).tolist()}
    eps, vol = _finite(outcome.epsilon_l1), _finite(outcome.volume_l1)
    return {"outcome": outcome.outcome, "epsilon_l1": eps, "volume_l1": vol,
            "quality": vol if strategy == PRECISION else eps,
            "grasp_force_n": _finite(outcome.grasp_force_n),
            "final_q_rad": json.dumps(np.asarray(outcome.final_q_rad, dtype=float).tolist()),
            "contacts": json.dumps(contacts), "n_contacts": len(contacts["mu"]),
            "sim_time_s": float(outcome.sim_time_s), "wall_time_s": float(outcome.wall_time_s),
            "message": outcome.message}


def _finite(value: float) -> float:
    value = float(value)
    return value if math.isfinite(value) else 0.0


def insert_rows(conn: sqlite3.Connection, rows: Iterable[dict]) -> list[int]:
    """Insert the rows of one job in one transaction (all or nothing). Returns their ids."""
    rows = list(rows)
    for row in rows:
        missing = [c for c in COLUMNS if c not in row and c not in OPTIONAL]
        if missing:
            raise ValueError(f"experience row lacks columns {missing}")
    ids = []
    with conn:
        for row in rows:
            ids.append(conn.execute(_INSERT, [row.get(c, OPTIONAL.get(c)) for c in COLUMNS]).lastrowid)
    return ids


def done_job_keys(conn: sqlite3.Connection) -> set[str]:
    """Keys of every job with rows in the database (finished jobs; a sweep skips them)."""
    return {r[0] for r in conn.execute("SELECT DISTINCT job_key FROM attempts")}


def rows_of_jobs(conn: sqlite3.Connection, job_keys: Iterable[str]) -> dict[str, list[sqlite3.Row]]:
    """The rows of each given job, by job key, in attempt order (jobs without rows are left out)."""
    _fill_keys(conn, job_keys)
    out: dict[str, list[sqlite3.Row]] = {}
    for r in conn.execute("SELECT * FROM attempts WHERE job_key IN (SELECT k FROM _keys) "
                          "ORDER BY job_key, attempt"):
        out.setdefault(r["job_key"], []).append(r)
    return out


def _fill_keys(conn: sqlite3.Connection, job_keys: Iterable[str]) -> None:
    """Put `job_keys` into the connection's temporary table _keys (for IN (SELECT k FROM _keys))."""
    conn.execute("CREATE TEMP TABLE IF NOT EXISTS _keys (k TEXT PRIMARY KEY)")
    conn.execute("DELETE FROM _keys")
    conn.executemany("INSERT OR IGNORE INTO _keys VALUES (?)", ((k,) for k in job_keys))


def outcome_counts(conn: sqlite3.Connection, job_keys: Iterable[str] | None = None,
                   **where: str) -> dict[str, int]:
    """Number of attempts per outcome (every outcome name present, zeros included).

    `where` filters on column equality (e.g. object='rice_box', purpose='learn'); `job_keys`, when
    given, restricts the count to those jobs (one sweep's jobs)."""
    bad = [k for k in where if k not in COLUMNS]
    if bad:
        raise ValueError(f"unknown column(s) {bad} to filter outcomes on")
    sql = "SELECT outcome, COUNT(*) FROM attempts"
    clauses = [f"{k} = ?" for k in where]
    params: list = list(where.values())
    if job_keys is not None:
        _fill_keys(conn, job_keys)
        clauses.append("job_key IN (SELECT k FROM _keys)")
    if clauses:
        sql += " WHERE " + " AND ".join(clauses)
    counts = dict.fromkeys(OUTCOMES, 0)
    counts.update({o: n for o, n in conn.execute(sql + " GROUP BY outcome", params)})
    return counts


def best_approach(db_path: str | os.PathLike, object_name: str, barrett_grasp: str,
                  variant: str | None = None, mode: str | None = None,
                  robust: bool = False, sim_params: str | None = None, law: str | None = "") -> dict | None:
    """The approach of the best learned force-closure grasp of `object_name` with `barrett_grasp`.

    Ranking by quality (epsilon_l1 for power, volume_l1 for precision grasps); with robust=True by
    quality x robustness among the rows that have position-error trials (robustness = the
    force-closure rate of that row's trials in its own mode and simulator settings), falling back to
    quality when no row has trials yet. `variant` and `mode` restrict the learned rows (None = any);
    `sim_params` selects the simulator settings they were learned with (their sim_params column; None =
    the simulator's defaults in each row's mode, `default_sim_params`); `law` the control law they were
    learned with (their law column: '' = the default law at its defaults; None = any, laws mixed). Returns
    None when no such grasp was learned (or the file does not exist), else a dict with theta, phi,
    psi [rad], standoff, retraction [m], quality, quality_measure, robustness (None without trials),
    trials (their count), score, ranking ('quality' or 'quality_x_robustness'), variant, mode,
    outcome, sim_params, law and source_id (the row id).
    """
    found = ranked_approaches(db_path, object_name, barrett_grasp, variant, mode, 1, robust, sim_params, law)
    return found[0] if found else None


def default_sim_params(mode: str) -> str:
    """The sim_params of a job in `mode` with the simulator's default settings."""
    from pbd_grasp.robot import sim_settings

    return sim_params_text(sim_settings.overrides((), mode))


def ranked_approaches(db_path: str | os.PathLike, object_name: str, barrett_grasp: str,
                      variant: str | None = None, mode: str | None = None, count: int = 1,
                      robust: bool = False, sim_params: str | None = None, law: str | None = "") -> list[dict]:
    """The `count` best learned force-closure approaches, best first, ranked as `best_approach`
    ranks them (each a dict like its result), each approach once (its best row); with robust=True only
    rows with trials are ranked by quality x robustness, and the list is by quality when no row has
    trials yet. [] when none."""
    if object_name not in OBJECTS:
        raise ValueError(f"unknown object {object_name!r}; expected one of {OBJECTS}")
    if barrett_grasp not in BARRETT_GRASPS:
        raise ValueError(f"unknown Barrett grasp {barrett_grasp!r}; expected one of {BARRETT_GRASPS}")
    if variant is not None and variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {VARIANTS} or None")
    if mode is not None and mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; expected one of {MODES} or None")
    if isinstance(count, bool) or int(count) != count or count < 1:
        raise ValueError(f"count must be a whole number >= 1, got {count!r}")
    if not Path(db_path).is_file():
        return []
    conn = connect(db_path, write=False)  # a reader never changes the file (no journal-mode switch)
    try:
        where = "a.purpose = ? AND a.object = ? AND a.grasp = ? AND a.outcome = ?"
        params: list = [LEARN, object_name, barrett_grasp, FORCE_CLOSURE]
        if sim_params is None:
            where += f" AND a.sim_params = CASE a.mode WHEN '{DYNAMIC}' THEN ? ELSE ? END"
            params += [default_sim_params(DYNAMIC), default_sim_params(KINEMATIC)]
        else:
            where += " AND a.sim_params = ?"
            params.append(sim_params)
        for col, val in (("variant", variant), ("mode", mode), ("law", law)):
            if val is not None:
                where += f" AND a.{col} = ?"
                params.append(val)
        trials = (f"FROM attempts t WHERE t.source_id = a.id AND t.purpose = '{POSITION_ERROR}' "
                  "AND t.mode = a.mode AND t.sim_params = a.sim_params AND t.law = a.law")
        robustness = f"(SELECT AVG(t.outcome = '{FORCE_CLOSURE}') {trials})"
        sql = (f"SELECT a.*, {robustness} AS robustness, (SELECT COUNT(*) {trials}) AS trials "
               f"FROM attempts a WHERE {where}")
        rows, ranking = [], "quality"
        if robust:
            rows = _distinct(conn.execute(sql + f" AND {robustness} IS NOT NULL "
                                          "ORDER BY a.quality * robustness DESC, a.id", params), count)
            ranking = "quality_x_robustness" if rows else "quality"
        if not rows:
            rows = _distinct(conn.execute(sql + " ORDER BY a.quality DESC, a.id", params), count)
    finally:
        conn.close()
    return [_approach_of(row, ranking) for row in rows]


def _distinct(rows: Iterable[sqlite3.Row], count: int) -> list[sqlite3.Row]:
    """The first `count` rows with distinct approaches (theta, phi, psi, standoff, retraction): a
    database may hold the same approach learned twice (e.g. by two code versions)."""
    seen, out = set(), []
    for row in rows:
        key = (row["theta_rad"], row["phi_rad"], row["psi_rad"], row["standoff_m"], row["retraction_m"])
        if key not in seen:
            seen.add(key)
            out.append(row)
            if len(out) == count:
                break
    return out


def _approach_of(row: sqlite3.Row, ranking: str) -> dict:
    """The dict `best_approach` returns for one learned row (with its robustness and trial count)."""
    rob = row["robustness"]
    return {"theta": row["theta_rad"], "phi": row["phi_rad"], "psi": row["psi_rad"],
            "standoff": row["standoff_m"], "retraction": row["retraction_m"],
            "quality": row["quality"],
            "quality_measure": "volume_l1" if row["strategy"] == PRECISION else "epsilon_l1",
            "robustness": rob, "trials": row["trials"],
            "score": row["quality"] * (rob if ranking != "quality" else 1.0),
            "ranking": ranking, "variant": row["variant"], "mode": row["mode"],
            "outcome": row["outcome"], "sim_params": row["sim_params"], "law": row["law"],
            "source_id": row["id"]}


@lru_cache(maxsize=1)
def code_version() -> str:
    """`git describe --always --dirty` of the source tree, else the installed package version."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=here,
                             capture_output=True, text=True, timeout=5)
        if out.returncode == 0 and out.stdout.strip():
            return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("pbd_grasp")
    except PackageNotFoundError:
        return "unknown"
