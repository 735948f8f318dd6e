"""The message fuzzer's bookkeeping: what was sent to a node, what it answered, what counts as a failure.

`Tally` counts per node: attempts (inputs sent), refusals (refused with a reason, or a stream sample
dropped and counted), accepted, not_sendable (values rclpy cannot represent: never sent) and failures
(a crash, a hang, a silent accept of an out-of-bound value, a refusal without a reason, a wrong answer
to a valid input afterwards). `report()` prints one line per node (pytest -s shows it), writes
fuzz_<node>.json under the test's tmp_path and, when PBD_GRASP_FUZZ_REPORT names a file, merges the
node's entry into that JSON file.

The oracle of every node says per mutant BAD (out of bound: must be refused or dropped), OK (in
bound: must be answered as any valid input) or ANY (the node may do either: a field it does not read,
or a case on a bound's edge).
"""
from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

from pbd_grasp.graph.client import GraphTimeout
from pbd_grasp.robot import limits

BAD, OK, ANY = "bad", "ok", "any"
BURST_S = 30.0  # the most wall time one burst may take [s] (2-8 s on 2 idle cores); then it stops short
CALL_TIMEOUT_S = 10.0  # longest wait for one service answer [s]: longer is a hang
MIN_INPUTS = 500


class Tally:
    """Counts of one node's fuzz run (see module docstring)."""

    def __init__(self, node: str, tmp_path: Path, seed: int) -> None:
        self.node, self.tmp_path, self.seed = node, Path(tmp_path), seed
        self.attempts = self.refusals = self.accepted = self.not_sendable = 0
        self.over_refusals = 0  # refused although in bound (not a failure: reported)
        self.per_target: dict[str, dict[str, int]] = {}
        self.failures: list[str] = []
        self.skipped: dict[str, str] = {}
        self.started = time.monotonic()
        self.wall_s = 0.0

    def _target(self, target: str) -> dict[str, int]:
        return self.per_target.setdefault(target, {"attempts": 0, "refusals": 0, "accepted": 0})

    def unsendable(self, target: str) -> None:
        self.not_sendable += 1

    def record(self, target: str, accepted: bool, expected: str, mutant, detail: str = "") -> None:
        """One input was answered (or, for a stream, its drop was or was not counted)."""
        self.attempts += 1
        entry = self._target(target)
        entry["attempts"] += 1
        if accepted:
            self.accepted += 1
            entry["accepted"] += 1
            if expected == BAD:
                self.fail(target, "silent accept", mutant, detail)
        else:
            self.refusals += 1
            entry["refusals"] += 1
            if expected == OK:
                self.over_refusals += 1

    def fail(self, target: str, kind: str, mutant=None, detail: str = "") -> None:
        what = mutant.describe() if mutant is not None else ""
        self.failures.append(f"{target}: {kind}: {what} {detail}".strip()[:400])

    def skip(self, target: str, reason: str) -> None:
        self.skipped[target] = reason

    def as_dict(self) -> dict:
        return {"attempts": self.attempts, "refusals": self.refusals, "accepted": self.accepted,
                "failures": len(self.failures), "not_sendable": self.not_sendable,
                "over_refusals": self.over_refusals, "seed": self.seed, "wall_s": round(self.wall_s, 2),
                "per_target": self.per_target, "skipped": self.skipped, "failure_list": self.failures[:50]}

    def report(self) -> dict:
        self.wall_s = time.monotonic() - self.started
        entry = self.as_dict()
        print(f"\nFUZZ {self.node}: attempts {self.attempts} / refusals {self.refusals} / accepted "
              f"{self.accepted} / failures {len(self.failures)} (not sendable {self.not_sendable}, "
              f"refused although in bound {self.over_refusals}, {self.wall_s:.1f} s)", flush=True)
        for failure in self.failures[:20]:
            print(f"  FAIL {failure}", flush=True)
        for target, reason in self.skipped.items():
            print(f"  skipped {target}: {reason}", flush=True)
        self.tmp_path.mkdir(parents=True, exist_ok=True)
        (self.tmp_path / f"fuzz_{self.node}.json").write_text(json.dumps({self.node: entry}, indent=1))
        shared = os.environ.get("PBD_GRASP_FUZZ_REPORT")
        if shared:
            path = Path(shared)
            try:
                merged = json.loads(path.read_text()) if path.is_file() else {}
            except ValueError:
                merged = {}
            merged[self.node] = entry
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(merged, indent=1, sort_keys=True))
        return entry

    def check(self) -> None:
        """Assert the run's goal: enough inputs, 0 failures."""
        assert not self.failures, f"{self.node}: {len(self.failures)} failures:\n" + "\n".join(self.failures[:20])
        assert self.attempts >= MIN_INPUTS, \
            f"{self.node}: only {self.attempts} inputs sent within the burst (+ {self.not_sendable} not sendable)"


