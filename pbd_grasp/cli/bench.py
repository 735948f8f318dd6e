"""`pbd-grasp bench <what> --json`: run one benchmark module of `pbd_grasp.bench` and print its JSON.

A benchmark module defines `add_arguments(parser)` and `run(args) -> dict`; its docstring's first
line is the help text. Each goal is a key of the result with `<key>_goal` and `<key>_met` beside it;
every result gets a `host` block (the command, CPU, cores, UTC date, 1-min load average at start and
end) so that `pbd-grasp bench report` can put it in docs/BENCHMARKS.md's table.
"""
from __future__ import annotations

import json
import os
import sys
import time

import pbd_grasp.bench as bench_package
from pbd_grasp.cli import package_modules
from pbd_grasp.infra import procfs


def register(subparsers) -> None:
    parser = subparsers.add_parser("bench", help="run a benchmark and print one JSON object")
    inner = parser.add_subparsers(dest="what", metavar="WHAT")
    for module in package_modules(bench_package):
        name = module.__name__.rsplit(".", 1)[1]
        doc = (module.__doc__ or name).strip().splitlines()[0]
        sub = inner.add_parser(name, help=doc, description=module.__doc__)
        sub.add_argument("--json", action="store_true", help="print only the JSON object (no progress)")
        module.add_arguments(sub)
        sub.set_defaults(func=run, bench_module=module)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


def host(what: str) -> dict:
    """What the figures were measured on: the command as typed (without --json), CPU model, cores, UTC date."""
    command = " ".join(["pbd-grasp", *(a for a in sys.argv[1:] if a != "--json")])
    return {"bench": what, "command": command, "cpu": procfs.cpu_model(), "cores": os.cpu_count(),
            "date": time.strftime("%Y-%m-%d", time.gmtime()), "load_1min_start": round(os.getloadavg()[0], 2)}


def run(args) -> int:
    measured_on = host(args.what)
    result = args.bench_module.run(args)
    if getattr(args.bench_module, "MEASURES", True):  # `bench report` reads figures, measures none
        result["host"] = dict(measured_on, load_1min_end=round(os.getloadavg()[0], 2))
    print(json.dumps(result, indent=None if args.json else 2, sort_keys=True))
    return 0
