"""Sweeps on Dask distributed (pbd_grasp.learning.cluster): a real LocalCluster and real `dask scheduler` /
`dask worker` processes give exactly the rows of the process pool; a worker SIGKILLed mid-sweep, Ctrl-C
and a scheduler SIGKILLed mid-sweep lose and duplicate nothing, and a re-run completes the sweep."""
import json
import os
import pickle
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pbd_grasp.infra.resources import config_path
from pbd_grasp.learning import cluster, sweep
from pbd_grasp.parameters import load_node_params
from pbd_grasp.planning import approaches, experience

SETTINGS = load_node_params("experience")
LEARN = ("learn", "--object", "rice_box", "--grasp", "two_finger_thumb", "--variant", "detailed",
         "--grid", "5", "9", "5")  # 225 kinematic precision approaches, 6 retractions each


def jobs_for(mode, grid=(3, 3, 3)):
    grid = approaches.spherical_grid(*grid, theta_range_rad=tuple(SETTINGS["theta_range_rad"]))
    return sweep.learn_jobs("rice_box", "two_finger_thumb", mode, "detailed", grid, SETTINGS)


def table(db):
    """Every stored column but the row id and the run's own timing, sorted: equal for equal results."""
    with sqlite3.connect(db) as conn:
        names = [r[1] for r in conn.execute("PRAGMA table_info(attempts)")]
        keep = [n for n in names if n not in ("id", "wall_time_s", "created_at")]
        return sorted(conn.execute(f"SELECT {', '.join(keep)} FROM attempts"))


def stored_once(db, rows_per_job):
    """Each job whole (all its attempts) and every row inserted once: a job committed twice would have
    replaced its rows (INSERT OR REPLACE) with new ids above the row count."""
    with sqlite3.connect(db) as conn:
        per_job = {n for _, n in conn.execute("SELECT job_key, COUNT(*) FROM attempts GROUP BY job_key")}
        count, top = conn.execute("SELECT COUNT(*), MAX(id) FROM attempts").fetchone()
    return per_job == {rows_per_job} and top == count


def done_jobs(db):
    return len(experience.done_job_keys(experience.connect(db))) if db.exists() else 0


