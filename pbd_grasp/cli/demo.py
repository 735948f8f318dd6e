"""`pbd-grasp demo`: the whole cell end to end (the README's main command)."""
from __future__ import annotations

import json
import sys
from dataclasses import asdict
from pathlib import Path

from pbd_grasp.control import registry
from pbd_grasp.glove.hand_model import GRASP_NAMES
from pbd_grasp.graph.processes import COMPOSE, COMPOSE_HELP
from pbd_grasp.graph.roles import ROLES, parse_roles
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.vocabulary import OBJECTS, VARIANTS

EXTERNAL_HELP = ("roles (the cell's node names: {roles}; or a side: robot, teacher) filled by nodes not started "
                 "here: your own node, or the cell's run elsewhere (`pbd-grasp nodes`, same ROS_DOMAIN_ID); "
                 "waits for the topics and services of the role's contract (docs/contracts.md), any node name")
REMOTE_HELP = "the old name of --external (accepted, warned about): NODE ... waited for by contract"


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "demo", help="run one whole demonstration -> robot grasp cycle and record it",
        description="Start every node as its own process, let the simulated teacher move an object, "
                    "recognize object, move and grasp, plan and execute the Barrett grasp at 1 kHz, "
                    "record every topic to an MCAP bag. Exit 0 only if the robot grasp reached force "
                    "closure. Defaults: config/demo.yaml.")
    parser.add_argument("--object", dest="object_name", choices=OBJECTS,
                        help="object the teacher moves (default rice_box)")
    parser.add_argument("--grasp", dest="grasp_type", choices=GRASP_NAMES,
                        help="human grasp type the teacher uses (default large_diameter)")
    parser.add_argument("--demonstrator", type=_args.seed, help="demonstrator index (hand size, calibration, style)")
    parser.add_argument("--seed", type=_args.seed, help="seed of the demonstration")
    parser.add_argument("--variant", choices=VARIANTS, help="object model the robot side simulates")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--realtime", action="store_true", help="pace the 1 kHz loop to the wall clock")
    mode.add_argument("--lockstep", action="store_true", help="run the 1 kHz loop as fast as it goes (default)")
    parser.add_argument("--external", action="append", default=[], metavar="ROLE[,ROLE]",
                        help=EXTERNAL_HELP.format(roles=", ".join(ROLES)))
    parser.add_argument("--remote", nargs="+", default=[], metavar="NODE", help=REMOTE_HELP)
    parser.add_argument("--domain-id", type=_args.domain_id,
                        help="ROS_DOMAIN_ID of the started nodes (default: a private random one with localhost "
                             "discovery, printed; with --external: the environment's ROS_DOMAIN_ID and "
                             "discovery); docs/exposure.md")
    parser.add_argument("--out", type=_args.out_dir, default=None, help="output folder (default out/demo-<time>)")
    parser.add_argument("--bridge", action="store_true",
                        help="also start foxglove_bridge: watch the cell live in the Foxglove app at "
                             "ws://localhost:8765 (config/foxglove_bridge.yaml, layout config/foxglove_layout.json)")
    parser.add_argument("--namespace", type=_args.ros_namespace, default="/",
                        help="ROS namespace of the whole cell (default /): cells in different namespaces share a "
                             "ROS_DOMAIN_ID; the bag holds this namespace's topics")
    parser.add_argument("--compose", choices=tuple(COMPOSE), default="none",
                        help=COMPOSE_HELP)
    parser.add_argument("--params-file", type=_args.in_file, metavar="YAML",
                        help="parameters of the started nodes over config/<node>.yaml: sections '<node>: "
                             "ros__parameters: {name: value}' (docs/parameters.md); refused naming a bad one")
    registry.add_law_argument(parser, "hybrid_controller (its parameter law)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(func=run, check=check)


def external_roles(args, verb: str, allowed=ROLES) -> tuple[str, ...]:
    """The roles of --external and of the old --remote (warned about on stderr), sides expanded."""
    if args.remote:
        print(f"pbd-grasp {verb}: warning: --remote is now --external (it waits for the roles' contracts, "
              f"docs/contracts.md, not for nodes of those names)", file=sys.stderr)
    return parse_roles([*args.external, *args.remote], allowed)


def check(args) -> None:
    """--external (and --remote): roles known, sides expanded; hand_sim's pacing is set where it runs."""
    args.external = external_roles(args, "demo")
    if args.realtime and "hand_sim" in args.external:
        raise ValueError("--realtime needs hand_sim here: start the external one with realtime:=true instead")
    args.params = {}
    if args.params_file:
        from pbd_grasp.graph.demo import BRIDGE, NODES, PER_RUN
        from pbd_grasp.parameters.overlay import load_overlay

        started = tuple(n for n in NODES if n not in args.external) + ((BRIDGE,) if args.bridge else ())
        args.params = load_overlay(args.params_file, started, PER_RUN)
    args.params = registry.law_overlay(args.law, args.external, args.params)


def run(args) -> int:
    import time

    from pbd_grasp.graph.demo import DemoOptions, run_demo
    from pbd_grasp.graph.processes import NodeDied

    out = args.out or Path("out") / time.strftime("demo-%Y%m%d-%H%M%S")
    progress = (lambda line: print(line, file=sys.stderr, flush=True)) if args.json else \
        (lambda line: print(line, flush=True))
    opts = DemoOptions(object_name=args.object_name, grasp_type=args.grasp_type, demonstrator=args.demonstrator,
                       seed=args.seed, realtime=args.realtime, out_dir=out, variant=args.variant, progress=progress,
                       alarm=lambda text: print(f"pbd-grasp demo: {text}", file=sys.stderr, flush=True),
                       bridge=args.bridge, external=args.external, params=args.params, domain_id=args.domain_id,
                       namespace=args.namespace, compose=args.compose)
    try:
        report = run_demo(opts)
    except NodeDied:  # already said when it was noticed (opts.alarm), before the nodes were stopped
        return 3
    except (RuntimeError, ValueError, FileExistsError, TimeoutError) as exc:
        print(f"pbd-grasp demo: {exc}", file=sys.stderr)
        return 2
    from pbd_grasp.viz.demo_outputs import write_outputs

    title = f"{report.object_name}: {report.barrett_grasp} grasp, {report.outcome.replace('_', ' ')}"
    outputs = write_outputs(Path(report.bag), out, report.plan_id, title, args.namespace)
    summary = asdict(report) | {"success": report.success, "outputs": outputs}
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    else:
        verdict = "force closure" if report.success else report.outcome + (f" ({report.grasp_message})"
                                                                           if report.grasp_message else "")
        print(f"demo: {verdict} in {report.wall_time_s:.1f} s wall")
        print(f"  bag:   {report.bag}")
        print("  plots: " + ", ".join(outputs[k] for k in ("grasp_log", "final_grasp") if k in outputs))
        print(f"  data:  {outputs['topic_counts']} (messages per topic), {out / 'logs'} (each node's output)")
    return 0 if report.success else 1
