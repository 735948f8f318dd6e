"""`pbd-grasp train-vision`: train the RFCH object recognizer from rendered views and store it."""
from __future__ import annotations

import time

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra.resources import share_path
from pbd_grasp.parameters import load_node_params, schema_of


def register(subparsers) -> None:
    parser = subparsers.add_parser("train-vision", help="train the RFCH object recognizer (renders the scene)")
    parser.add_argument("--output", type=_args.out_file, default=None,
                        help="model file (default: the node's model_file below the share folder)")
    parser.add_argument("--config", type=_args.in_file, default=None,
                        help="training parameter YAML (default config/rfch_training.yaml)")
    parser.add_argument("--variant", default="primitive", choices=("primitive", "detailed"))
    parser.add_argument("--seed", type=_args.seed, default=0)
    parser.set_defaults(func=run)


def run(args) -> int:
    from pbd_grasp.vision.model import RfchParams
    from pbd_grasp.vision.scenes import SceneRenderer
    from pbd_grasp.vision.training import train, training_positions
    from pbd_grasp.vocabulary import OBJECTS

    values = load_node_params("rfch_training", args.config)
    params = RfchParams.from_dict(values)
    output = args.output or share_path(schema_of("object_recognizer").load()["model_file"])
    start = time.perf_counter()
    renderer = SceneRenderer(args.variant)
    positions = training_positions(values["workspace_x_m"], values["workspace_y_m"], params.training_grid)
    shapes = {name: renderer.shape_points(name) for name in OBJECTS}
    model = train(renderer.render, renderer.camera_model(), params, shapes, positions, seed=args.seed)
    model.save(output)
    print(f"trained {len(model.objects)} objects, {model.vocabulary.size} clusters in "
          f"{time.perf_counter() - start:.1f} s -> {output}")
    for obj in model.objects:
        face = "no top face (symmetric)" if obj.top_face is None else \
            f"top face at {obj.top_face.height_m:.3f} m, radius {obj.top_face.radius_m:.3f} m"
        print(f"  {obj.name}: window {obj.window_cells} cells, {len(obj.bins)} bins, {face}")
    return 0
