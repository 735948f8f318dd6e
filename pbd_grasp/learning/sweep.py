"""Grasp sweeps: independent grasp jobs run through a `concurrent.futures`-style executor into the
grasp-experience database (paper section 4).

A `GraspJob` is one approach of one (object, variant, Barrett grasp, mode), optionally under a pose
error; `run_job` executes it in the calling process (MuJoCo simulator, plus in dynamic mode the job's
control law, by default the hybrid controller) and returns its database rows: one for power grasps and
dynamic runs, one per retraction for kinematic precision grasps. `run_sweep` skips jobs already in the
database (resume), submits the rest to an executor (default: worker processes, spawn start method; a
Dask cluster with `scheduler=`, pbd_grasp.learning.cluster; any object with a
`concurrent.futures.Executor`-compatible `submit` works) and commits each job's rows in one transaction
as it finishes (workers only return rows), so an interrupted sweep keeps every finished job and a re-run
completes it. Results depend only on the jobs (each job fixes its own seed), not on the executor, the
worker count or the order of completion.
"""
from __future__ import annotations

import concurrent.futures as cf
import functools
import hashlib
import multiprocessing
import signal
import time
from contextlib import ExitStack
from dataclasses import dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import Callable, Iterable, Sequence

from tqdm import tqdm

from pbd_grasp.control import DEFAULT_LAW, registry
from pbd_grasp.learning.early_stop import NAMED_RULES
from pbd_grasp.planning import experience
from pbd_grasp.planning.mapping import GraspMapping, GraspScheme, PlannedGrasp
from pbd_grasp.robot import sim_settings
from pbd_grasp.vocabulary import (
    DYNAMIC,
    KINEMATIC,
    MODES,
    OBJECTS,
    PLACED,
    PRECISION,
    SIMULATION_ERROR,
    VARIANTS,
    Approach,
    GraspOutcome,
    ObjectPlacement,
    TablePose,
    require,
)


def job_seed(sweep_seed: int, *parts) -> int:
    """A 63-bit seed for one job from the sweep's seed and the job's identifying parts."""
    text = repr((int(sweep_seed),) + tuple(parts)).encode()
    return int.from_bytes(hashlib.sha256(text).digest()[:8], "little") >> 1


def barrett_scheme(barrett_grasp: str, mapping_path: str | Path | None = None) -> GraspScheme:
    """The execution scheme of a Barrett grasp from the grasp mapping (config/grasp_mapping.yaml)."""
    return GraspMapping.load(mapping_path).barrett_scheme(barrett_grasp)


# GraspJob.early_stop in the key as the bool it was before the rules had names
_LEGACY_EARLY_STOP = {"": False, "default": True}


