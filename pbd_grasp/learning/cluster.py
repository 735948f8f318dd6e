"""Sweeps on a Dask cluster: `connect(scheduler)`, used by `pbd_grasp.learning.sweep.run_sweep(..., scheduler=...)`.

'local:N' starts a LocalCluster of N single-threaded worker processes on this machine; 'tcp://HOST:PORT'
connects to a running `dask scheduler` whose workers were started with `dask worker tcp://HOST:PORT
--nthreads 1` inside the project's env.sh on hosts with the same checkout (README: "More than one
machine"). The client stays the only writer of the experience database: a task is a few GraspJobs (their
parameters, well under 1 kB each), runs the sweep's `run_jobs` on a worker, which builds its MuJoCo
model once per process (`pbd_grasp.learning.sweep._simulator`), and returns the rows.

Checked on connecting, before any job runs: a worker within WORKERS_TIMEOUT_S, every worker
single-threaded (the cached simulator belongs to its process and is not thread-safe), every worker able to
import this project and on the client's code (`fingerprint`), since a worker on other code would store
other rows. Faults: the scheduler reruns a killed worker's tasks elsewhere (its results never reached the
client, so nothing is lost or stored twice); a scheduler that is gone, or silent for SCHEDULER_TIMEOUT_S,
ends the sweep with `SchedulerLost` naming its address (`DaskExecutor`).

Plain Python: dask and distributed are imported inside the functions that use them.
"""
from __future__ import annotations

import concurrent.futures as cf
import logging
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from functools import lru_cache

from pbd_grasp.infra.argtypes import LOCAL_SCHEDULER

DASK_CONFIG_FILE = "dask/pbd_grasp.yaml"  # under config/; env.sh exports DASK_CONFIG=config/dask
CONNECT_TIMEOUT_S = 30.0  # reaching a tcp:// scheduler [s]
WORKERS_TIMEOUT_S = 60.0  # the first worker joining the scheduler [s]
SCHEDULER_TIMEOUT_S = 30.0  # a scheduler that answers no probe this long is lost [s]
PROBE_S = 5.0  # probe period of the scheduler while tasks are pending [s]
CLOSE_TIMEOUT_S = 10.0  # closing the client and a LocalCluster [s]
REFRESH_S = 2.0  # the workers' thread count is asked again after this long [s]
# Jobs per task: a task costs a few ms on the scheduler, client and worker (vs 0.3 ms in a process pool),
# so small jobs are grouped; every worker still gets >= TASKS_PER_SLOT tasks (load balance, progress, little
# work redone after a killed worker or cancelled by Ctrl-C), and a task holds <= MAX_BATCH jobs.
TASKS_PER_SLOT = 8
MAX_BATCH = 8


class ClusterError(RuntimeError):
    """The Dask cluster cannot run the sweep (no scheduler or workers, workers on other code)."""


class SchedulerLost(ClusterError):
    """The scheduler went away or stopped answering during a sweep."""