def wait_for(condition, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"{what}: not within {timeout_s} s"
        time.sleep(0.05)


@pytest.fixture(scope="module")
def local2():
    """A LocalCluster of two worker processes, checked and connected (pbd_grasp.learning.cluster.connect)."""
    with cluster.connect("local:2") as connection:
        yield connection


@pytest.fixture(scope="module")
def pool_reference(tmp_path_factory):
    """The 5 x 9 x 5 kinematic learning sweep on the process pool (two spawn workers)."""
    db = tmp_path_factory.mktemp("pool") / "exp.sqlite"
    sweep.run_sweep(jobs_for("kinematic", (5, 9, 5)), db, workers=2, progress=False)
    return db


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_a_local_cluster_of_two_workers_gives_exactly_the_rows_of_the_process_pool(local2, mode, tmp_path):
    jobs = jobs_for(mode)  # 27 approaches
    built_before = local2.client.run(lambda: sweep._simulator.cache_info().misses)
    pool = sweep.run_sweep(jobs, tmp_path / "pool.sqlite", workers=2, progress=False)
    assert local2.slots() == 2 and len(local2.threads()) == 2
    # One job per task, and four per task: the grouping changes nothing either.
    for batch in (1, 4):
        dask = sweep.run_sweep(jobs, tmp_path / f"dask{batch}.sqlite", executor=local2.executor,
                               workers=local2.slots(), batch=batch, progress=False)
        assert (dask.ran, dask.counts) == (27, pool.counts)
        assert table(tmp_path / f"dask{batch}.sqlite") == table(tmp_path / "pool.sqlite")
    rows = table(tmp_path / "pool.sqlite")
    assert len(rows) == (27 * 6 if mode == "kinematic" else 27)
    assert pool.counts["force_closure"] > 0 and pool.counts["discarded_table"] > 0
    # A task is its jobs' parameters (about 2 kB for the largest one), never a simulator: that is built
    # once per worker process (per simulator setting: kinematic and dynamic jobs differ) and reused by
    # every later job there.
    assert len(pickle.dumps((local2.expected, tuple(jobs[:cluster.MAX_BATCH])))) < 4096
    built = local2.client.run(lambda: sweep._simulator.cache_info().misses)
    assert {worker: n - built_before.get(worker, 0) for worker, n in built.items()} == dict.fromkeys(built, 1)


def test_a_worker_killed_mid_sweep_loses_and_duplicates_nothing(local2, pool_reference, tmp_path):
    db = tmp_path / "exp.sqlite"
    before = local2.client.run(os.getpid)
    victim = sorted(before.values())[0]
    killed = {}

    def kill_one_worker():
        wait_for(lambda: done_jobs(db) >= 30, 120, "30 jobs committed")
        killed["done"] = done_jobs(db)
        os.kill(victim, signal.SIGKILL)

    killer = threading.Thread(target=kill_one_worker, daemon=True)
    killer.start()
    report = sweep.run_sweep(jobs_for("kinematic", (5, 9, 5)), db, executor=local2.executor,
                             workers=local2.slots(), batch=cluster.batch_size(225, local2.slots()), progress=False)
    killer.join(1.0)
    assert 30 <= killed["done"] < 225  # killed mid-sweep
    assert report.ran == 225
    assert stored_once(db, 6)
    assert table(db) == table(pool_reference)
    # The nanny started a new worker process in place of the killed one.
    wait_for(lambda: len(local2.client.run(os.getpid)) == 2, 60, "two workers again")
    after = set(local2.client.run(os.getpid).values())
    assert victim not in after and len(after & set(before.values())) == 1


def cli(*args):
    return [sys.executable, "-c", "import sys; from pbd_grasp.cli import main; sys.exit(main())", *args]


def test_ctrl_c_on_a_local_cluster_sweep_keeps_every_finished_job_and_a_rerun_resumes(pool_reference, tmp_path):
    db = tmp_path / "exp.sqlite"
    args = (*LEARN, "--scheduler", "local:2", "--db", str(db))
    # Its own process group, which gets the SIGINT as a terminal's Ctrl-C does (LocalCluster workers too).
    proc = subprocess.Popen(cli(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        wait_for(lambda: done_jobs(db) >= 20, 120, "20 jobs committed")
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "job/s" in err and "interrupted (SIGINT)" in err
    kept = done_jobs(db)
    assert 20 <= kept < 225 and stored_once(db, 6)
    resumed = subprocess.run(cli(*args, "--json", "--no-progress"), capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout)
    assert (summary["skipped"], summary["ran"]) == (kept, 225 - kept)
    assert summary["ran_on"].startswith("dask scheduler tcp://127.0.0.1:")
    assert stored_once(db, 6) and table(db) == table(pool_reference)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class DaskProcesses:
    """`dask scheduler` and `dask worker` as the README starts them (inside the project's environment)."""

    def __init__(self, folder):
        self.folder, self.procs = folder, []
        self.env = dict(os.environ, DASK_CONFIG=str(config_path(cluster.DASK_CONFIG_FILE).parent))

    def start(self, name, *command):
        with open(self.folder / f"{name}.log", "wb") as log:
            proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=self.env,
                                    start_new_session=True)
        self.procs.append(proc)
        return proc

    def cluster(self, name):
        """A scheduler on a free port of 127.0.0.1 and two single-threaded workers, registered with it."""
        address = f"tcp://127.0.0.1:{free_port()}"
        scheduler = self.start(f"{name}_scheduler", "dask", "scheduler", "--host", "127.0.0.1", "--port",
                               address.rsplit(":", 1)[1], "--no-dashboard")
        self.start(f"{name}_worker", "dask", "worker", address, "--nworkers", "2", "--nthreads", "1",
                   "--no-dashboard", "--death-timeout", "30s")
        log = self.folder / f"{name}_scheduler.log"
        wait_for(lambda: log.read_text().count("Register worker") == 2, 120, "two workers registered")
        return address, scheduler

    def stop(self):
        """SIGTERM to each process group (a worker's nannies close and its semaphores are unlinked:
        SIGKILL left 12 /dev/shm/sem.mp-* files per cluster), SIGKILL for any still there after 30 s."""
        running = [proc for proc in self.procs if proc.poll() is None]
        for proc in running:
            os.killpg(proc.pid, signal.SIGTERM)
        for proc in running:
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10)


def test_a_lost_scheduler_stops_the_sweep_naming_it_and_a_new_scheduler_completes_the_sweep(pool_reference,
                                                                                          tmp_path):
    db = tmp_path / "exp.sqlite"
    dask = DaskProcesses(tmp_path)
    try:
        address, scheduler = dask.cluster("first")
        proc = subprocess.Popen(cli(*LEARN, "--scheduler", address, "--db", str(db), "--no-progress"),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wait_for(lambda: done_jobs(db) >= 20 or proc.poll() is not None, 180, "20 jobs committed")
        scheduler.kill()
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 1, out + err
        last = err.strip().splitlines()[-1]
        assert last.startswith(f"pbd-grasp learn: lost the dask scheduler at {address}") and "resume" in last
        assert "Traceback" not in err
        kept = done_jobs(db)
        assert 20 <= kept < 225 and stored_once(db, 6)

        address, _ = dask.cluster("second")
        resumed = subprocess.run(cli(*LEARN, "--scheduler", address, "--db", str(db), "--json", "--no-progress"),
                                 capture_output=True, text=True, timeout=300)
        assert resumed.returncode == 0, resumed.stderr
        summary = json.loads(resumed.stdout)
        assert (summary["skipped"], summary["ran"]) == (kept, 225 - kept)
        assert summary["ran_on"] == f"dask scheduler {address}: 2 worker(s), 2 thread(s)"
        assert stored_once(db, 6) and table(db) == table(pool_reference)
    finally:
        dask.stop()


def test_workers_that_would_store_other_rows_are_refused_before_any_job_runs(tmp_path):
    """A worker with two threads (they would share one simulator), and a worker that imports another copy of
    the project (not this checkout: another code version): the sweep stops before its first job, naming why."""
    copy = tmp_path / "copy"
    shutil.copytree(Path(cluster.__file__).parents[1], copy / "pbd_grasp", ignore=shutil.ignore_patterns("__pycache__"))
    for name, worker_args, env, message in (
            ("threads", ("--nthreads", "2"), {}, "more than one thread"),
            ("copy", ("--nthreads", "1"), {"PYTHONPATH": f"{copy}:{os.environ['PYTHONPATH']}"}, "run other code")):
        dask = DaskProcesses(tmp_path)
        try:
            address = f"tcp://127.0.0.1:{free_port()}"
            dask.start(f"{name}_scheduler", "dask", "scheduler", "--host", "127.0.0.1", "--port",
                       address.rsplit(":", 1)[1], "--no-dashboard")
            dask.env.update(env)
            dask.start(f"{name}_worker", "dask", "worker", address, *worker_args, "--no-dashboard")
            db = tmp_path / f"{name}.sqlite"
            done = subprocess.run(cli(*LEARN, "--scheduler", address, "--db", str(db), "--no-progress"),
                                  capture_output=True, text=True, timeout=180)
            assert done.returncode == 1, done.stderr
            assert done.stderr.strip().splitlines()[-1].startswith("pbd-grasp learn: dask worker")
            assert message in done.stderr and "Traceback" not in done.stderr
            assert done_jobs(db) == 0
        finally:
            dask.stop()


def test_a_task_that_kills_every_worker_it_runs_on_is_a_clear_error(local2):
    """distributed gives up on a task after its workers died `allowed-failures` + 1 times (KilledWorker);
    the executor says so as a ClusterError (the command's one-line error), and the nannies restart the
    workers."""
    task = local2.executor.submit(os._exit, 1)  # exits the worker process that runs it
    with pytest.raises(cluster.ClusterError, match="a task killed every dask worker process that ran it"):
        task.result(timeout=240)
    wait_for(lambda: len(local2.client.run(os.getpid)) == 2, 120, "two workers again")


def test_a_port_that_is_not_a_dask_scheduler_fails_within_the_timeout_naming_it(tmp_path):
    """A port that accepts TCP and never answers (not Dask, or tcp:// to a TLS scheduler): distributed's
    handshake has no timeout of its own, and `learn` hung for >= 590 s."""
    listener = socket.create_server(("127.0.0.1", 0))
    accepted = []
    threading.Thread(target=lambda: accepted.extend(listener.accept() for _ in range(4)), daemon=True).start()
    address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    try:
        t = time.monotonic()
        done = subprocess.run(cli(*LEARN, "--scheduler", address, "--db", str(tmp_path / "exp.sqlite"),
                                  "--no-progress"), capture_output=True, text=True, timeout=120)
        took_s = time.monotonic() - t
    finally:
        listener.close()
    assert done.returncode == 1, done.stderr
    assert done.stderr.strip().splitlines()[-1].startswith(f"pbd-grasp learn: no dask scheduler answers at {address}")
    assert accepted and took_s < cluster.CONNECT_TIMEOUT_S + 15 and "Traceback" not in done.stderr
    assert not (tmp_path / "exp.sqlite").exists() or done_jobs(tmp_path / "exp.sqlite") == 0


def tls_files(folder):
    """A CA and one certificate for scheduler, workers and client, made by the commands of docs/exposure.md."""
    run = lambda *args: subprocess.run(["openssl", *args], cwd=folder, check=True, capture_output=True)  # noqa: E731
    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2", "-subj", "/CN=pbd_grasp cluster CA",
        "-keyout", "ca.key", "-out", "ca.pem")
    run("req", "-newkey", "rsa:2048", "-nodes", "-subj", "/CN=pbd_grasp", "-keyout", "cluster.key", "-out",
        "cluster.csr")
    (folder / "ext.cnf").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n"
                                    "extendedKeyUsage=serverAuth,clientAuth\n")
    run("x509", "-req", "-in", "cluster.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-days", "2",
        "-extfile", "ext.cnf", "-out", "cluster.pem")
    tls = ["--tls-ca-file", str(folder / "ca.pem"), "--tls-cert", str(folder / "cluster.pem"),
           "--tls-key", str(folder / "cluster.key")]
    env = {"DASK_DISTRIBUTED__COMM__REQUIRE_ENCRYPTION": "True",
           "DASK_DISTRIBUTED__COMM__TLS__CA_FILE": str(folder / "ca.pem"),
           "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT": str(folder / "cluster.pem"),
           "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY": str(folder / "cluster.key")}
    return tls, env