@dataclass(frozen=True)
class GraspJob:
    """One approach to test (the unit of work of a sweep).

    scheme: how the Barrett grasp is executed; retractions_m: total retraction after contact [m] of
    each attempt (one database row each; () = one attempt without retraction); object_pose: true
    pose on the table; error: believed pose minus true pose (x [m], y [m], phi [rad]), the pose error
    the hand plans with; purpose: 'learn' or an experiment name; source_id: the learned row an
    experiment re-runs; seed: the job's own random seed; sim: overrides of the simulator's
    default settings, (name, value) pairs of SimParams fields (pbd_grasp.robot.sim_settings); settings
    (derived): the job's settings where they differ from sim_settings.REFERENCE, what it runs with,
    its key holds and its rows store (sim_params); fixed_hand: the hand is placed for the believed
    pose and does not re-approach the object where it stands (HandSimulator.place_hand; paper Fig.
    10); early_stop: the name of the early-stop rule (pbd_grasp.learning.early_stop.NAMED_RULES) that may
    end a dynamic episode, '' = the whole episode; law: the control law of a dynamic episode
    (pbd_grasp.control.registry; '' = the default, hybrid, with the values of
    config/hybrid_controller.yaml); law_params: its parameter values, sorted (name, value) pairs
    (lists as tuples); law_identity (derived): '' for the default law at its defaults, else its name
    and the hash of its values (registry.identity), what its key holds and its rows store (law).
    settings, fixed_hand and law_identity enter the key only when not empty / set, and early_stop ''
    / 'default' as False / True, so jobs of the reference model keep the keys of databases made
    before these existed.
    """

    object_name: str
    variant: str
    mode: str
    approach: Approach
    scheme: GraspScheme
    retractions_m: tuple[float, ...] = ()
    object_pose: TablePose = TablePose(0.0, 0.0, 0.0)
    error: TablePose = TablePose(0.0, 0.0, 0.0)
    purpose: str = experience.LEARN
    source_id: int | None = None
    seed: int = 0
    early_stop: str = ""
    sim: tuple = ()
    fixed_hand: bool = False
    law: str = ""
    law_params: tuple = ()
    settings: tuple = field(init=False, compare=False)
    law_identity: str = field(init=False, compare=False)
    key: str = field(init=False, compare=False)

    def __post_init__(self) -> None:
        require(self.object_name, OBJECTS, "object")
        require(self.variant, VARIANTS, "variant")
        require(self.mode, MODES, "mode")
        if self.early_stop:
            require(self.early_stop, tuple(NAMED_RULES), "early-stop rule")
        retractions = tuple(float(v) for v in self.retractions_m)
        if any(not (r >= 0.0) for r in retractions):
            raise ValueError(f"retractions_m must be distances >= 0 [m], got {retractions!r}")
        object.__setattr__(self, "retractions_m", retractions)
        object.__setattr__(self, "sim", sim_settings.checked(self.sim))
        object.__setattr__(self, "settings", sim_settings.overrides(self.sim, self.mode))
        if self.law and self.mode != DYNAMIC:
            raise ValueError(f"a control law runs dynamic episodes only, the job is {self.mode}")
        law_identity = registry.identity(self.law, dict(self.law_params)) if self.law else ""
        object.__setattr__(self, "law_identity", law_identity)
        identity = [(f.name, self._identity_value(f.name)) for f in fields(self)
                    if f.name not in ("key", "settings", "law", "law_params")
                    and not (f.name == "sim" and not self.settings or f.name == "fixed_hand" and not self.fixed_hand
                             or f.name == "law_identity" and not law_identity)]
        digest = hashlib.sha256(repr(identity).encode()).hexdigest()[:24]
        object.__setattr__(self, "key", digest)

    def _identity_value(self, name: str):
        """A field's value in the job's key (see the class docstring)."""
        if name == "sim":
            return self.settings
        if name == "early_stop":
            return _LEGACY_EARLY_STOP.get(self.early_stop, self.early_stop)
        return getattr(self, name)

    def believed_pose(self) -> TablePose | None:
        """The pose the hand plans with, None when it is the true pose."""
        e, p = self.error, self.object_pose
        if (e.x, e.y, e.phi) == (0.0, 0.0, 0.0):
            return None
        return TablePose(p.x + e.x, p.y + e.y, p.phi + e.phi)


@lru_cache(maxsize=4)
def _simulator(object_name: str, variant: str, settings: tuple = ()):
    """One simulator per (object, variant, settings: GraspJob.settings) and process, reused (reset) by
    every job there."""
    from pbd_grasp.sim.simulator import HandSimulator

    return HandSimulator([ObjectPlacement(object_name, TablePose(0.0, 0.0))], variant, object_name,
                         params=sim_settings.params_of(settings))


def last_mj_step_time(job: GraspJob) -> tuple[float, int]:
    """MuJoCo's own timer of `mj_step` over the last episode this process ran for `job`'s scene (the
    simulator of `_simulator`, whose data each episode's reset renews): (time inside mj_step [s],
    steps) -- the physics alone of the same simulated steps, the floor of the episode's wall time."""
    import mujoco

    timer = _simulator(job.object_name, job.variant, job.settings).data.timer[mujoco.mjtTimer.mjTIMER_STEP]
    return float(timer.duration), int(timer.number)


@lru_cache(maxsize=2)
def process_controller(law: str = "", law_params: tuple = ()):
    """The process's runner of control law `law` with `law_params` (GraspJob's; '' and (): the default
    law with the values of config/hybrid_controller.yaml), reset per episode by
    pbd_grasp.learning.execution."""
    from pbd_grasp.learning.execution import make_controller
    from pbd_grasp.parameters.hybrid_controller import configured_law

    if not law:
        return make_controller(DEFAULT_LAW, configured_law(DEFAULT_LAW))
    return make_controller(law, dict(law_params))


