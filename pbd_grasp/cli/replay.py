"""`pbd-grasp replay <bag>`: replay a recorded demonstration into the recognition nodes."""
from __future__ import annotations

import json
import sys
from dataclasses import asdict
from pathlib import Path

from pbd_grasp.infra import argtypes as _args


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "replay", help="play a recorded demonstration into the recognizers and compare with the live run",
        description="Start object_recognizer, grasp_classifier and grasp_mapper, play the bag's glove, "
                    "tracker, camera and /demo/phase topics into them, and report the recognized object, "
                    "move and grasp beside the ones the live run recorded. Exit 0 when they agree.")
    parser.add_argument("bag", type=_args.in_dir, help="bag folder recorded by `pbd-grasp demo` or `make bags`")
    parser.add_argument("--rate", type=_args.rate, default=1.0, help="playback speed factor (0.5 .. 2 tested)")
    parser.add_argument("--out", type=_args.out_dir, default=Path("out/replay"), help="folder for the node logs")
    parser.add_argument("--namespace", type=_args.ros_namespace, default="/",
                        help="ROS namespace of the recognition nodes (default /); the bag may come from a cell in "
                             "any namespace")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.set_defaults(func=run)


def _xy(pose) -> str:
    return f"({pose[0]:+.3f}, {pose[1]:+.3f})"


def run(args) -> int:
    from pbd_grasp.bag import BagError, MetadataError
    from pbd_grasp.graph.processes import NodeDied
    from pbd_grasp.graph.replay import replay

    if args.rate <= 0:
        print(f"pbd-grasp replay: --rate must be > 0, got {args.rate}", file=sys.stderr)
        return 2
    try:
        report = replay(args.bag, args.out, args.rate, progress=lambda line: print(line, file=sys.stderr),
                        namespace=args.namespace)
    except (BagError, MetadataError, ValueError, FileNotFoundError, NodeDied, TimeoutError, RuntimeError) as exc:
        print(f"pbd-grasp replay: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(asdict(report) | {"success": report.success}, sort_keys=True))
    else:
        for label, seen in (("live run:", report.live), ("replayed:", report.replayed)):
            if seen:
                print(f"{label:10} the {seen.object_name} moved {_xy(seen.from_pose)} -> {_xy(seen.to_pose)} m, "
                      f"grasp {seen.grasp_type}")
        if report.replayed:
            print(f"{'':10} -> Barrett {report.barrett_grasp or '?'}")
        print("replay agrees with the live run" if report.success else "DIFFERENT: " + "; ".join(report.differences))
    return 0 if report.success else 1