def test_the_tls_recipe_runs_the_sweep_and_refuses_clients_without_the_certificate(pool_reference, tmp_path):
    """docs/exposure.md: scheduler, workers and dashboard on a named address, mutual TLS, encryption required."""
    tls, env = tls_files(tmp_path)
    dask = DaskProcesses(tmp_path)
    dask.env.update(env)
    port, dashboard = free_port(), free_port()
    address = f"tls://127.0.0.1:{port}"
    try:
        dask.start("scheduler", "dask", "scheduler", "--protocol", "tls", "--host", "127.0.0.1", "--port",
                   str(port), "--dashboard-address", f"127.0.0.1:{dashboard}", *tls)
        dask.start("worker", "dask", "worker", address, "--nworkers", "2", "--nthreads", "1", "--host",
                   "127.0.0.1", "--no-dashboard", "--death-timeout", "30s", *tls)
        log = tmp_path / "scheduler.log"
        wait_for(lambda: log.read_text().count("Register worker") == 2, 120, "two workers registered")
        listening = subprocess.run(["ss", "-Hltn"], capture_output=True, text=True).stdout
        assert f"127.0.0.1:{port} " in listening and f"127.0.0.1:{dashboard} " in listening
        assert f"0.0.0.0:{port} " not in listening and f"*:{port} " not in listening

        db = tmp_path / "exp.sqlite"
        done = subprocess.run(cli(*LEARN, "--scheduler", address, "--db", str(db), "--json", "--no-progress"),
                              capture_output=True, text=True, timeout=600, env=dict(os.environ, **env))
        assert done.returncode == 0, done.stderr
        assert table(db) == table(pool_reference)

        plain = {k: v for k, v in os.environ.items() if not k.startswith("DASK_DISTRIBUTED__COMM")}
        for scheme, why in (("tls", "TLS"), ("tcp", "")):  # no certificate; plain TCP to the TLS port
            t = time.monotonic()
            refused = subprocess.run(cli(*LEARN, "--scheduler", f"{scheme}://127.0.0.1:{port}", "--db",
                                         str(tmp_path / f"{scheme}.sqlite"), "--no-progress"),
                                     capture_output=True, text=True, timeout=120, env=plain)
            assert refused.returncode == 1 and time.monotonic() - t < cluster.CONNECT_TIMEOUT_S + 15
            last = refused.stderr.strip().splitlines()[-1]
            assert f"127.0.0.1:{port}" in last and why in last and "Traceback" not in refused.stderr
    finally:
        dask.stop()
