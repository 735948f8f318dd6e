"""Stopping rules against the 5-s episode: how often each early-stop rule decides as the whole episode
does, how early, and how the 5-s episode agrees with itself cut short (what any rule can reach).

Each approach of a subsample of the dynamic sweep (every `--stride`th) runs one 5-s episode; the
rule variants (pbd_grasp.learning.early_stop.EarlyStop with tighter thresholds) judge it side by side at the
ticks an early-stopped episode is judged, and the simulator evaluates the grasp where each decides
and at fixed cut times: the same numbers as separate early-stopped runs (the rules do not act on the
simulation), for one episode's cost. Per variant: outcome agreement with the 5-s episode over the
approaches that ran, the share of force-closure grasps (in both) whose quality (the sweep's: epsilon
for power, volume for precision grasps) is within 2 %, the share decided early, the median simulated
time at the decision and the mean simulated time per episode (undecided episodes run the whole 5 s);
the statistics and goals of bench sweep (`compare`): >= 99 % same outcome, quality within 2 %.
"""
from __future__ import annotations

import os
import statistics
import time

from tqdm import tqdm

from pbd_grasp.bench.sweep import GOALS, compare
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.learning import sweep
from pbd_grasp.learning.early_stop import NAMED_RULES, EarlyStop
from pbd_grasp.learning.execution import WATCH_EVERY_TICKS
from pbd_grasp.parameters import load_node_params
from pbd_grasp.planning import approaches
from pbd_grasp.vocabulary import BARRETT_GRASPS, DISCARDS, DYNAMIC, OBJECTS, PRECISION, TICK_S

CUTS_S = (2.0, 3.0, 4.0, 4.5, 4.9)  # the 5-s episode evaluated at these times [s]
RULES = {  # the named rules of the sweeps, and variants named by what differs from EarlyStop()'s thresholds
    **NAMED_RULES,
    "hold_0.5s": EarlyStop(hold_s=0.5),
    "object_0.0003": EarlyStop(object_speed_m_s=0.0003, object_turn_rad_s=0.003),
    "joints_0.003_hold_0.5s": EarlyStop(speed_rad_s=0.003, hold_s=0.5),
    "all_tight": EarlyStop(speed_rad_s=0.003, hold_s=0.5, object_speed_m_s=0.0003, object_turn_rad_s=0.003),
}


def add_arguments(parser) -> None:
    parser.add_argument("--object", default="rice_box", choices=OBJECTS)
    parser.add_argument("--variant", default="detailed", choices=("primitive", "detailed"))
    parser.add_argument("--grasps", nargs="+", default=["two_finger_thumb", "wrap"], choices=BARRETT_GRASPS)
    parser.add_argument("--stride", type=_args.count(1, 100_000), default=3,
                        help="every this many approaches of the sweep grid (1: all 1,377)")
    parser.add_argument("--grid", type=_args.count(1, 1000), nargs=3, default=None,
                        metavar=("N_THETA", "N_PHI", "N_PSI"), help="sweep grid (default config/experience.yaml)")


class EpisodeWatch:
    """run_episode's watch for one episode of a grasp of `strategy`: every rule's decision and the
    cuts, each as the simulator's evaluation (outcome, quality) there; `decided_s[name]` the
    decision's time [s] since the episode's start."""

    def __init__(self, rules: dict[str, EarlyStop], strategy: str) -> None:
        self._strategy = strategy
        for name, rule in rules.items():
            if rule.every_ticks % WATCH_EVERY_TICKS:
                raise ValueError(f"rule {name}: every_ticks must be a multiple of {WATCH_EVERY_TICKS}, "
                                 f"got {rule.every_ticks}")
        self._judges = {name: rule.judge() for name, rule in rules.items()}
        self._every = {name: rule.every_ticks for name, rule in rules.items()}
        self.decisions: dict[str, tuple[str, float]] = {}
        self.decided_s: dict[str, float] = {}
        self.cuts: dict[float, tuple[str, float]] = {}

    def __call__(self, elapsed_s: float, controller, state, sim) -> None:
        tick = round(elapsed_s / TICK_S)
        for name, judge in self._judges.items():
            if name not in self.decisions and tick % self._every[name] == 0 \
                    and judge.update(state.time_s, controller, state, sim):
                evaluated = judge.outcome if judge.outcome is not None else sim.evaluate()  # as run_episode
                self.decisions[name] = evaluation(evaluated, self._strategy)
                self.decided_s[name] = round(elapsed_s, 3)
        cut = round(elapsed_s, 3)
        if cut in CUTS_S:
            self.cuts[cut] = evaluation(sim.evaluate(), self._strategy)


def evaluation(outcome, strategy: str) -> tuple[str, float]:
    """(outcome, quality) of a GraspOutcome, quality as the sweep stores it (experience.outcome_row)."""
    return outcome.outcome, outcome.volume_l1 if strategy == PRECISION else outcome.epsilon_l1


def study(jobs, progress: bool = False) -> dict:
    """The 5-s episodes of `jobs` (dynamic learning jobs: one episode each) watched by every rule of RULES."""
    finals, watches, durations = [], [], []
    for job in tqdm(jobs, desc="episodes", disable=not progress):
        watch = EpisodeWatch(RULES, job.scheme.strategy)
        (outcome,) = sweep.watched_episodes(job, watch)
        if outcome.outcome in DISCARDS:
            continue
        finals.append(evaluation(outcome, job.scheme.strategy))
        durations.append(outcome.sim_time_s)
        watches.append(watch)
    result = {"approaches": len(jobs), "ran": len(finals), "cuts": {}, "rules": {}}
    for cut in CUTS_S:
        result["cuts"][f"{cut:g}s"] = compare([(f, w.cuts[cut]) for f, w in zip(finals, watches) if cut in w.cuts])
    for name in RULES:
        row = compare([(f, w.decisions.get(name, f)) for f, w in zip(finals, watches)])
        times = [w.decided_s[name] for w in watches if name in w.decided_s]
        row["decided_early_share"] = round(len(times) / len(watches), 4) if watches else None
        row["decision_time_s_median"] = round(statistics.median(times), 3) if times else None
        row["sim_time_s_mean"] = round(statistics.mean(w.decided_s.get(name, d) for w, d in zip(watches, durations)),
                                       3) if watches else None
        result["rules"][name] = row
    return result


def run(args) -> dict:
    settings = load_node_params("experience")
    grid = approaches.configured_grid(settings, args.grid)
    result = {"object": args.object, "variant": args.variant, "stride": args.stride,
              "quality_tolerance": GOALS["early_stop_quality_tolerance"],
              "load_avg_1min_start": round(os.getloadavg()[0], 2),
              "grasps": {}}
    for grasp in args.grasps:
        start = time.perf_counter()
        jobs = sweep.learn_jobs(args.object, grasp, DYNAMIC, args.variant, grid, settings)[::args.stride]
        result["grasps"][grasp] = dict(study(jobs, not args.json), wall_time_s=round(time.perf_counter() - start, 1))
    result["load_avg_1min_end"] = round(os.getloadavg()[0], 2)
    return result
