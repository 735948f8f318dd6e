"""`pbd-grasp best-grasps --bag DIR`: show the learned best grasps of the sweeps.

Reads the best force-closure grasps per object and Barrett grasp from the grasp-experience database
(by quality; `pbd-grasp learn` fills it), re-simulates each to its final state and writes a small bag
of /scene/markers, one grasp per second (hand, object, contacts with their forces, approach, label):
open it in Foxglove with config/foxglove_layout.json, or render one with `pbd-grasp view DIR --time T`.
"""
from __future__ import annotations

from pathlib import Path

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.vocabulary import BARRETT_GRASPS, MODES, OBJECTS, VARIANTS


def register(subparsers) -> None:
    p = subparsers.add_parser("best-grasps", help="write a bag of the learned best grasps to browse",
                              description=__doc__)
    p.add_argument("--bag", type=_args.new_dir, required=True, help="bag folder to create")
    p.add_argument("--objects", nargs="+", choices=OBJECTS, default=list(OBJECTS))
    p.add_argument("--grasps", nargs="+", choices=BARRETT_GRASPS, default=list(BARRETT_GRASPS))
    p.add_argument("--top", type=_args.count(1, 1000), default=3, help="best grasps per object and grasp")
    p.add_argument("--variant", choices=VARIANTS, help="learned on this object model (default: any)")
    p.add_argument("--mode", choices=MODES, help="learned in this mode (default: any)")
    p.add_argument("--db", type=_args.sqlite_db, help="SQLite file (default: experience.default_db_path())")
    p.set_defaults(func=run)


def run(args) -> int:
    from pbd_grasp.planning import experience
    from pbd_grasp.viz.grasp_bag import best_grasps, grasp_markers, write_grasp_bag

    db = args.db or experience.default_db_path()
    if not Path(db).is_file():
        print(f"pbd-grasp best-grasps: no grasp-experience database {db} (run pbd-grasp learn)")
        return 1
    rows = best_grasps(db, args.objects, args.grasps, args.top, args.variant, args.mode)
    frames = [f for f in (grasp_markers(row) for row in rows) if f]
    if not frames:
        print(f"pbd-grasp best-grasps: {db} has no learned force-closure grasp of {args.objects} / {args.grasps}")
        return 1
    write_grasp_bag(args.bag, frames)
    print(f"{args.bag}: {len(frames)} grasps on /scene/markers, one per second")
    return 0
