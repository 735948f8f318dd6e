"""Bag fuzzer: seeded mutants of the ten sample bags (test/support/bag_mutants.py) through `play`, `recover`
and `replay`. For each: no traceback, no hang (every run bounded), no orphan process; a refusal names
the file (and for a damaged .mcap file the byte offset); a bag that is accepted or recovered reads
back completely with the independent readers (rosbags, mcap). Every mutant goes through the play
validation (the code the player and replay run before publishing) and `pbd-grasp recover` in this
process; a seeded subset through the `pbd-grasp play` command and through `pbd-grasp replay` (which
starts node processes). The tally (attempts / refusals / failures per command) is printed.
"""
from __future__ import annotations

import contextlib
import io
import os
import random
import re
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest
from bag_mutants import KINDS, MCAP_DAMAGE, METADATA_DAMAGE, make  # noqa: E402
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

import pbd_grasp.cli
from pbd_grasp.bag import BagError, MetadataError, open_checked
from pbd_grasp.infra.resources import share_path

SEED = 12
N_MUTANTS = 4 * len(KINDS) + 8  # every kind four times and more: 104
PLAY_CLI_EVERY = 13  # every 13th mutant also through `pbd-grasp play` (a process with rclpy)
N_REPLAY = 5  # mutants through `pbd-grasp replay` (starts three recognition nodes)
IN_PROCESS_LIMIT_S = 20  # one in-process validation or recovery [s]
PLAY_LIMIT_S = 30
REPLAY_LIMIT_S = 120
SAMPLES = sorted(p for p in share_path("bags").iterdir() if (p / "metadata.yaml").is_file())
TALLY: dict[str, Counter] = {}
BYTE_OFFSET = re.compile(r"bag_0\.mcap\b.*at byte \d+")


def mutants() -> list[tuple[int, str, Path, int]]:
    """(index, kind, sample bag, seed of the mutant) for every mutant."""
    rng = random.Random(SEED)
    kinds = [KINDS[i % len(KINDS)] for i in range(N_MUTANTS)]
    return [(i, kind, rng.choice(SAMPLES), rng.randrange(2**32)) for i, kind in enumerate(kinds)]


def tally(command: str, outcome: str) -> None:
    TALLY.setdefault(command, Counter())[outcome] += 1
    TALLY[command]["attempts"] += 1


def print_tally(capsys) -> None:
    with capsys.disabled():
        print("\nbag fuzzer tally:")
        for command, counts in sorted(TALLY.items()):
            print(f"  {command:14} attempts {counts['attempts']:4}  refusals {counts['refused']:4}  "
                  f"accepted {counts['accepted']:4}  failures {counts['failed']:4}")


class Alarm(Exception):
    pass


@contextlib.contextmanager
def bounded(seconds: int):
    """Raise Alarm in this (main) thread after `seconds`: an in-process call that blocks (a FIFO) ends."""
    def ring(signum, frame):
        raise Alarm(f"no answer within {seconds} s")
    previous = signal.signal(signal.SIGALRM, ring)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def readable(bag: Path) -> str:
    """'' if the bag reads back with rosbags and mcap exactly as open_checked says, else what differs."""
    counts = open_checked(bag).validate()
    with AnyReader([bag]) as reader:
        theirs = Counter(c.topic for c, _, _ in reader.messages())
    for path in bag.glob("*.mcap"):
        with open(path, "rb") as f:
            make_reader(f).get_summary()
    return "" if dict(theirs) == counts else f"rosbags reads {dict(theirs)}, we read {counts}"


def refusal_problem(kind: str, bag: Path, message: str) -> str:
    """What a refusal message lacks ('' when it names what it must)."""
    if "Traceback" in message:
        return "traceback shown"
    if kind in MCAP_DAMAGE and not BYTE_OFFSET.search(message):
        return "no file and byte offset named"
    if kind in METADATA_DAMAGE and "metadata.yaml" not in message and not BYTE_OFFSET.search(message):
        return "metadata.yaml not named"
    if str(bag) not in message and bag.name not in message:
        return "bag not named"
    return ""