def _dynamic(sim, job: GraspJob, retraction_m: float, watch=None) -> GraspOutcome:
    """One dynamic episode (pbd_grasp.learning.execution): place, retract, control for duration_s, evaluate;
    watch: run_episode's."""
    from pbd_grasp.learning.execution import run_episode

    plan = PlannedGrasp(job.scheme, job.object_name, job.approach, job.believed_pose())
    rules = NAMED_RULES[job.early_stop] if job.early_stop else None
    controller = process_controller(job.law, job.law_params)
    return run_episode(sim, plan.with_retraction(retraction_m), controller=controller, early_stop=rules,
                       fixed_hand=job.fixed_hand, watch=watch)[0]


def watched_episodes(job: GraspJob, watch) -> list[GraspOutcome]:
    """A dynamic job's episodes in this process (one per attempt), each watched by `watch`
    (pbd_grasp.learning.execution.run_episode's: a study of stopping rules sees the episodes the sweep runs)."""
    if job.mode != DYNAMIC:
        raise ValueError(f"only dynamic episodes can be watched, the job is {job.mode}")
    return [outcome for _, outcome in _attempts(job, watch)]


def _attempts(job: GraspJob, watch=None) -> list[tuple[float, GraspOutcome]]:
    """Execute the job: [(retraction [m], outcome)] per attempt.

    Kinematic jobs place the hand once and then, per attempt, retract it further (to the attempt's
    total retraction) and close the fingers from the preshape again; dynamic attempts each run a
    whole episode from a fresh scene (watch: run_episode's)."""
    sim = _simulator(job.object_name, job.variant, job.settings)
    scene = [ObjectPlacement(job.object_name, job.object_pose)]
    results = []
    if job.mode == DYNAMIC:
        for retraction_m in job.retractions_m or (0.0,):
            sim.reset(scene, job.variant, job.object_name)
            results.append((retraction_m, _dynamic(sim, job, retraction_m, watch)))
        return results
    start = time.perf_counter()
    sim.reset(scene, job.variant, job.object_name)
    placed = sim.place_hand(job.approach, job.scheme.preshape_rad, job.believed_pose(), job.fixed_hand)
    if placed != PLACED:
        wall = time.perf_counter() - start
        return [(r, GraspOutcome(outcome=placed, wall_time_s=wall))
                for r in job.retractions_m or (0.0,)]
    retracted = 0.0
    for retraction_m in job.retractions_m or (0.0,):
        if retraction_m > retracted:
            sim.retract(retraction_m - retracted)
            retracted = retraction_m
        outcome = sim.kinematic_close(job.scheme.preshape_rad)
        outcome.wall_time_s = time.perf_counter() - start
        start = time.perf_counter()
        results.append((retraction_m, outcome))
    return results


def run_job(job: GraspJob) -> list[dict]:
    """Run one job in this process; its database rows (without code_version).

    An exception inside the simulation becomes a `simulation_error` row carrying its message, so one
    bad job never stops a sweep."""
    try:
        attempts = _attempts(job)
    except Exception as exc:  # noqa: BLE001 - recorded, see docstring
        attempts = [(r, GraspOutcome(outcome=SIMULATION_ERROR, message=f"{type(exc).__name__}: {exc}"))
                    for r in (job.retractions_m or (0.0,))]
    a, p, e, s = job.approach, job.object_pose, job.error, job.scheme
    rows = []
    for index, (retraction_m, outcome) in enumerate(attempts):
        row = {"job_key": job.key, "attempt": index, "purpose": job.purpose,
               "source_id": job.source_id, "object": job.object_name, "variant": job.variant,
               "grasp": s.barrett_grasp, "strategy": s.strategy, "mode": job.mode,
               "theta_rad": a.theta, "phi_rad": a.phi, "psi_rad": a.psi, "standoff_m": a.standoff,
               "retraction_m": retraction_m, "object_x_m": p.x, "object_y_m": p.y,
               "object_phi_rad": p.phi, "error_x_m": e.x, "error_y_m": e.y, "error_phi_rad": e.phi,
               "seed": job.seed, "sim_params": experience.sim_params_text(job.settings), "law": job.law_identity}
        row.update(experience.outcome_row(outcome, s.strategy))
        rows.append(row)
    return rows


