"""`pbd-grasp recover BAG`: make a bag whose recording was killed, or whose files are damaged, readable again.

Every .mcap file is checked; a damaged one is rewritten from all of its intact chunks (damaged
chunks are skipped and their byte ranges printed; originals kept as `<file>.damaged`);
metadata.yaml is rebuilt. Like `mcap recover` + `ros2 bag reindex`. Exit 0 when the bag is
readable, 1 when it could not be recovered (the reason is printed; a disk without room for the
repair is refused before anything is written).
"""
from __future__ import annotations

import sys

from pbd_grasp.bag import RecoverError, recover


def register(subparsers) -> None:
    parser = subparsers.add_parser("recover", help="rebuild a killed or damaged recording's files and metadata.yaml",
                                   description=__doc__)
    parser.add_argument("bag", help="bag folder")
    parser.set_defaults(func=run)


def run(args) -> int:
    """Recover and print what was kept and what was skipped; 1 if it could not be recovered."""
    try:
        report = recover(args.bag)
    except RecoverError as exc:
        print(f"pbd-grasp recover: {exc}", file=sys.stderr)
        return 1
    for name, error in report.damaged.items():
        print(f"rewrote {name} from its intact chunks: {error}")
        for skipped in report.skipped.get(name, []):
            print(f"  skipped {skipped}")
    counts = ", ".join(f"{t}: {n}" for t, n in sorted(report.topic_counts.items()))
    print(f"{args.bag}: {report.message_count} messages ({counts}); metadata.yaml rebuilt")
    return 0
