"""Kills: `pbd-grasp demo` and `pbd-grasp grasp` runs SIGKILLed mid-run (a random node, or the command itself).

Each run starts the verb as its own process (`python -m pbd_grasp.cli demo|grasp --json`), waits for its
node processes, lets it run a random 1-12 s more (seeded), then SIGKILLs a random one of its nodes or the
command itself. Then, per run: did anything report success (exit 0 or a JSON summary with success / force
closure), was there a traceback, did the command hang (no exit within HANG_S of the kill), did any node
outlive it (ORPHAN_S after its exit: they get SIGTERM through setpriv --pdeathsig and stop as on Ctrl-C), and
the /dev/shm entries (Fast DDS's shared-memory segments and locks) and /tmp/pbd_grasp_* entries before
and after. A killed node must end the run non-zero naming it (exit 3); a killed command leaves nothing
running. `grasp` keeps its logs in /tmp/pbd_grasp_grasp_* when it did not reach force closure (it prints
where; a killed node is such a run): counted apart.
"""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import procfs
from pbd_grasp.vocabulary import FORCE_CLOSURE

HANG_S = 120.0  # the command must exit this soon after a kill [s]
ORPHAN_S = 20.0  # its nodes must be gone this soon after it exited [s]
START_S = 120.0  # the command's nodes must appear this soon [s]
GRASP_LOGS = "pbd_grasp_grasp_"


def add_arguments(parser) -> None:
    parser.add_argument("--minutes", type=_args.number(0.0, 24 * 60.0, open_low=True), default=30.0,
                        help="how long to run [min of wall time] (the run under way is finished)")
    parser.add_argument("--seed", type=_args.seed, default=0, help="seed of the verbs, victims and delays")


def _tmp_entries() -> tuple[set[str], set[str]]:
    """(/tmp/pbd_grasp_* entries but grasp's kept logs, grasp's kept log folders)."""
    names = {p.name for p in Path(tempfile.gettempdir()).glob("pbd_grasp_*")}
    logs = {n for n in names if n.startswith(GRASP_LOGS)}
    return names - logs, logs


def _shm_entries() -> set[str]:
    try:
        return set(os.listdir("/dev/shm"))
    except OSError:
        return set()


def _wait_children(proc: subprocess.Popen, deadline: float) -> dict[int, str]:
    while time.monotonic() < deadline and proc.poll() is None:
        nodes = procfs.children(proc.pid)
        if nodes:
            return nodes
        time.sleep(0.1)
    return {}


def _success(code: int | None, stdout: str) -> bool:
    if code == 0:
        return True
    for line in stdout.splitlines():
        try:
            summary = json.loads(line)
        except ValueError:
            continue
        if isinstance(summary, dict) and (summary.get("success") or summary.get("outcome") == FORCE_CLOSURE):
            return True
    return False


def _run_once(index: int, rng: random.Random, folder: Path) -> dict:
    verb = rng.choice(("demo", "grasp"))
    victim_kind = rng.choice(("node", "command"))
    argv = [sys.executable, "-m", "pbd_grasp.cli", verb, "--json"]
    if verb == "demo":
        argv += ["--out", str(folder / f"demo_{index}")]
    else:
        argv += ["--duration", "20"]
    shm_before, (tmp_before, logs_before) = _shm_entries(), _tmp_entries()
    with open(folder / f"{index}.out", "w+") as out, open(folder / f"{index}.err", "w+") as err:
        proc = subprocess.Popen(argv, stdout=out, stderr=err, stdin=subprocess.DEVNULL, start_new_session=True)
        nodes = _wait_children(proc, time.monotonic() + START_S)
        time.sleep(rng.uniform(1.0, 12.0))
        nodes |= procfs.children(proc.pid)
        victim = "none (finished first)"
        if proc.poll() is None:
            live = sorted(pid for pid in nodes if procfs.alive(pid))
            if victim_kind == "node" and live:
                pid = rng.choice(live)
                victim = procfs.program(nodes[pid])
            else:
                pid, victim = proc.pid, f"pbd-grasp {verb}"
            os.kill(pid, signal.SIGKILL)
        killed_at = time.monotonic()
        try:
            code = proc.wait(HANG_S)
            hang = False
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            code, hang = proc.wait(10), True
        exited_s = time.monotonic() - killed_at
        deadline = time.monotonic() + ORPHAN_S
        while time.monotonic() < deadline and any(procfs.alive(p) for p in nodes):
            time.sleep(0.1)
        orphans = sorted(procfs.program(nodes[p]) for p in nodes if procfs.alive(p))
        for pid in nodes:  # never left behind by the benchmark itself
            if procfs.alive(pid):
                os.kill(pid, signal.SIGKILL)
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
    time.sleep(1.0)  # the last node's files go when it is reaped
    shm_after, (tmp_after, logs_after) = _shm_entries(), _tmp_entries()
    return {"run": index, "verb": verb, "victim": victim, "exit_code": code, "exit_after_kill_s": round(exited_s, 2),
            "success_reported": _success(code, stdout), "traceback": "Traceback" in stderr, "hang": hang,
            "orphans": orphans, "shm_left": sorted(shm_after - shm_before), "tmp_left": sorted(tmp_after - tmp_before),
            "grasp_logs_kept": len(logs_after - logs_before),
            "last_line": (stderr.strip().splitlines() or [""])[-1][:200], "load_avg_1min": round(os.getloadavg()[0], 2)}


def run(args) -> dict:
    rng = random.Random(args.seed)
    runs: list[dict] = []
    shm_start, (tmp_start, _) = _shm_entries(), _tmp_entries()
    end = time.monotonic() + args.minutes * 60.0
    with tempfile.TemporaryDirectory(prefix="bench_kills_") as tmp:
        while not runs or time.monotonic() < end:
            runs.append(_run_once(len(runs) + 1, rng, Path(tmp)))
            print(json.dumps({k: runs[-1][k] for k in ("run", "verb", "victim", "exit_code", "success_reported",
                                                       "orphans", "shm_left", "tmp_left")}), file=sys.stderr,
                  flush=True)
    shm_end, (tmp_end, _) = _shm_entries(), _tmp_entries()
    killed = [r for r in runs if not r["victim"].startswith("none")]
    result = {
        "minutes": args.minutes, "runs": len(runs), "killed": len(killed),
        "success_reported_after_a_kill": sum(r["success_reported"] for r in killed),
        "tracebacks": sum(r["traceback"] for r in runs), "hangs": sum(r["hang"] for r in runs),
        "runs_with_orphans": sum(bool(r["orphans"]) for r in runs),
        "shm_entries": {"start": len(shm_start), "end": len(shm_end), "left": sorted(shm_end - shm_start)},
        "tmp_pbd_grasp_entries": {"start": len(tmp_start), "end": len(tmp_end), "left": sorted(tmp_end - tmp_start)},
        "grasp_logs_kept": sum(r["grasp_logs_kept"] for r in runs),
        "load_avg_1min": round(os.getloadavg()[0], 2), "per_run": runs,
    }
    result["goals_met"] = {
        "no_success_after_a_kill": result["success_reported_after_a_kill"] == 0,
        "no_traceback": result["tracebacks"] == 0, "no_hang": result["hangs"] == 0,
        "no_orphan": result["runs_with_orphans"] == 0, "no_shm_left": not result["shm_entries"]["left"],
        "no_tmp_left": not result["tmp_pbd_grasp_entries"]["left"],
    }
    return result
