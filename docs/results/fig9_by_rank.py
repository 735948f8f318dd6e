"""Paper Fig. 9 protocol for the n-th best approach of the dynamic rice-box fingertip sweep.

`pbd-grasp evaluate position` always re-runs the single best approach. This script (used for
docs/RESULTS.md, "Position error") runs the same protocol (50 random directions at each of 0-4 cm,
seed 0) for other ranks of the learned dynamic two-finger-thumb grasps, in dynamic and kinematic
mode, with 2 worker processes, into a throw-away database. The paper's Fig. 9 uses the grasp of its
Fig. 6c, the third best.

Usage: python docs/results/fig9_by_rank.py --db DB [--ranks 1 3]
(DB: the database `pbd-grasp learn --object rice_box --grasp two_finger_thumb --mode dynamic` wrote.)
"""
from __future__ import annotations

import argparse
import math
import sqlite3
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from pbd_grasp import experience, sweep
from pbd_grasp.experiments.common import random_planar_errors
from pbd_grasp.vocabulary import FORCE_CLOSURE, Approach, TablePose

DISTANCES_CM = (0, 1, 2, 3, 4)
TRIALS = 50


def learned(db: str, count: int) -> list[tuple]:
    """The `count` best learned dynamic FC rows: (theta, phi, psi [rad], standoff, retraction [m],
    quality, id), best first."""
    with sqlite3.connect(db) as conn:
        return conn.execute(
            "select theta_rad, phi_rad, psi_rad, standoff_m, retraction_m, quality, id from attempts "
            "where purpose = 'learn' and mode = 'dynamic' and object = 'rice_box' and variant = 'detailed' "
            "and grasp = 'two_finger_thumb' and outcome = ? order by quality desc limit ?",
            (FORCE_CLOSURE, count)).fetchall()


def success_rates(row: tuple, mode: str) -> dict[int, float]:
    """Force-closure share per error distance [cm] of one learned approach in `mode`."""
    base = sweep.GraspJob("rice_box", "detailed", mode, Approach(*row[:4]),
                          sweep.barrett_scheme("two_finger_thumb"), (row[4],), TablePose(0.0, 0.0, 0.0),
                          purpose="fig9_by_rank")
    rng = np.random.default_rng(0)
    jobs = [(d, replace(base, error=e, seed=i)) for d in DISTANCES_CM
            for i, e in enumerate(random_planar_errors(d / 100, TRIALS, rng))]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "trials.sqlite"
        sweep.run_sweep([j for _, j in jobs], path, workers=2, progress=False)
        conn = experience.connect(path)
        rows = experience.rows_of_jobs(conn, [j.key for _, j in jobs])
        conn.close()
    return {d: sum(rows[j.key][-1]["outcome"] == FORCE_CLOSURE for dd, j in jobs if dd == d) / TRIALS
            for d in DISTANCES_CM}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", required=True)
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 3])
    args = parser.parse_args()
    rows = learned(args.db, max(args.ranks))
    for rank in args.ranks:
        row = rows[rank - 1]
        print(f"rank {rank}: id {row[6]}, quality {row[5]:.3f}, theta {math.degrees(row[0]):.1f}, "
              f"phi {math.degrees(row[1]):.1f}, psi {math.degrees(row[2]):.1f} deg")
        for mode in (sweep.DYNAMIC, sweep.KINEMATIC):
            rates = success_rates(row, mode)
            print(f"  {mode:9s} " + "  ".join(f"{d} cm {100 * r:.0f} %" for d, r in rates.items()),
                  flush=True)


if __name__ == "__main__":
    main()
