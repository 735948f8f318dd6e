"""Soak: demo and grasp cycles back to back for --minutes, looking for leaks and failures.

Each cycle runs the whole demo (seven node processes, a bag; the same code as `pbd-grasp demo`) and
then one grasp (hand_sim + hybrid_controller; as `pbd-grasp grasp`), in this process. Meanwhile a
sampler reads /proc every 0.5 s for the node processes (children of this one): their peak resident
memory and open file descriptors per node. After each cycle: whether it succeeded, its wall time, this
process's RSS and descriptors, the /dev/shm entries (Fast DDS's shared-memory segments and locks) and
the processes left running. Goal: every cycle succeeds, no node's peak RSS grows more than 5 % (median
of the last third of the cycles over the first third), nothing left running, and no more /dev/shm
entries or descriptors at the end than after the first cycle.
"""
from __future__ import annotations

import json
import os
import shutil
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import procfs, safefile

SAMPLE_S = 0.5  # /proc sampling period [s]
GOAL_RSS_GROWTH = 0.05  # largest allowed growth of a node's peak RSS, last third over first third


def add_arguments(parser) -> None:
    parser.add_argument("--minutes", type=_args.number(0.0, 24 * 60.0, open_low=True), default=30.0,
                        help="how long to cycle [min of wall time] (the cycle under way is finished)")
    parser.add_argument("--png", type=_args.out_file, default=Path("out/bench/soak.png"),
                        help="node peak RSS and cycle wall time per cycle")


class NodeSampler:
    """Samples the children of this process every SAMPLE_S in a thread; `take()` gives the peaks per
    program name since the last take: {name: {"rss_mb": peak MB, "fds": peak count}}."""

    def __init__(self):
        self._peaks: dict[str, dict[str, float]] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="soak_sampler", daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while not self._stop.wait(SAMPLE_S):
            for pid, cmdline in procfs.children(os.getpid()).items():
                name = procfs.program(cmdline)
                try:
                    rss, fds = procfs.rss_mb(pid), procfs.open_fds(pid)
                except OSError:
                    continue  # ended between the listing and the read
                with self._lock:
                    peak = self._peaks.setdefault(name, {"rss_mb": 0.0, "fds": 0})
                    peak["rss_mb"], peak["fds"] = max(peak["rss_mb"], round(rss, 1)), max(peak["fds"], fds)

    def take(self) -> dict[str, dict[str, float]]:
        with self._lock:
            peaks, self._peaks = self._peaks, {}
        return peaks

    def close(self) -> None:
        self._stop.set()
        self._thread.join()


def _quiet(_line: str) -> None:
    """Progress lines of the demo and the grasp are not shown (one line per cycle is)."""


def _demo(folder: Path) -> tuple[bool, str]:
    from pbd_grasp.graph.demo import DemoOptions, run_demo

    report = run_demo(DemoOptions(out_dir=folder, progress=_quiet, alarm=_quiet))
    return report.success, report.outcome


def _grasp(folder: Path, cycle: int) -> tuple[bool, str]:
    from pbd_grasp.graph.grasp import execute
    from pbd_grasp.planning.mapping import APPROACH_COMMAND_LINE, GraspMapping, PlannedGrasp
    from pbd_grasp.ros.messages import plan_message
    from pbd_grasp.vocabulary import FORCE_CLOSURE, TablePose

    mapping = GraspMapping.load()
    planned = PlannedGrasp(mapping.barrett_scheme("wrap"), "rice_box", mapping.defaults[("rice_box", "wrap")],
                           TablePose(0.0, 0.0), approach_source=APPROACH_COMMAND_LINE)
    out = execute(plan_message(planned, f"soak_grasp_{cycle}", "primitive"), log_dir=folder, progress=_quiet)
    return out["outcome"] == FORCE_CLOSURE, out["outcome"]


def _shm_entries() -> int:
    try:
        return len(os.listdir("/dev/shm"))
    except OSError:
        return 0


