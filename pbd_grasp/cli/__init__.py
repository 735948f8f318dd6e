"""The `pbd-grasp` command: one verb per module of this package.

A verb module defines `register(subparsers)`, which adds its parser and sets `func=run`
(`run(args) -> int`, the exit code). Modules are found by name, so adding a verb edits no list here.
Verb, benchmark and experiment modules import only light modules at their top (rclpy, MuJoCo,
OpenCV and matplotlib inside `run`), so that `--help` is quick. SIGTERM and SIGHUP end a verb like
Ctrl-C: whatever it started is stopped on the way out, and the exit code is 128 + the signal's number.
"""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import signal
import sys

from pbd_grasp.learning.cluster import ClusterError
from pbd_grasp.planning.experience import DatabaseRefused


class Stopped(BaseException):
    """Raised in the main thread by SIGTERM or SIGHUP (like KeyboardInterrupt for SIGINT)."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def _stop(signum, frame) -> None:
    # Once: a second signal while the first unwinds (stopping node processes) must not cut that short.
    for sig in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT):
        signal.signal(sig, signal.SIG_IGN)
    raise Stopped(signum)


def package_modules(package) -> list:
    """Every public module of `package` (names not starting with '_'), imported, sorted by name.

    How the CLI finds its verbs, benchmarks and experiments without a central list.
    """
    names = sorted(info.name for info in pkgutil.iter_modules(package.__path__)
                   if not info.name.startswith("_"))
    return [importlib.import_module(f"{package.__name__}.{name}") for name in names]


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every verb module of `pbd_grasp.cli` registered."""
    parser = argparse.ArgumentParser(
        prog="pbd-grasp",
        description="Programming-by-Demonstration grasping cell: demos, learning, evaluation, benchmarks.",
    )
    subparsers = parser.add_subparsers(dest="verb", metavar="VERB")
    for module in package_modules(sys.modules[__name__]):
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `pbd-grasp` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    check = getattr(args, "check", None)
    if check is not None:  # what the argument types alone cannot check (e.g. a pose on the table)
        try:
            check(args)
        except ValueError as exc:
            parser.exit(2, f"pbd-grasp {args.verb}: error: {exc}\n")
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _stop)
    try:
        return int(args.func(args) or 0)
    except ClusterError as exc:  # no Dask scheduler or workers, or the scheduler lost: its message says which
        print(f"pbd-grasp {args.verb}: {exc}", file=sys.stderr)
        return 1
    except DatabaseRefused as exc:  # a database file that is not ours to use: unchanged, its message says why
        print(f"pbd-grasp {args.verb}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pbd-grasp: interrupted (SIGINT); everything it started is stopped", file=sys.stderr)
        return 130
    except Stopped as stop:
        print(f"pbd-grasp: stopped by {stop}; everything it started is stopped", file=sys.stderr)
        return 128 + stop.signum
