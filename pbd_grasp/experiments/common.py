"""What every experiment shares: learn (resumably) and retrieve the best approach, re-run it under
pose errors as sweep jobs, and write CSV + PNG + markdown."""
from __future__ import annotations

import csv
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import safefile
from pbd_grasp.learning import sweep
from pbd_grasp.parameters import load_node_params
from pbd_grasp.planning import approaches, experience
from pbd_grasp.planning.mapping import GraspScheme
from pbd_grasp.vocabulary import FORCE_CLOSURE, Approach, TablePose


def add_common_arguments(p) -> None:
    """Options every experiment takes."""
    p.add_argument("--db", type=_args.sqlite_db,
                   help="grasp-experience SQLite file (default: experience.default_db_path())")
    p.add_argument("--out", type=_args.out_dir, default="out/evaluate", help="folder for the CSV, PNG and markdown")
    _args.add_executor_arguments(p)
    p.add_argument("--grid", type=_args.count(1, 1000), nargs=3, metavar=("N_THETA", "N_PHI", "N_PSI"),
                   help="learning grid (default config/experience.yaml: 9 17 9)")
    p.add_argument("--seed", type=_args.seed, help="seed (default from config/experience.yaml)")
    p.add_argument("--mapping", type=_args.in_file, help="grasp-mapping YAML (default config/grasp_mapping.yaml)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")


class Context:
    """The settings, database and executor options of one experiment run."""

    def __init__(self, args) -> None:
        self.settings = load_node_params("experience")
        if args.seed is not None:
            self.settings["seed"] = args.seed
        if args.grid:
            self.settings["n_theta"], self.settings["n_phi"], self.settings["n_psi"] = args.grid
        self.db = Path(args.db) if args.db else experience.default_db_path()
        self.out = Path(args.out)
        self.workers = args.workers
        self.scheduler = args.scheduler
        self.progress = not args.no_progress
        self.mapping = args.mapping

    def scheme(self, grasp: str) -> GraspScheme:
        """The execution scheme of a Barrett grasp from this run's grasp mapping."""
        return sweep.barrett_scheme(grasp, self.mapping)

    def run(self, jobs: list[sweep.GraspJob], desc: str) -> dict[str, list]:
        """Run `jobs` (resumably) and return their database rows by job key."""
        sweep.run_sweep(jobs, self.db, workers=self.workers, scheduler=self.scheduler, progress=self.progress,
                        desc=desc)
        conn = experience.connect(self.db)
        try:
            return experience.rows_of_jobs(conn, [j.key for j in jobs])
        finally:
            conn.close()

    def learn_jobs(self, object_name: str, grasp: str, variant: str, mode: str, sim: tuple = (),
                   scheme: GraspScheme | None = None, purpose: str = experience.LEARN) -> list[sweep.GraspJob]:
        """The learning jobs of (object, grasp) on `variant` in `mode` over the configured grid, with
        simulator overrides `sim` (of the defaults: GraspJob.sim) and, for an ablation, another execution `scheme`
        and `purpose` (rows that are not 'learn' never count as learned grasps)."""
        s = self.settings
        jobs = sweep.learn_jobs(object_name, grasp, mode, variant, approaches.configured_grid(s), s, self.mapping,
                                sim=sim)
        if scheme is not None or purpose != experience.LEARN:
            jobs = [replace(j, scheme=scheme or j.scheme, purpose=purpose) for j in jobs]
        return jobs

    def learn(self, object_name: str, grasp: str, variant: str, mode: str, sim: tuple = (),
              robust: bool = False) -> dict | None:
        """Learn (object, grasp) on `variant` in `mode` over the configured grid (skipping what the
        database already has) with simulator overrides `sim` and return `experience.best_approach`
        of it (robust: by quality x robustness once trials exist), None when no approach of the grid
        reached force closure."""
        jobs = self.learn_jobs(object_name, grasp, variant, mode, sim)
        self.run(jobs, f"learn {object_name}/{grasp}/{variant}/{mode}{sim_label(sim)}")
        return experience.best_approach(self.db, object_name, grasp, variant, mode, robust=robust,
                                        sim_params=experience.sim_params_text(jobs[0].settings))

    def trials(self, best: dict, object_name: str, grasp: str, variant: str, mode: str,
               errors: list[TablePose], purpose: str, object_pose: TablePose | None = None,
               sim: tuple = ()) -> list[sweep.GraspJob]:
        """Jobs re-running the learned `best` approach once per pose error, on `variant`, with
        simulator overrides `sim`."""
        approach = Approach(best["theta"], best["phi"], best["psi"], best["standoff"])
        pose = object_pose or TablePose(*(float(v) for v in self.settings["object_pose"]))
        retractions = (best["retraction"],) if best["retraction"] > 0 else ()
        base = sweep.GraspJob(object_name, variant, mode, approach, self.scheme(grasp),
                              retractions, pose, purpose=purpose, source_id=best["source_id"], sim=sim)
        return [replace(base, error=e, seed=sweep.job_seed(self.settings["seed"], purpose, i, e))
                for i, e in enumerate(errors)]


def sim_label(sim: tuple) -> str:
    """' (name=value, ...)' for simulator overrides, '' for the defaults (progress bars, tables)."""
    return f" ({', '.join(f'{k}={v}' for k, v in sim)})" if sim else ""


NOT_LEARNED = "no force closure learned"


def random_planar_errors(distance_m: float, n: int, rng: np.random.Generator) -> list[TablePose]:
    """n position errors of length `distance_m` [m] in uniformly random directions on the table."""
    angles = rng.uniform(0.0, 2 * math.pi, n)
    return [TablePose(distance_m * math.cos(a), distance_m * math.sin(a), 0.0) for a in angles]


def success(rows: list) -> bool:
    """A grasp is successful if it results in force closure (paper section 5.2)."""
    return bool(rows) and rows[-1]["outcome"] == FORCE_CLOSURE


def figure(**kwargs):
    """A matplotlib Figure (imported here: the experiments' command-line help stays light)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def write_csv(path: Path, header: list[str], rows: list[list]) -> Path:
    """Write one CSV file (folders created); returns its path."""
    def lines(f) -> None:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)
    return safefile.text(path, lines)


def markdown_table(header: list[str], rows: list[list]) -> str:
    """A GitHub markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_outputs(ctx: Context, name: str, header: list[str], rows: list[list], markdown: str,
                  figure) -> dict:
    """Write <out>/<name>.csv, .md and .png (a matplotlib.figure.Figure); returns the paths and
    the markdown."""
    csv_path = write_csv(ctx.out / f"{name}.csv", header, rows)
    md_path = ctx.out / f"{name}.md"
    safefile.write(md_path, markdown, root=ctx.out)
    png_path = safefile.figure(figure, ctx.out / f"{name}.png", root=ctx.out, dpi=110, bbox_inches="tight")
    return {"csv": str(csv_path), "markdown": str(md_path), "png": str(png_path),
            "table": markdown}
