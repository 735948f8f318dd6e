"""Grasp recognition and object recognition accuracies (paper section 5.3) beside the paper's.

The paper quotes, from its earlier work, "the object recognition rate for only five objects is
around 100%, and the grasp recognition ratio is about 96% for ten grasp types". Here the two are
measured by the benchmarks' own functions (pbd_grasp.bench.classifier: the shipped classifier on
held-out simulated demonstrators, streamed through the live segmenter; pbd_grasp.bench.rfch: the RFCH
recognizer on freshly rendered random scenes), with smaller settings than the benchmarks' defaults
(`--demonstrators`, `--scenes`) so that `evaluate all` keeps its time budget.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from pbd_grasp.experiments import common
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import safefile

NAME = "recognition"
PAPER_GRASP = 0.96
PAPER_OBJECT = 1.00


def add_arguments(p) -> None:
    p.add_argument("--out", type=_args.out_dir, default="out/evaluate", help="folder for the CSV, PNG and markdown")
    p.add_argument("--demonstrators", type=_args.count(1, 10_000), default=10,
                   help="held-out demonstrators for the grasp classifier (x 10 grasp types x --trials)")
    p.add_argument("--trials", type=_args.count(1, 1000), default=3, help="demonstrations per type and person")
    p.add_argument("--scenes", type=_args.count(1, 100_000), default=10, help="random scenes for object recognition")
    p.add_argument("--seed", type=_args.seed, default=1, help="seed of the test demonstrations and scenes")


def measure(args) -> dict:
    """Run both benchmarks; their result dicts under 'grasp' and 'object'."""
    from pbd_grasp.bench import classifier, rfch
    from pbd_grasp.grasp_recognition import models

    out = Path(args.out)
    grasp = classifier.run(argparse.Namespace(
        test_demonstrators=args.demonstrators, trials=args.trials, seed=args.seed, model=None, scales="",
        classifier=[models.DEFAULT_CLASSIFIER],  # the paper's figure is the shipped model's
        sweep_train_demonstrators=1, sweep_test_demonstrators=1, sweep_trials=1,
        png=str(out / f"{NAME}_confusion.png")))
    objects = rfch.run(argparse.Namespace(scenes=args.scenes, seed=args.seed + 1233, model=None, variant="primitive",
                                          repeats=1, min_visible=0.5, threads=1))
    return {"grasp": grasp, "object": objects}


def run(args) -> dict:
    measured = measure(args)
    g, o = measured["grasp"], measured["object"]
    n_demos = g["held_out"]["demonstrations"]
    table = [["grasp recognition (ten types)", f"~{100 * PAPER_GRASP:.0f} %", f"{100 * g['accuracy']:.1f} %",
              f"{n_demos} demonstrations of {args.demonstrators} held-out demonstrators"],
             ["object recognition (five objects)", f"~{100 * PAPER_OBJECT:.0f} %",
              f"{100 * o['recognition_rate']:.1f} %",
              f"{o['objects_present']} objects in {o['scenes']} rendered scenes (at least half visible)"],
             ["which object moved", "-", f"{100 * (o['which_moved_accuracy'] or 0):.0f} %",
              f"{o['which_moved_pairs']} before/after pairs"]]
    header = ["measure", "paper", "ours", "on"]
    md = ("# Grasp and object recognition (section 5.3)\n\n"
          + common.markdown_table(header, table)
          + "\nPaper: object recognition around 100 % for five objects, grasp recognition about 96 % for ten "
            "grasp types (both from its earlier work).\n")
    rows = [[r[0], r[1], r[2], r[3]] for r in table]
    out = Path(args.out)
    csv_path = common.write_csv(out / f"{NAME}.csv", header, rows)
    md_path = out / f"{NAME}.md"
    safefile.write(md_path, md, root=out)
    return {"csv": str(csv_path), "markdown": str(md_path), "png": g.get("confusion_png", ""), "table": md,
            "grasp_accuracy": g["accuracy"], "object_accuracy": o["recognition_rate"],
            "which_moved_accuracy": o["which_moved_accuracy"]}