def orphans(folder: Path) -> list[int]:
    """Processes (other than this one) with a file open under `folder`."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            links = [os.readlink(fd) for fd in (entry / "fd").iterdir()]
        except OSError:
            continue
        if any(link.startswith(str(folder)) for link in links):
            found.append(int(entry.name))
    return found


def check_play(kind: str, bag: Path) -> str:
    try:
        with bounded(IN_PROCESS_LIMIT_S):
            open_checked(bag)
    except (BagError, MetadataError) as err:
        tally("play (check)", "refused")
        return refusal_problem(kind, bag, str(err))
    except Exception as exc:  # noqa: BLE001 - anything else is what the fuzzer looks for
        tally("play (check)", "failed")
        return f"{type(exc).__name__}: {exc}"
    tally("play (check)", "accepted")
    return readable(bag)


def run_recover(kind: str, bag: Path) -> str:
    out = io.StringIO()
    try:
        with bounded(IN_PROCESS_LIMIT_S), contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            code = pbd_grasp.cli.main(["recover", str(bag)])
    except Exception as exc:  # noqa: BLE001
        tally("recover", "failed")
        return f"{type(exc).__name__}: {exc}"
    message = out.getvalue()
    if code != 0:
        tally("recover", "refused")
        if not message.strip() or "Traceback" in message:
            return f"exit {code} without saying why: {message!r}"
        return "" if str(bag) in message or bag.name in message else f"bag not named: {message!r}"
    tally("recover", "accepted")
    try:
        return readable(bag)
    except (BagError, MetadataError) as err:
        return f"exit 0 but the bag is still unreadable: {err}"


def run_cli(command: list[str], limit_s: float, label: str, kind: str, bag: Path, watch: Path) -> str:
    start = time.monotonic()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=limit_s, start_new_session=True)
    except subprocess.TimeoutExpired:
        tally(label, "failed")
        return f"hung for more than {limit_s} s"
    output = done.stdout + done.stderr
    left = orphans(watch)
    if left:
        tally(label, "failed")
        return f"left processes running: {left} (exit {done.returncode}, {time.monotonic() - start:.0f} s)"
    if "Traceback" in output:
        tally(label, "failed")
        return f"traceback shown: {output[-800:]}"
    if done.returncode == 0:
        tally(label, "accepted")
        return readable(bag)
    tally(label, "refused")
    return refusal_problem(kind, bag, output)


@pytest.fixture(scope="module")
def mutant_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("mutants")


def test_every_mutant_is_refused_naming_file_and_offset_or_recovered(mutant_dir, capsys):
    failures = []
    for i, kind, sample, seed in mutants():
        bag = make(kind, sample, mutant_dir / f"m{i:03d}_{kind}", random.Random(seed))
        checks = [("play (check)", lambda: check_play(kind, bag))]
        if i % PLAY_CLI_EVERY == 0:
            checks.append(("play (CLI)", lambda: run_cli(["pbd-grasp", "play", str(bag), "--rate", "100"],
                                                         PLAY_LIMIT_S, "play (CLI)", kind, bag, bag)))
        checks.append(("recover", lambda: run_recover(kind, bag)))
        for command, check in checks:
            problem = check()
            if problem:
                failures.append(f"{bag.name} ({sample.name}, {command}): {problem}")
    print_tally(capsys)
    assert not failures, f"{len(failures)} failures:\n" + "\n".join(failures)


def test_replay_refuses_mutants_at_once_without_orphans(mutant_dir, capsys, ros_env):
    rng = random.Random(SEED + 1)
    picked = rng.sample(mutants(), N_REPLAY)
    failures = []
    for i, kind, sample, seed in picked:
        bag = make(kind, sample, mutant_dir / f"r{i:03d}_{kind}", random.Random(seed))
        out = mutant_dir / f"r{i:03d}_out"
        problem = run_cli(["pbd-grasp", "replay", str(bag), "--out", str(out)], REPLAY_LIMIT_S, "replay", kind,
                          bag, out)
        if problem:
            failures.append(f"{bag.name} ({sample.name}, replay): {problem}")
    print_tally(capsys)
    assert not failures, f"{len(failures)} failures:\n" + "\n".join(failures)