def _cycle(index: int, folder: Path, sampler: NodeSampler) -> dict:
    """One demo + one grasp in `folder` (removed afterwards); what the cycle measured."""
    record: dict = {"cycle": index, "parts": {}}
    start = time.monotonic()
    for part, body in (("demo", lambda: _demo(folder / "demo")), ("grasp", lambda: _grasp(folder / "grasp", index))):
        t = time.monotonic()
        try:
            ok, outcome = body()
        except Exception as exc:  # noqa: BLE001 - a soak reports every failure and goes on
            ok, outcome = False, f"{type(exc).__name__}: {exc}"
        record["parts"][part] = {"ok": ok, "outcome": outcome, "wall_s": round(time.monotonic() - t, 2)}
    shutil.rmtree(folder, ignore_errors=True)
    me = os.getpid()
    record |= {"ok": all(p["ok"] for p in record["parts"].values()), "wall_s": round(time.monotonic() - start, 2),
               "nodes": sampler.take(), "soak_rss_mb": round(procfs.rss_mb(me), 1), "soak_fds": procfs.open_fds(me),
               "shm_entries": _shm_entries(), "left_running": sorted(map(procfs.program, procfs.children(me).values())),
               "load_avg_1min": round(os.getloadavg()[0], 2)}
    return record


def _growth(cycles: list[dict]) -> dict[str, float]:
    """Per node: median peak RSS of the last third of the cycles over the first third, minus 1."""
    third = max(len(cycles) // 3, 1)
    growth = {}
    for name in sorted({n for c in cycles for n in c["nodes"]}):
        first = [c["nodes"][name]["rss_mb"] for c in cycles[:third] if name in c["nodes"]]
        last = [c["nodes"][name]["rss_mb"] for c in cycles[-third:] if name in c["nodes"]]
        if first and last:
            growth[name] = round(statistics.median(last) / statistics.median(first) - 1.0, 4)
    return growth


def _save_png(cycles: list[dict], path: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (rss_ax, wall_ax) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    x = [c["cycle"] for c in cycles]
    for name in sorted({n for c in cycles for n in c["nodes"]}):
        rss_ax.plot(x, [c["nodes"].get(name, {}).get("rss_mb", float("nan")) for c in cycles], ".-", label=name)
    rss_ax.set_ylabel("peak RSS [MB]")
    rss_ax.legend(fontsize=7, ncol=3)
    for part in ("demo", "grasp"):
        wall_ax.plot(x, [c["parts"][part]["wall_s"] for c in cycles], ".-", label=part)
    wall_ax.set_xlabel("cycle")
    wall_ax.set_ylabel("wall time [s]")
    wall_ax.legend(fontsize=7)
    fig.tight_layout()
    safefile.figure(fig, path, dpi=100)
    plt.close(fig)
    return str(path)


def run(args) -> dict:
    cycles: list[dict] = []
    shm_before = _shm_entries()
    sampler = NodeSampler()
    end = time.monotonic() + args.minutes * 60.0
    with tempfile.TemporaryDirectory(prefix="bench_soak_") as tmp:
        while not cycles or time.monotonic() < end:
            cycle = _cycle(len(cycles) + 1, Path(tmp) / f"cycle_{len(cycles) + 1}", sampler)
            cycles.append(cycle)
            print(json.dumps({k: cycle[k] for k in ("cycle", "ok", "wall_s", "soak_rss_mb", "shm_entries",
                                                    "left_running")}), file=sys.stderr, flush=True)
    sampler.close()
    growth = _growth(cycles)
    first, last = cycles[0], cycles[-1]
    result = {
        "minutes": args.minutes, "cycles": len(cycles), "succeeded": sum(c["ok"] for c in cycles),
        "failures": [{"cycle": c["cycle"], **{p: v["outcome"] for p, v in c["parts"].items() if not v["ok"]}}
                     for c in cycles if not c["ok"]],
        "cycle_wall_s_median": statistics.median(c["wall_s"] for c in cycles),
        "node_rss_growth": growth,
        "soak_rss_mb": {"after_first": first["soak_rss_mb"], "after_last": last["soak_rss_mb"]},
        "soak_fds": {"after_first": first["soak_fds"], "after_last": last["soak_fds"]},
        "shm_entries": {"before": shm_before, "after_first": first["shm_entries"], "after_last": last["shm_entries"]},
        "cycles_leaving_processes": sum(bool(c["left_running"]) for c in cycles),
        "load_avg_1min": round(os.getloadavg()[0], 2),
        "per_cycle": cycles,
    }
    result["goals_met"] = {
        "every_cycle_succeeds": result["succeeded"] == len(cycles),
        "node_rss_growth_le_5pct": all(g <= GOAL_RSS_GROWTH for g in growth.values()),
        "nothing_left_running": result["cycles_leaving_processes"] == 0,
        "no_shm_leak": last["shm_entries"] <= first["shm_entries"],
        "no_fd_leak": last["soak_fds"] <= first["soak_fds"],
    }
    if args.png:
        result["png"] = _save_png(cycles, Path(args.png))
    return result
