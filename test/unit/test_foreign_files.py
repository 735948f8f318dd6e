"""Databases that are not the project's to use (damaged, another program's, read-only, locked, links) are
refused with one line naming the file and why, within a bounded time, and are never modified."""
import contextlib
import hashlib
import io
import os
import sqlite3
import time

import pytest

import pbd_grasp.cli
from pbd_grasp.planning import experience


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cli(*args):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        try:
            code = pbd_grasp.cli.main(list(args))
        except SystemExit as exc:  # argparse's refusal of an argument
            code = exc.code
    return code, out.getvalue()


@pytest.fixture
def foreign(tmp_path):
    """Another program's SQLite database in rollback-journal mode."""
    path = tmp_path / "foreign.sqlite"
    with contextlib.closing(sqlite3.connect(path)) as conn, conn:
        conn.execute("CREATE TABLE notes (id INTEGER PRIMARY KEY, text TEXT)")
        conn.execute("INSERT INTO notes (text) VALUES ('keep me')")
    return path


def assert_untouched(path, before):
    assert digest(path) == before, "the file was modified"
    assert not path.with_name(path.name + "-wal").exists(), "a WAL journal was made beside it"


def test_another_programs_database_is_refused_and_not_switched_to_wal(foreign):
    before = digest(foreign)
    with pytest.raises(experience.DatabaseRefused, match="another program's database.*notes"):
        experience.connect(foreign)
    assert_untouched(foreign, before)
    with contextlib.closing(sqlite3.connect(foreign)) as conn:
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    code, out = cli("best-grasps", "--bag", str(foreign.parent / "bag"), "--db", str(foreign))
    assert code == 2 and len(out.strip().splitlines()) == 1 and "another program's" in out and "Traceback" not in out
    assert_untouched(foreign, before)


def test_an_attempts_table_of_other_columns_is_refused(tmp_path):
    path = tmp_path / "other.sqlite"
    with contextlib.closing(sqlite3.connect(path)) as conn, conn:
        conn.execute("CREATE TABLE attempts (id INTEGER PRIMARY KEY, score REAL)")
    before = digest(path)
    with pytest.raises(experience.DatabaseRefused, match="'attempts' table is not this project's"):
        experience.connect(path)
    assert_untouched(path, before)


@pytest.mark.parametrize("damage", ["garbage after the header", "truncated"])
def test_a_damaged_database_is_refused_naming_it(tmp_path, damage):
    path = tmp_path / "exp.sqlite"
    experience.connect(path).close()
    data = path.read_bytes()
    path.write_bytes(data[:16] + os.urandom(len(data) - 16) if damage.startswith("garbage") else data[:100])
    before = digest(path)
    with pytest.raises(experience.DatabaseRefused, match=f"{path}: not a usable SQLite database"):
        experience.connect(path)
    assert digest(path) == before


def test_a_locked_database_is_refused_within_the_lock_timeout(tmp_path, monkeypatch):
    path = tmp_path / "exp.sqlite"
    experience.connect(path).close()
    monkeypatch.setattr(experience, "LOCK_TIMEOUT_S", 0.5)
    holder = sqlite3.connect(path, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        t = time.monotonic()
        with pytest.raises(experience.DatabaseRefused, match="locked by another process for 0.5 s"):
            experience.connect(path)
        assert time.monotonic() - t < 3.0
    finally:
        holder.execute("ROLLBACK")
        holder.close()


def test_a_read_only_database_is_refused_for_writing_and_read_as_it_is(tmp_path):
    path = tmp_path / "exp.sqlite"
    experience.connect(path).close()
    path.chmod(0o444)
    before = digest(path)
    try:
        if os.access(path, os.W_OK):
            pytest.skip("running as root: every file is writable")
        with pytest.raises(experience.DatabaseRefused, match="read-only"):
            experience.connect(path)
        experience.connect(path, write=False).close()
        assert digest(path) == before
        code, out = cli("learn", "--object", "rice_box", "--grasp", "wrap", "--db", str(path))
        assert code == 2 and "not writable" in out
    finally:
        path.chmod(0o644)


@pytest.mark.parametrize("dangling", [True, False])
def test_a_database_path_that_is_a_link_is_refused(tmp_path, dangling):
    target = tmp_path / "target.sqlite"
    if not dangling:
        experience.connect(target).close()
    link = tmp_path / "exp.sqlite"
    link.symlink_to(target)
    with pytest.raises(experience.DatabaseRefused, match="a symbolic link"):
        experience.connect(link)
    assert target.exists() != dangling, "nothing was created at the link's target"
    code, out = cli("learn", "--object", "rice_box", "--grasp", "wrap", "--db", str(link))
    assert code == 2 and "symbolic link" in out


def test_every_shipped_node_config_passes_the_params_file_check():
    """The launcher hands config/<node>.yaml to every node: the check must accept each as shipped."""
    from pbd_grasp.infra.resources import config_path
    from pbd_grasp.parameters import check_params_file, schema_of

    for node in ("foxglove_bridge", "glove", "grasp_classifier", "grasp_mapper", "hand_sim", "hybrid_controller",
                 "object_recognizer", "player", "recorder"):
        check_params_file(config_path(node), node, schema_of(node))