def dask_setup(worker=None) -> None:
    """Worker preload (`LocalCluster(preload=['pbd_grasp.learning.cluster'])`): ignore SIGINT, which Ctrl-C sends to
    the whole foreground process group; the client handles it (it cancels and keeps what finished), and the
    LocalCluster's worker processes would otherwise die of it (their nanny does not restart them)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def fingerprint() -> dict[str, str]:
    """What must be equal on the client and every worker for equal rows: the project's code version
    (`git describe --dirty` of the checkout) and the versions of Python, MuJoCo and numpy."""
    import platform
    from importlib.metadata import version

    from pbd_grasp.planning.experience import code_version

    return {"pbd_grasp": code_version(), "python": platform.python_version(),
            "mujoco": version("mujoco"), "numpy": version("numpy")}


def project_config() -> dict[str, object]:
    """The Dask settings of the sweeps, config/dask/pbd_grasp.yaml (the file says why), as dotted keys
    for `dask.config.set` ({'distributed.worker.profile.enabled': False, ...})."""
    import yaml

    from pbd_grasp.infra.resources import config_path

    with open(config_path(DASK_CONFIG_FILE), encoding="utf-8") as stream:
        tree = yaml.safe_load(stream)
    dotted: dict[str, object] = {}

    def walk(node: dict, prefix: str) -> None:
        for key, value in node.items():
            if isinstance(value, dict):
                walk(value, f"{prefix}{key}.")
            else:
                dotted[prefix + key] = value

    walk(tree, "")
    return dotted


def batch_size(n_jobs: int, slots: int) -> int:
    """Jobs per task for `n_jobs` jobs on `slots` worker threads (see TASKS_PER_SLOT, MAX_BATCH)."""
    return max(1, min(MAX_BATCH, n_jobs // (TASKS_PER_SLOT * max(slots, 1))))


class _Task(cf.Future):
    """A future whose cancel() also wakes `cf.wait` and `cf.as_completed` at once, without waiting for a
    scheduler (which may be gone) to confirm."""

    def cancel(self) -> bool:
        if not super().cancel():
            return False
        self.set_running_or_notify_cancel()
        return True


class DaskExecutor(cf.Executor):
    """A `concurrent.futures` executor on a `distributed.Client` (`client.get_executor()` underneath) that
    fails every pending future with SchedulerLost naming the scheduler's address when the scheduler goes
    away (dask's executor cancels the futures without a reason) or answers no probe (every probe_s [s] while
    futures are pending) within timeout_s [s] (dask's executor would wait forever). Cancelling a future
    cancels its dask task, also a running one (its result is dropped)."""

    def __init__(self, client, timeout_s: float | None = None, probe_s: float | None = None) -> None:
        self.client = client
        self.address = client.scheduler.address
        self.timeout_s = SCHEDULER_TIMEOUT_S if timeout_s is None else timeout_s
        self.probe_s = PROBE_S if probe_s is None else probe_s
        self._inner = client.get_executor(pure=False)
        self._pending: set[_Task] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._watchdog = threading.Thread(target=self._watch, name="dask-scheduler-probe", daemon=True)
        self._watchdog.start()

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        inner = self._inner.submit(fn, *args, **kwargs)
        task = _Task()
        with self._lock:
            self._pending.add(task)
        task.add_done_callback(lambda t: t.cancelled() and inner.cancel())
        inner.add_done_callback(lambda f: self._relay(f, task))
        return task

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop probing; with cancel_futures, cancel what is pending (the client is the caller's to close)."""
        self._stop.set()
        if cancel_futures:
            with self._lock:
                pending = list(self._pending)
            for task in pending:
                task.cancel()

    def _relay(self, inner: cf.Future, task: _Task) -> None:
        if inner.cancelled():  # not by us (then `task` is cancelled already): the scheduler is gone
            self._settle(task, exc=SchedulerLost(
                f"lost the dask scheduler at {self.address} (it cancelled the pending tasks: the connection "
                f"closed); every finished job is stored: start a scheduler and workers and run the same "
                f"command again to resume"))
        elif inner.exception() is not None:
            from distributed import KilledWorker

            exc = inner.exception()
            if isinstance(exc, KilledWorker):  # the task ended every worker process it ran on
                exc = ClusterError(f"a task killed every dask worker process that ran it ({exc}); every finished "
                                   f"job is stored")
            self._settle(task, exc=exc)
        else:
            self._settle(task, result=inner.result())

    def _settle(self, task: _Task, result=None, exc: BaseException | None = None) -> None:
        with self._lock:
            if task not in self._pending:
                return
            self._pending.discard(task)
        try:
            if exc is None:
                task.set_result(result)
            else:
                task.set_exception(exc)
        except cf.InvalidStateError:  # cancelled meanwhile
            pass

    def _watch(self) -> None:
        while not self._stop.wait(self.probe_s):
            with self._lock:
                if not self._pending:
                    continue
            try:
                self.client.sync(self.client.scheduler.identity, callback_timeout=self.timeout_s)
            except Exception as exc:  # noqa: BLE001 - any failure of the probe: the scheduler is not there
                lost = SchedulerLost(
                    f"the dask scheduler at {self.address} did not answer within {self.timeout_s:g} s "
                    f"({type(exc).__name__}: {exc}); every finished job is stored: start a scheduler and "
                    f"workers and run the same command again to resume")
                with self._lock:
                    pending = list(self._pending)
                for task in pending:
                    self._settle(task, exc=lost)


def run_checked(expected: dict[str, str], run_jobs: Callable[[tuple], list[list[dict]]], jobs) -> list[list[dict]]:
    """A sweep's task on a Dask worker: `run_jobs(jobs)` (the sweep's `run_jobs`, passed by reference), after
    checking that this worker runs the client's code (`expected`, its `fingerprint`) in one thread;
    ClusterError otherwise. So a worker that joins the cluster after the sweep started cannot store other
    rows either."""
    from distributed import get_worker

    worker = get_worker()
    if worker.state.nthreads != 1:
        raise ClusterError(f"dask worker {worker.address} runs {worker.state.nthreads} threads; the simulator is "
                           f"one per process: start workers with --nthreads 1")
    mine = _fingerprint()
    if mine != expected:
        raise ClusterError(f"dask worker {worker.address} runs other code ({_show(mine)}) than the client "
                           f"({_show(expected)}): check out the same commit there and run `make setup`")
    return run_jobs(jobs)


_fingerprint = lru_cache(maxsize=1)(fingerprint)  # per worker process


class Connection:
    """A client on a checked cluster: `submit` a sweep's task, `slots()` tasks it runs at once (refreshed at
    most every REFRESH_S [s]: workers may join or leave during a sweep)."""

    def __init__(self, client, executor: DaskExecutor, address: str, threads: dict[str, int]) -> None:
        self.client, self.executor, self.address = client, executor, address
        self._threads, self._when = threads, time.monotonic()
        self.expected = fingerprint()

    def threads(self) -> dict[str, int]:
        """{worker address: threads}."""
        if time.monotonic() - self._when > REFRESH_S:
            self._threads, self._when = self.client.nthreads(), time.monotonic()
        return self._threads

    def slots(self) -> int:
        return max(1, sum(self.threads().values()))

    def submit(self, run_jobs: Callable[[tuple], list[list[dict]]], jobs) -> cf.Future:
        """Run `run_jobs(jobs)` (jobs: a tuple of GraspJobs) as one task: its future gives each job's rows
        (`run_checked`)."""
        return self.executor.submit(run_checked, self.expected, run_jobs, tuple(jobs))

    def describe(self) -> str:
        threads = self.threads()
        return f"dask scheduler {self.address}: {len(threads)} worker(s), {sum(threads.values())} thread(s)"


class _DroppedConnections(logging.Filter):
    """Drops reports of a connection that broke (an OSError such as distributed's CommClosedError)
    logged with a traceback when the scheduler goes away: by 'tornado.application' (under a callback)
    and by 'distributed.batched' ("Batched Comm Closed", at info level, seen in CI once the scheduler
    died mid-send): SchedulerLost names the lost scheduler instead."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not (record.exc_info and isinstance(record.exc_info[1], OSError))


for _logger in ("tornado.application", "distributed.batched"):
    logging.getLogger(_logger).addFilter(_DroppedConnections())


@contextmanager
def connect(scheduler: str, connect_timeout_s: float = CONNECT_TIMEOUT_S,
            workers_timeout_s: float = WORKERS_TIMEOUT_S) -> Iterator[Connection]:
    """A checked Connection to `scheduler` ('tcp://HOST:PORT', or 'local:N': a LocalCluster of N worker
    processes started here and closed at the end); ClusterError when it cannot run the sweep."""
    import dask
    from distributed import Client, LocalCluster

    with ExitStack() as stack:
        if scheduler.startswith(LOCAL_SCHEDULER):
            n = int(scheduler[len(LOCAL_SCHEDULER):])
            with dask.config.set(project_config()):  # the nannies hand it to their worker processes
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                       preload=[__name__])
            stack.callback(cluster.close, timeout=CLOSE_TIMEOUT_S)
            client = Client(cluster)
        else:
            probe(scheduler, connect_timeout_s)
            try:
                client = Client(scheduler, timeout=connect_timeout_s)
            except (OSError, TimeoutError) as exc:
                raise ClusterError(f"no dask scheduler answers at {scheduler} "
                                   f"({type(exc).__name__}: {exc})") from None
        stack.callback(client.close, timeout=CLOSE_TIMEOUT_S)
        address = client.scheduler.address
        threads = _checked_workers(client, address, workers_timeout_s)
        executor = DaskExecutor(client)
        stack.callback(executor.shutdown, cancel_futures=True)
        try:
            yield Connection(client, executor, address, threads)
        except SchedulerLost:
            # Closing the client ends its attempts to reconnect, which distributed logs as an error with
            # a traceback; the lost scheduler is already named by the exception.
            logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
            raise


def probe(scheduler: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Ask `scheduler` ('tcp://' or 'tls://HOST:PORT', TLS settings from the Dask config) for its identity,
    all of it within timeout_s [s]; ClusterError naming the address when it does not answer as a Dask
    scheduler. distributed's own connect waits for the handshake without its timeout: a port that accepts
    TCP and never answers (not Dask, or plain TCP to a TLS scheduler) hung `learn` for >= 590 s."""
    import asyncio

    from distributed.comm import connect as comm_connect
    from distributed.security import Security

    security = Security()
    if scheduler.startswith("tls://") and not (security.tls_ca_file and security.tls_client_cert):
        raise ClusterError(f"{scheduler}: TLS needs the cluster's CA and a client certificate in the Dask config "
                           "(DASK_DISTRIBUTED__COMM__TLS__CA_FILE, __CLIENT__CERT, __CLIENT__KEY: docs/exposure.md)")

    async def identity() -> dict:
        comm = await comm_connect(scheduler, timeout=timeout_s, **security.get_connection_args("client"))
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    try:
        answer = asyncio.run(asyncio.wait_for(identity(), timeout_s))
    except (OSError, TimeoutError, asyncio.TimeoutError) as exc:
        raise ClusterError(f"no dask scheduler answers at {scheduler} within {timeout_s:g} s "
                           f"({type(exc).__name__}: {str(exc) or 'nothing came back'}): is it a dask scheduler, "
                           "and tcp:// vs tls:// as it listens?") from None
    except Exception as exc:  # noqa: BLE001 - whatever the peer sent: it is not a scheduler to use
        raise ClusterError(f"{scheduler} does not answer as a dask scheduler ({type(exc).__name__}: "
                           f"{exc})") from None
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise ClusterError(f"{scheduler} is not a dask scheduler (its identity: {str(answer)[:200]})")


def _checked_workers(client, address: str, timeout_s: float) -> dict[str, int]:
    """{worker address: threads} once a worker is there; ClusterError naming what is wrong."""
    start = f"start workers with `dask worker {address} --nthreads 1` inside the project's env.sh"
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except TimeoutError:
        raise ClusterError(f"no worker joined the dask scheduler at {address} within {timeout_s:g} s: "
                           f"{start}") from None
    threads = client.nthreads()
    threaded = {w: n for w, n in threads.items() if n != 1}
    if threaded:
        raise ClusterError(f"dask workers with more than one thread at {address}: "
                           f"{', '.join(f'{w} ({n})' for w, n in sorted(threaded.items()))}; the simulator is "
                           f"one per process: {start}")
    mine = fingerprint()
    try:
        theirs = client.run(fingerprint)
    except Exception as exc:  # noqa: BLE001 - whatever the worker raised: it cannot run the jobs
        raise ClusterError(f"the dask workers at {address} cannot run this project ({type(exc).__name__}: "
                           f"{exc}); {start}") from None
    other = {w: f for w, f in theirs.items() if f != mine}
    if other:
        raise ClusterError(f"dask workers at {address} run other code than this client ({_show(mine)}): "
                           f"{'; '.join(f'{w}: {_show(f)}' for w, f in sorted(other.items()))}; check out "
                           f"the same commit there and run `make setup`")
    return threads


def _show(print_: dict[str, str]) -> str:
    return ", ".join(f"{k} {v}" for k, v in print_.items())
