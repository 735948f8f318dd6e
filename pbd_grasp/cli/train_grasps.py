"""`pbd-grasp train-grasps`: train a grasp classifier model (`--classifier`, default logistic; the
installed ones are entry points of group pbd_grasp.grasp_classifiers) on generated demonstrations and
save it (default: its file in the package's models/grasp_classifier/)."""
from __future__ import annotations

import json

from pbd_grasp.grasp_recognition import TRAIN_DEMONSTRATORS, TRAIN_SEED, TRAIN_TRIALS
from pbd_grasp.grasp_recognition.models import add_classifier_argument
from pbd_grasp.infra import argtypes as _args


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "train-grasps", help="train the grasp classifier (writes models/grasp_classifier/model.npz)",
        description=__doc__)
    add_classifier_argument(parser)
    parser.add_argument("--demonstrators", type=_args.count(1, 10_000), default=TRAIN_DEMONSTRATORS,
                        help="training demonstrators 0..N-1 (default %(default)s)")
    parser.add_argument("--trials", type=_args.count(1, 1000), default=TRAIN_TRIALS,
                        help="demonstrations per grasp type and demonstrator (default %(default)s)")
    parser.add_argument("--seed", type=_args.seed, default=TRAIN_SEED, help="seed of the demonstration plan")
    parser.add_argument("--scale", type=_args.number(0.0, 10.0), default=1.0, help="demonstrator variability scale")
    parser.add_argument("--output", type=_args.out_file, default=None, help="model file (default: the package model)")
    parser.set_defaults(func=run)


def run(args) -> int:
    from pbd_grasp.glove.demonstrator import Variability
    from pbd_grasp.grasp_recognition.models import model_path
    from pbd_grasp.grasp_recognition.segmentation import SegmenterConfig
    from pbd_grasp.grasp_recognition.training import train_model

    if args.demonstrators < 1 or args.trials < 1:
        print("train-grasps: --demonstrators and --trials must be >= 1")
        return 2
    model, summary = train_model(Variability.default().scaled(args.scale), SegmenterConfig.default(),
                                 args.demonstrators, args.trials, args.seed, args.classifier)
    path = model.save(args.output or model_path(args.classifier))
    print(json.dumps(dict(summary, model=str(path), variability_scale=args.scale), indent=2))
    return 0