def call(graph, tally: Tally, srv_type, service: str, request, timeout_s: float = CALL_TIMEOUT_S):
    """One service call; None (and a 'hang' failure) when unanswered within timeout_s. Not re-sent."""
    try:
        return graph.call(srv_type, service, request, timeout_s, retry_s=timeout_s)
    except GraphTimeout:
        tally.fail(service, f"hang (no answer within {timeout_s} s)")
        return None


def warm_up(graph, srv_type, service: str, request, timeout_s: float = 20.0):
    """A first call with re-sends (Fast DDS can drop the very first response after a server starts)."""
    return graph.call(srv_type, service, request, timeout_s, retry_s=1.0)


# ---------------------------------------------------------------------------- oracle helpers
def finite(*values) -> bool:
    try:
        return all(math.isfinite(float(v)) for v in values)
    except (TypeError, ValueError, OverflowError):
        return False


def within(value, low: float, high: float) -> bool:
    return finite(value) and low <= float(value) <= high


def on_table(pose) -> bool:
    """x, y on the table top and phi a bounded angle (pbd_grasp.robot.limits)."""
    hx, hy = limits.TABLE_HALF_EXTENT_M
    return within(pose.x, -hx, hx) and within(pose.y, -hy, hy) and within(pose.phi, -limits.MAX_ANGLE_RAD,
                                                                          limits.MAX_ANGLE_RAD)


def approach_ok(a) -> bool:
    m = limits.MAX_ANGLE_RAD
    return all(within(getattr(a, f), -m, m) for f in ("theta", "phi", "psi")) and \
        within(a.standoff, 0.0, limits.MAX_STANDOFF_M) and float(a.standoff) > 0.0


def preshape_ok(values) -> bool:
    values = list(values)
    if len(values) != 4:
        return False
    ranges = (limits.SPREAD_RANGE_RAD,) + (limits.PROXIMAL_RANGE_RAD,) * 3
    return all(within(v, lo, hi) for v, (lo, hi) in zip(values, ranges))


def stamp_ok(stamp) -> bool:
    """A well-formed builtin_interfaces/Time: nanosec < 1e9."""
    return 0 <= stamp.nanosec < 1_000_000_000


class Deadline:
    """The burst's wall-time budget: `left()` [s], `over` when spent."""

    def __init__(self, seconds: float = BURST_S) -> None:
        self.end = time.monotonic() + seconds

    def left(self) -> float:
        return self.end - time.monotonic()

    @property
    def over(self) -> bool:
        return self.left() <= 0.0


class LogWatch:
    """The growing log file of a node process (read incrementally)."""

    def __init__(self, path: Path) -> None:
        self.path, self.offset, self.text = Path(path), 0, ""

    def poll(self) -> str:
        with open(self.path, "rb") as stream:
            stream.seek(self.offset)
            new = stream.read()
        self.offset += len(new)
        self.text += new.decode(errors="replace")
        return self.text


def poll_until(graph, done, timeout_s: float, what: str, period_s: float = 0.002) -> None:
    """Like GraphClient.spin_until, but checks `done` every period_s [s] (its own polls last 0.1 s)."""
    end = time.monotonic() + timeout_s
    while not done():
        if graph.watch is not None:
            graph.watch.check()
        if time.monotonic() > end:
            raise GraphTimeout(f"{what}: nothing within {timeout_s:g} s")
        graph.executor.spin_once(timeout_sec=period_s)


def pause(graph, seconds: float) -> None:
    """Serve callbacks for `seconds` [s] in short polls (GraphClient.spin_for blocks up to 0.1 s)."""
    end = time.monotonic() + seconds
    poll_until(graph, lambda: time.monotonic() >= end, seconds + 1.0, "pause")


def wait_matched(graph, *publishers, timeout_s: float = 20.0) -> None:
    """Until each publisher's writer has matched a reader (the graph's subscriber count can come
    earlier: what a volatile writer publishes before the match is lost)."""
    poll_until(graph, lambda: all(p.get_subscription_count() > 0 for p in publishers), timeout_s,
               f"readers of {[p.topic_name for p in publishers]} matched")


def fuzz_seed(base: int) -> int:
    """The test's seed: `base`, shifted by PBD_GRASP_FUZZ_SEED when set (to explore other mutants)."""
    return base + int(os.environ.get("PBD_GRASP_FUZZ_SEED", "0"))