class InProcessExecutor(cf.Executor):
    """Runs each submitted call at once in the calling process (`--workers 0`: profiling, debugging)."""

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller through the future
            future.set_exception(exc)
        return future


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it cancels and commits cleanly)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def make_executor(workers: int, start_method: str = "spawn") -> cf.Executor:
    """`workers` worker processes (start method `start_method`), or in-process for workers == 0."""
    if workers < 0:
        raise ValueError(f"workers must be >= 0, got {workers}")
    if workers == 0:
        return InProcessExecutor()
    return cf.ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint,
                                  mp_context=multiprocessing.get_context(start_method))


def run_jobs(jobs: Sequence[GraspJob]) -> list[list[dict]]:
    """Run several jobs one after the other in this process (one task of a sweep); the rows of each
    job (`run_job`), in the order of `jobs`."""
    return [run_job(job) for job in jobs]


@dataclass
class SweepReport:
    """What a sweep did: jobs asked for, already done (skipped), run now; outcome counts over all of
    the sweep's jobs (this run and earlier ones); wall time of this run [s]; where the jobs ran."""

    jobs: int
    skipped: int
    ran: int
    counts: dict[str, int]
    wall_time_s: float
    ran_on: str = ""


def run_sweep(jobs: Sequence[GraspJob], db_path: str | Path, workers: int = 2,
              executor: cf.Executor | None = None, progress: bool = True, desc: str = "sweep",
              max_in_flight: int | None = None, scheduler: str | None = None,
              batch: int | None = None) -> SweepReport:
    """Run every job not yet in the database at `db_path`; commit each job's rows as it finishes.

    Where the jobs run: `executor`, any object with a `concurrent.futures.Executor`-style `submit`
    (not shut down here; `workers` says how many tasks it runs at once); else a Dask cluster when
    `scheduler` names one ('tcp://HOST:PORT' or 'local:N', pbd_grasp.learning.cluster); else
    `make_executor(workers)`, shut down at the end. A task runs `batch` jobs (`run_jobs`; default 1,
    on Dask `cluster.batch_size`) and returns their rows; this process alone writes the database, one
    transaction per job. At most `max_in_flight` tasks (default 4 per worker) are submitted ahead, so
    an interrupt (KeyboardInterrupt, or an error such as `cluster.SchedulerLost`) cancels little work;
    every job committed before it stays, and re-running the same sweep runs only the rest.
    """
    start = time.perf_counter()
    keys = list(dict.fromkeys(j.key for j in jobs))
    unique = list({j.key: j for j in jobs}.values())
    version = experience.code_version()
    with ExitStack() as stack:
        conn = experience.connect(db_path)
        stack.callback(conn.close)
        done = experience.done_job_keys(conn)
        todo = [j for j in unique if j.key not in done]
        if scheduler and executor is None:
            from pbd_grasp.learning import cluster

            dask = stack.enter_context(cluster.connect(scheduler))
            submit, slots, where = functools.partial(dask.submit, run_jobs), dask.slots, dask.describe
            batch = batch or cluster.batch_size(len(todo), slots())
        else:
            pool, label = executor, type(executor).__name__
            if pool is None:
                pool = make_executor(workers)
                stack.callback(pool.shutdown, wait=True, cancel_futures=True)
                label = f"{workers} local worker process(es)" if workers else "this process"
            submit, slots, where = functools.partial(pool.submit, run_jobs), lambda: max(workers, 1), lambda: label
        _submit_all(submit, todo, conn, version, batch or 1, lambda: max_in_flight or 4 * slots(), progress, desc)
        counts = experience.outcome_counts(conn, job_keys=keys)
        ran_on = where()
    return SweepReport(len(keys), len(keys) - len(todo), len(todo), counts, time.perf_counter() - start, ran_on)


