"""The `pbd-grasp` command: one verb per module of this package.

A verb module `pbd_grasp/cli/<name>.py` defines `register(subparsers)`, which adds the parser of
verb `<name>` with '_' as '-' (its `help=` a string literal) and sets `func=run` (`run(args) -> int`,
the exit code). Modules are found by name, so adding a verb edits no list here. Only the verb that
is run is imported: the others appear in `pbd-grasp --help` with the help line read from their
source (no import of numpy and the rest for a list of verbs). Verb, benchmark and experiment modules
import rclpy, MuJoCo, OpenCV and matplotlib inside `run` only, so that `<verb> --help` is quick too.
SIGTERM and SIGHUP end a verb like Ctrl-C: whatever it started is stopped on the way out, and the
exit code is 128 + the signal's number.
"""
from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import pkgutil
import signal
import sys
from pathlib import Path

EVERY_VERB = "*"  # build_parser(EVERY_VERB): every verb's whole parser (the reference, the tests)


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


def verb_modules() -> dict[str, str]:
    """Verb name -> module name of each public module of this package (`best_grasps` -> `best-grasps`)."""
    return {info.name.replace("_", "-"): f"{__name__}.{info.name}"
            for info in sorted(pkgutil.iter_modules(sys.modules[__name__].__path__), key=lambda i: i.name)
            if not info.name.startswith("_")}


def help_line(verb: str, module_name: str) -> str:
    """The `help=` literal of the `add_parser(verb, ...)` call in the verb module's source, unimported."""
    source = Path(importlib.util.find_spec(module_name).origin).read_text(encoding="utf-8")
    for node in ast.walk(ast.parse(source)):
        if (isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "add_parser" and node.args
                and isinstance(node.args[0], ast.Constant) and node.args[0].value == verb):
            for keyword in node.keywords:
                if keyword.arg == "help" and isinstance(keyword.value, ast.Constant):
                    return keyword.value.value
    raise LookupError(f"{module_name} has no add_parser({verb!r}, help='...') with a literal help")


def build_parser(verb: str | None = EVERY_VERB) -> argparse.ArgumentParser:
    """The top-level parser: `verb`'s module imported and registered (every verb's for EVERY_VERB),
    each other verb a parser of its help line only (enough for `pbd-grasp --help` and its choices)."""
    parser = argparse.ArgumentParser(
        prog="pbd-grasp",
        description="Programming-by-Demonstration grasping cell: demos, learning, evaluation, benchmarks.",
    )
    subparsers = parser.add_subparsers(dest="verb", metavar="VERB")
    for name, module_name in verb_modules().items():
        if verb in (name, EVERY_VERB):
            importlib.import_module(module_name).register(subparsers)
        else:
            subparsers.add_parser(name, help=help_line(name, module_name))
    return parser


def _verb_in(argv: list[str]) -> str | None:
    """The verb a command line names: its first word not starting with '-' (the top level has only -h)."""
    return next((word for word in argv if not word.startswith("-")), None)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `pbd-grasp` console script."""
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(_verb_in(argv))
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
    from pbd_grasp.learning.cluster import ClusterError
    from pbd_grasp.planning.experience import DatabaseRefused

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
