"""`pbd-grasp evaluate <experiment>`: the paper's pose-error experiments (section 5.2).

Each experiment learns what it needs (resumably, into the grasp-experience database), runs its
trials and writes CSV + PNG + a markdown table with the paper's numbers beside ours.
"""
from __future__ import annotations

import json
import sys

import pbd_grasp.experiments as experiments_package
from pbd_grasp.cli import package_modules


def register(subparsers) -> None:
    parser = subparsers.add_parser("evaluate", help="run one of the paper's experiments",
                                   description=__doc__)
    inner = parser.add_subparsers(dest="experiment", metavar="EXPERIMENT")
    for module in package_modules(experiments_package):
        if not hasattr(module, "NAME"):
            continue  # shared helpers, not an experiment
        doc = (module.__doc__ or module.NAME).strip().splitlines()[0]
        sub = inner.add_parser(module.NAME, help=doc, description=module.__doc__)
        sub.add_argument("--json", action="store_true", help="print the result as one JSON object")
        module.add_arguments(sub)
        sub.set_defaults(func=run, experiment_module=module)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


def run(args) -> int:
    try:
        result = args.experiment_module.run(args)
    except ValueError as exc:  # a bad option or data file: say what is wrong, no traceback
        print(f"pbd-grasp evaluate {args.experiment}: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        print(result["table"])
        print("wrote " + ", ".join(result[k] for k in ("csv", "png", "markdown") if result.get(k)))
    for failure in result.get("failures", []):  # parts that failed while the rest was written
        print(f"pbd-grasp evaluate {args.experiment}: failed: {failure}", file=sys.stderr)
    return 1 if result.get("failures") else 0
