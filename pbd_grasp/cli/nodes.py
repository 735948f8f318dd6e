"""`pbd-grasp nodes NODE...`: run some of the cell's nodes on this host until Ctrl-C (a cell over hosts).

Starts the named node executables (or a side: robot = hand_sim hybrid_controller, teacher = glove
grasp_classifier object_recognizer grasp_mapper), each with its config/<node>.yaml, in ROS_DOMAIN_ID
(--domain-id, else the environment's) with the environment's discovery settings, and keeps them running.
On the other host, `pbd-grasp demo --external ...` or `pbd-grasp grasp --external ...` (the old name:
--remote) on the same domain starts the rest and drives the cell. Exit code 130 / 143 when stopped by
Ctrl-C / SIGTERM (the nodes with it), 2 when nodes of these names already run on the domain or do not
come up, 3 when a node died (named, with its last log lines).
"""
from __future__ import annotations

import sys
from pathlib import Path

from pbd_grasp.graph.processes import CELL_NODES, COMPOSE, COMPOSE_HELP, SIDES
from pbd_grasp.infra import argtypes as _args


def register(subparsers) -> None:
    p = subparsers.add_parser("nodes", help="run some of the cell's nodes here for a cell over several hosts",
                              description=__doc__)
    p.add_argument("nodes", nargs="+", choices=CELL_NODES + tuple(SIDES), metavar="NODE",
                   help=f"node or side: {', '.join(CELL_NODES + tuple(SIDES))}")
    p.add_argument("--domain-id", type=_args.domain_id, help="ROS_DOMAIN_ID (default: the environment's, else 0)")
    p.add_argument("--logs", type=_args.out_dir, default=Path("out/nodes"), help="folder for the node logs")
    p.add_argument("--namespace", type=_args.ros_namespace, default="/",
                   help="ROS namespace of the nodes (default /; the commander and `demo --namespace` use the same)")
    p.add_argument("--compose", choices=tuple(COMPOSE), default="none",
                   help=COMPOSE_HELP)
    p.set_defaults(func=run)


def run(args) -> int:
    from pbd_grasp.graph.nodes import serve
    from pbd_grasp.graph.processes import NodeDied, expand_nodes

    try:
        serve(expand_nodes(args.nodes), args.logs, args.domain_id,
              progress=lambda line: print(line, file=sys.stderr, flush=True), namespace=args.namespace,
              compose=args.compose)
    except NodeDied as exc:
        print(f"pbd-grasp nodes: {exc}", file=sys.stderr)
        return 3
    except (TimeoutError, RuntimeError) as exc:  # GraphTimeout, CellRunning
        print(f"pbd-grasp nodes: {exc}", file=sys.stderr)
        return 2
    return 0  # not reached: serve() returns only by an exception