def _submit_all(submit: Callable[[tuple], cf.Future], todo: list[GraspJob], conn, version: str, batch: int,
                window: Callable[[], int], progress: bool, desc: str) -> None:
    """Run `todo` in tasks of `batch` jobs (`submit(jobs)` -> a future of each job's rows), at most
    `window()` tasks in flight; commit each job's rows (one transaction per job) as its task finishes.
    On any exception (Ctrl-C, a lost scheduler) cancel what has not finished, commit every task that
    did, and re-raise."""
    pending: set[cf.Future] = set()

    def commit(future: cf.Future) -> None:
        for rows in future.result():
            for row in rows:
                row["code_version"] = version
            experience.insert_rows(conn, rows)
            bar.update(1)

    bar = tqdm(total=len(todo), desc=desc, unit="job", disable=not progress, smoothing=0.05,
               dynamic_ncols=True)
    try:
        tasks = (tuple(todo[i:i + batch]) for i in range(0, len(todo), batch))
        while True:
            for task in tasks:
                pending.add(submit(task))
                if len(pending) >= window():
                    break
            if not pending:
                break
            finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in finished:
                pending.discard(future)  # committed, or its error is the one raised
                commit(future)
    except BaseException:
        # Interrupted: drop what has not finished, keep everything that has.
        for future in pending:
            future.cancel()
        for future in cf.as_completed(pending):
            if not future.cancelled() and future.exception() is None:
                commit(future)
        raise
    finally:
        bar.close()


def learn_retractions(scheme: GraspScheme, mode: str, dynamic_steps: int) -> tuple[float, ...]:
    """Attempts per approach [m]: kinematic precision grasps try every k * d, k = 1..n_retractions
    (the paper's six retractions, x6 attempts); dynamic precision grasps run one episode retracted by
    dynamic_steps * d; power grasps do not retract."""
    from pbd_grasp.planning.approaches import retraction_distances

    if scheme.strategy != PRECISION or scheme.retractions == 0:
        return ()
    steps = retraction_distances(scheme.retraction_distance_m, scheme.retractions)
    return tuple(steps) if mode == KINEMATIC else (float(steps[dynamic_steps - 1]),)


def law_of(law: str = DEFAULT_LAW, values: dict | None = None) -> tuple[str, tuple]:
    """GraspJob's (law, law_params) for control law `law` with `values` (default: its values in
    config/hybrid_controller.yaml): ('', ()) for the default law with the configured values, so
    that its jobs keep the keys of before laws had names."""
    from pbd_grasp.parameters.hybrid_controller import configured_law

    registry.law_class(law)  # LawNotFound naming the installed ones
    configured = configured_law(law)
    values = configured if values is None else registry.checked(law, values)
    if law == DEFAULT_LAW and values == configured:
        return "", ()
    return law, tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in values.items()))


def learn_jobs(object_name: str, grasp: str, mode: str, variant: str,
               approaches: Iterable[Approach], settings: dict,
               mapping_path: str | Path | None = None, early_stop: str = "",
               sim: tuple = (), law: str = DEFAULT_LAW) -> list[GraspJob]:
    """The learning jobs of one (object, variant, Barrett grasp, mode): one job per approach.

    settings: config/experience.yaml (object_pose, seed, dynamic_retraction_steps); mapping_path:
    another grasp-mapping file than config/grasp_mapping.yaml (its barrett_schemes are used);
    sim: simulator overrides (GraspJob.sim); early_stop: a rule of early_stop.NAMED_RULES ('': the
    whole episode), dynamic mode only; law: the control law (its values of
    config/hybrid_controller.yaml; `law_of`), dynamic mode only."""
    scheme = barrett_scheme(grasp, mapping_path)
    retractions = learn_retractions(scheme, mode, int(settings["dynamic_retraction_steps"]))
    pose = TablePose(*(float(v) for v in settings["object_pose"]))
    law_name, law_params = law_of(law) if mode == DYNAMIC else ("", ())
    return [GraspJob(object_name, variant, mode, a, scheme, retractions, pose,
                     seed=job_seed(settings["seed"], object_name, variant, grasp, mode, a),
                     early_stop=early_stop if mode == DYNAMIC else "", sim=sim, law=law_name,
                     law_params=law_params)
            for a in approaches]
