"""`pbd-grasp grasp`: one grasp by the two-process loop (hand_sim + hybrid_controller), like Fig. 6/7.
Exit code 0 on force closure, 1 when the grasp failed, 2 on a refusal or a timeout, 3 when a node died.

Starts both node executables (in a ROS domain of their own, printed), asks hand_sim to execute one
Barrett grasp on one object (place the hand on the approach, precision: retract, then 1 kHz lockstep
control for the duration), prints the GraspResult (outcome, epsilon_l1, volume_l1, the contact force,
sim and wall time) and the controller's verdict (its filtered pad force against the set-point). The
execution scheme (preshape, strategy, retractions, force set-point, gains) is the Barrett grasp's in
config/grasp_mapping.yaml; the command line overrides any of it.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from pbd_grasp.cli.demo import REMOTE_HELP, external_roles
from pbd_grasp.control import registry
from pbd_grasp.graph.processes import COMPOSE, COMPOSE_HELP, SIDES
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import BARRETT_GRASPS, FORCE_CLOSURE, OBJECTS, POWER, PRECISION, VARIANTS, TablePose


def register(subparsers) -> None:
    p = subparsers.add_parser("grasp", help="execute one grasp with hand_sim + hybrid_controller",
                              description=__doc__)
    p.add_argument("--object", default="rice_box", choices=OBJECTS)
    p.add_argument("--grasp", default="wrap", choices=BARRETT_GRASPS, help="Barrett grasp")
    p.add_argument("--variant", default="primitive", choices=VARIANTS)
    p.add_argument("--approach", type=_args.angle, nargs=3, metavar=("THETA", "PHI", "PSI"),
                   help="approach [rad] (default: the grasp mapping's default for the object)")
    p.add_argument("--standoff", type=_args.number(0.0, limits.MAX_STANDOFF_M, open_low=True),
                   help="palm start distance [m] (default: the mapping's)")
    p.add_argument("--pose", type=_args.angle, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "PHI"),
                   help="object pose on the table [m, m, rad]")
    p.add_argument("--preshape", type=_args.number(0.0, limits.SPREAD_RANGE_RAD[1]), nargs=4,
                   metavar=("SPREAD", "F1", "F2", "F3"), help="preshape [rad] (default: the mapping's)")
    p.add_argument("--retractions", type=_args.count(0, limits.MAX_RETRACTIONS),
                   help="precision: times d is retracted (default: mapping)")
    p.add_argument("--retraction-distance", type=_args.number(0.0, limits.MAX_RETRACTION_M),
                   help="precision: d [m] (default: mapping)")
    p.add_argument("--force", type=_args.number(0.0, limits.MAX_FORCE_SETPOINT_N),
                   help="grasp force set-point [N] (default: mapping, 5 N)")
    p.add_argument("--gains", type=_args.number(0.0, limits.MAX_GAIN), nargs=4,
                   metavar=("SPREAD", "FORCE", "CENTER", "STAB"),
                   help="diagonal of D; 0 0 0 0 = config/hybrid_controller.yaml (default: mapping)")
    p.add_argument("--duration", type=_args.number(0.0, limits.MAX_EPISODE_S, open_low=True),
                   help="simulated control time [s] (default: mapping, 5)")
    p.add_argument("--realtime", action="store_true", help="pace the simulation to the wall clock")
    p.add_argument("--plot", type=_args.out_file, help="write a Fig.-7-style PNG of forces and joint angles")
    p.add_argument("--snapshot", type=_args.out_file, help="write a PNG of the final grasp")
    p.add_argument("--bag", type=_args.new_dir, help="record every topic of the grasp (the 3-D scene /scene/markers "
                                                   "included) into this new bag folder")
    p.add_argument("--logs", type=_args.out_dir, default=None, metavar="DIR",
                   help="keep each node's log and the controller's episode log (<plan_id>.npz) in DIR (default: a "
                        "temporary folder, removed when the grasp reaches force closure, kept and named otherwise)")
    p.add_argument("--timeout", type=_args.timeout_s, default=300.0, help="wall-time limit of the episode [s]")
    p.add_argument("--domain-id", type=_args.domain_id,
                   help="ROS_DOMAIN_ID of the started nodes (default: a private random one, printed; with --external: "
                        "the environment's ROS_DOMAIN_ID)")
    p.add_argument("--external", action="append", default=[], metavar="ROLE[,ROLE]",
                   help="hand_sim and/or hybrid_controller are nodes not started here (your own controller, or the "
                        "cell's on another host: `pbd-grasp nodes NODE` there), same ROS_DOMAIN_ID, discovery as the "
                        "environment says: wait for the role's contract (docs/contracts.md), any node name")
    p.add_argument("--remote", nargs="+", default=[], metavar="NODE", help=REMOTE_HELP)
    p.add_argument("--params-file", type=_args.in_file, metavar="YAML",
                   help="parameters of hand_sim, hybrid_controller and the recorder over config/<node>.yaml "
                        "(docs/parameters.md); refused naming a bad one")
    p.add_argument("--namespace", type=_args.ros_namespace, default="/",
                   help="ROS namespace of hand_sim and hybrid_controller (default /)")
    p.add_argument("--compose", choices=tuple(COMPOSE), default="none",
                   help=COMPOSE_HELP)
    registry.add_law_argument(p, "the hybrid_controller started here (its parameter law)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run, check=check)


def check(args) -> None:
    """What the argument types cannot check: the grasp itself, and what needs a node started here."""
    args.external = external_roles(args, "grasp", SIDES["robot"])
    args.params = {}
    if args.params_file:
        from pbd_grasp.graph.grasp import NODES, PER_RUN
        from pbd_grasp.parameters.overlay import load_overlay

        started = tuple(n for n in NODES if n not in args.external) + ("recorder",)
        args.params = load_overlay(args.params_file, started, PER_RUN)
    args.params = registry.law_overlay(args.law, args.external, args.params)
    planned_grasp(args)


def planned_grasp(args):
    """The PlannedGrasp of the command line: the Barrett grasp's scheme and default approach from the
    grasp mapping, overridden by the options given."""
    from pbd_grasp.planning.mapping import APPROACH_COMMAND_LINE, GraspMapping, PlannedGrasp

    mapping = GraspMapping.load()
    scheme = mapping.barrett_scheme(args.grasp)
    default = mapping.defaults[(args.object, args.grasp)]
    overrides = {key: value for key, value in (
        ("preshape_rad", args.preshape), ("retractions", args.retractions),
        ("retraction_distance_m", args.retraction_distance), ("force_setpoint_n", args.force),
        ("gains", args.gains), ("duration_s", args.duration)) if value is not None}
    scheme = replace(scheme, **overrides)
    if scheme.retractions and scheme.strategy == POWER:
        scheme = replace(scheme, strategy=PRECISION)
    theta, phi, psi = args.approach if args.approach else (default.theta, default.phi, default.psi)
    approach = replace(default, theta=theta, phi=phi, psi=psi,
                       standoff=default.standoff if args.standoff is None else args.standoff)
    return PlannedGrasp(scheme, args.object, approach, TablePose(*args.pose), approach_source=APPROACH_COMMAND_LINE)


def run(args) -> int:
    from pbd_grasp.graph.grasp import execute
    from pbd_grasp.graph.processes import NodeDied
    from pbd_grasp.ros.messages import plan_message

    plan = plan_message(planned_grasp(args), f"grasp_{args.object}_{args.grasp}_{os.getpid()}", args.variant)
    work = Path(tempfile.mkdtemp(prefix="pbd_grasp_grasp_"))  # the logs unless --logs; the plot's bag
    bag = args.bag
    if args.plot and "hybrid_controller" in args.external and not bag:  # no episode log: the plot from a bag
        bag = work / "bag"
    say = (lambda line: print(line, file=sys.stderr, flush=True)) if args.json else print
    code = 2
    try:
        out = execute(plan, realtime=args.realtime, snapshot=args.snapshot, timeout_s=args.timeout,
                      log_dir=args.logs or work / "logs", domain_id=args.domain_id, progress=say, bag=bag,
                      external=args.external, params=args.params, namespace=args.namespace, compose=args.compose)
        code = _report(args, plan, out, bag)
    except NodeDied as exc:
        print(f"pbd-grasp grasp: {exc}", file=sys.stderr)
        code = 3
    except (TimeoutError, RuntimeError, ValueError, OSError) as exc:  # GraphTimeout, CellRunning, refused plan, bag
        print(f"pbd-grasp grasp: {exc}", file=sys.stderr)
    finally:
        if code == 0 or args.logs:
            shutil.rmtree(work, ignore_errors=True)
        else:
            print(f"pbd-grasp grasp: logs kept in {work / 'logs'} (not force closure; --logs DIR keeps them "
                  "where you say)", file=sys.stderr)
    return code


def _report(args, plan, out: dict, bag: Path | None) -> int:
    """The plot and the summary of a finished grasp; 0 for force closure, else 1."""
    if args.bag is None:  # the plot's temporary bag, removed with the logs
        out.pop("bag", None)
    if out["outcome"] == FORCE_CLOSURE and not args.logs:
        out["logs"] = None  # removed on the way out (run)
    title = f"{plan.barrett_grasp} on {plan.object_name}: {out['outcome']}"
    if args.plot and out["episode_log"]:
        from pbd_grasp.learning.execution import EpisodeLog
        from pbd_grasp.viz.plots import plot_episode

        plot_episode(args.plot, EpisodeLog.load(out["episode_log"]), title)
        out["plot"] = str(args.plot)
    elif args.plot:  # the controller is not the project's: the hand's side of the episode, from the bag
        from pbd_grasp.viz.demo_outputs import plot_bag

        out["plot"] = str(plot_bag(bag, args.plot, f"{title} (from the bag)", args.namespace))
    if args.json:
        print(json.dumps(out, sort_keys=True))
    else:
        c = out["controller"] or {}
        approach = ", ".join(f"{v:.3f}" for v in out["approach"])
        print(f"{out['grasp']} on {out['object']} from approach ({approach}) rad: {out['outcome']}  "
              f"epsilon_l1 {out['epsilon_l1']:.4f}  volume_l1 {out['volume_l1']:.4g}")
        print(f"  contact force {out['contact_force_n']:.2f} N (sum of the simulated contact normal forces); "
              f"controller {c.get('phase')} at a closure force of {c.get('pad_force_n', math.nan):.2f} N (its "
              f"filtered T-weighted pad forces; set-point {c.get('force_setpoint_n', math.nan):.2f} N), law "
              f"{c.get('law', '?')}"
              + (f"; {c['failure']}" if c.get("failure") else ""))
        print(f"  sim {out['sim_time_s']:.2f} s, wall {out['wall_time_s']:.2f} s, {out['tick_timeouts']} tick "
              f"timeouts" + (f"; logs {out['logs']}" if out["logs"] else ""))
        for key in ("plot", "snapshot", "bag"):
            if key in out:
                print(f"  {key}: {out[key]}")
    return 0 if out["outcome"] == FORCE_CLOSURE else 1
