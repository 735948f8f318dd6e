"""The steps of `evaluate all` by name (as the report and the verdicts refer to them) and the readers of
their CSV files."""
from __future__ import annotations

import csv
import math
from pathlib import Path

# The step names of pbd_grasp.experiments.all.steps.
COUNTS, FIG9, FIG8, FIG9_PICK = ("section 5.1 counts", "Fig. 9 over the top approaches", "Fig. 8 (kinematic)",
                                 "Fig. 9 (dynamic, quality x robustness)")
FIG10, FIG10_RE, TABLE1, TRAINING = ("Fig. 10 (hand placed once)", "Fig. 10 (hand re-approaches)", "Table 1 (rotation)",
                                     "primitive vs detailed training")
BREAKAWAY, RECOGNITION, FIGURES = "breakaway on and off", "grasp and object recognition", "Figs. 6 and 7, best grasps"
COUNTS_JOINT, FIG9_HELDOUT, TABLE1_SPREAD, DYNAMICS = ("section 5.1 joint study", "Fig. 9 on held-out trials",
                                                       "Table 1 with its spread", "Figs. 7, 2 and 6 measured")
# The random streams of each step (S = the sweep seed of config/experience.yaml or --seed; job_seed hashes
# S with the named parts, pbd_grasp.learning.sweep.job_seed).
SEEDS = {COUNTS: "none (grids; the simulation is deterministic)",
         FIG9: "directions job_seed(S, 'position_error', rice_box, two_finger_thumb, dynamic)",
         FIG8: "directions job_seed(S, 'position_error', object, grasp, kinematic) per case",
         FIG9_PICK: "as Fig. 9 (its trials are re-used)", FIG10: "none (grid)", FIG10_RE: "none (grid)",
         TABLE1: "none (1-deg steps)",
         TRAINING: "directions job_seed(S, 'training_transfer', object, grasp, kinematic)",
         BREAKAWAY: "as Fig. 9, per coupling model", RECOGNITION: "the recognition benchmarks' (S)",
         FIGURES: "none", COUNTS_JOINT: "none (grids and rules)",
         FIG9_HELDOUT: "training: as Fig. 9 (both modes); held-out: job_seed(S, 'fig9_heldout', rice_box, "
                       "two_finger_thumb, distance) per distance, never used for a choice",
         TABLE1_SPREAD: "none (1-deg steps)", DYNAMICS: "none (one episode per setting)"}


def read_csv(path) -> list[dict]:
    """Rows of a CSV file as dicts ([] when there is none)."""
    path = Path(path) if path else None
    if not path or not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def rates_by_case(rows: list[dict]) -> dict[tuple, dict[float, float]]:
    """Success rate by distance [cm] for each (object, grasp, trained_on) of a position/training CSV."""
    out: dict[tuple, dict[float, float]] = {}
    for r in rows:
        case = (r["object"], r["grasp"], r["trained_on"])
        out.setdefault(case, {})[float(r["distance_cm"])] = float(r["success_rate"])
    return out


def moved_mean(rates: dict[float, float]) -> float:
    """Mean success over the non-zero distances."""
    values = [v for d, v in rates.items() if d > 0]
    return sum(values) / len(values) if values else math.nan
