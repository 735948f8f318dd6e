"""`pbd-grasp demo`: one whole Programming-by-Demonstration cycle, orchestrated without `ros2 launch`.

Starts every node as its own OS process (pbd_grasp.graph.processes), waits for the graph, then runs the
scenario of paper section 5 (Fig. 5): the simulated teacher moves an object with a grasp -> the
recognizer says which object moved and where -> the classifier says which grasp -> the mapper plans
the Barrett grasp -> hand_sim and hybrid_controller execute it at 1 kHz -> GraspResult. Every topic is
recorded to an MCAP bag. A node that dies or stops is detected within one poll period (0.1 s) and
named with its last log lines (pbd_grasp.graph.client).
"""
from __future__ import annotations

import math
import re
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import yaml
from pbd_grasp_msgs.msg import DemoPhase

from pbd_grasp.graph.client import CellRunning, private_client, shared_client
from pbd_grasp.graph.commander import Commander
from pbd_grasp.graph.processes import CELL_NODES, Launcher, NodeDied, discovery, start_nodes
from pbd_grasp.graph.roles import wait_for_roles
from pbd_grasp.infra import safefile
from pbd_grasp.infra.resources import config_path
from pbd_grasp.lane.lockstep import VIEWER_TOPICS
from pbd_grasp.parameters import schema_of
from pbd_grasp.parameters.recorder import ACTION_TOPICS, NOT_RECORDED
from pbd_grasp.vocabulary import FORCE_CLOSURE, TablePose, stamp_ns

NODES = CELL_NODES  # started in this order: the recorder first, so that it sees every topic from its first message
BRIDGE = "foxglove_bridge"  # optional (--bridge): not waited for, never in the bag
# rclpy's own topics: the recorder need not have joined them before the scenario starts.
UNRECORDED_TOPICS = rf"/rosout|/parameter_events|{NOT_RECORDED}"


def recorder_namespace_params(namespace: str) -> dict:
    """The recorder parameters of a cell in `namespace`: its own topics only, never its viewer
    mirrors (nothing more than the defaults in "/")."""
    if namespace == "/":
        return {}
    ns = re.escape(namespace)
    return {"include_regex": f"{ns}/.*", "exclude_regex": f"{ns}{VIEWER_TOPICS}|{ACTION_TOPICS}"}


@dataclass
class DemoOptions:
    """What `pbd-grasp demo` runs; None means the value in config/demo.yaml."""

    object_name: str | None = None
    grasp_type: str | None = None
    demonstrator: int | None = None
    seed: int | None = None
    realtime: bool = False
    out_dir: Path = Path("out/demo")
    variant: str | None = None
    progress: Callable[[str], None] = print
    alarm: Callable[[str], None] = lambda text: print(text, file=sys.stderr, flush=True)  # a node died
    bridge: bool = False  # also run foxglove_bridge (the live view in the Foxglove app)
    # Roles (pbd_grasp.graph.roles) filled by nodes not started here: a user's own, or the cell's run on
    # another host (`pbd-grasp nodes` there, same ROS_DOMAIN_ID): their contracts are waited for.
    external: tuple[str, ...] = ()
    # The user's parameter overlay (pbd_grasp.parameters.overlay, --params-file): {node: {name: value}}.
    params: dict[str, dict] = field(default_factory=dict)
    # ROS_DOMAIN_ID of the nodes: None = a private random one (with external roles: the environment's)
    domain_id: int | None = None
    namespace: str = "/"  # the cell's ROS namespace (--namespace)
    compose: str = "none"  # 'lane': hand_sim and hybrid_controller in one process (processes.start_nodes)


@dataclass
class DemoReport:
    """What the demo found at each step (the summary it prints)."""

    object_name: str = ""
    grasp_type: str = ""
    recognized_object: str = ""
    from_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    to_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    true_to_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    recognized_grasp: str = ""
    grasp_confidence: float = 0.0
    barrett_grasp: str = ""
    approach_source: str = ""
    plan_id: str = ""
    outcome: str = ""
    grasp_message: str = ""  # hand_sim's words on the outcome (why a grasp failed: e.g. controller lost, for how long)
    epsilon_l1: float = 0.0
    volume_l1: float = 0.0
    grasp_force_n: float = 0.0
    sim_time_s: float = 0.0
    bag: str = ""
    wall_time_s: float = 0.0
    step_times_s: dict[str, float] = field(default_factory=dict)
    external: dict[str, list[str]] = field(default_factory=dict)  # role -> the nodes that provided it

    def timed(self, step: str, start: float) -> None:
        """Record the wall time of `step`, which began at time.monotonic() == start."""
        self.step_times_s[step] = round(time.monotonic() - start, 3)

    @property
    def success(self) -> bool:
        return self.outcome == FORCE_CLOSURE


def load_demo_config(path: Path | None = None) -> dict:
    """config/demo.yaml as a dict."""
    with open(path or config_path("demo"), encoding="utf-8") as stream:
        return yaml.safe_load(stream)


def _pose_tuple(pose) -> tuple[float, float, float]:
    return (round(pose.x, 4), round(pose.y, 4), round(pose.phi, 4))


def _table_pose(pose: dict) -> TablePose:
    """The TablePose of a config/demo.yaml pose {x, y, phi}."""
    return TablePose(float(pose["x"]), float(pose["y"]), float(pose.get("phi", 0.0)))


def connect(launcher: Launcher, here: tuple[str, ...], external: tuple[str, ...], domain_id: int | None,
            namespace: str) -> Commander:
    """The demo's Commander: nodes `here` to start in a private domain (`domain_id` or a random free one,
    localhost discovery, like `pbd-grasp grasp`); with `external` roles, in the shared one (`domain_id`
    or the environment's ROS_DOMAIN_ID and discovery); all in `namespace`. Sets `launcher.env` for the
    nodes; raises CellRunning as the clients do."""
    if external:
        client, launcher.env = shared_client("pbd_demo", launcher, here, domain_id, namespace)
    else:
        client, launcher.env = private_client("pbd_demo", launcher, here, domain_id, namespace=namespace)
    return Commander(client=client)


def teach(cell: Commander, config: dict, opts: DemoOptions, report: DemoReport):
    """The teacher's part on a running graph: scene, demonstration, which object moved, which grasp.

    Fills `report`; returns the DemonstrationEvent.
    """
    timeouts = config["timeouts_s"]
    say = opts.progress
    scene = config["scene"]
    objects = scene["objects"]
    target = report.object_name
    if target not in objects:
        raise ValueError(f"unknown object '{target}'; the scene has {sorted(objects)}")
    move_to = config["move_to"].get(target, config["move_to"]["default"])

    t = time.monotonic()
    cell.reset_scene({name: _table_pose(p) for name, p in objects.items()}, opts.variant or scene["variant"], target,
                     timeouts["recognition"])
    before = cell.show_scene(DemoPhase.BEFORE, timeouts["recognition"])
    report.timed("scene_before", t)
    say(f"[2/6] scene before: {', '.join(sorted(d.name for d in before.detections))}")

    t = time.monotonic()
    human = cell.demonstrate(
        report.grasp_type, target, _table_pose(objects[target]), _table_pose(move_to), opts.demonstrator, opts.seed,
        timeouts["demonstration_margin"],
        started=lambda answer: say(f"[3/6] teacher moves the {target} with a {report.grasp_type} grasp "
                                   f"({answer.duration:.1f} s)"))
    report.recognized_grasp, report.grasp_confidence = human.grasp_type, round(human.confidence, 3)
    report.timed("demonstration", t)

    t = time.monotonic()
    cell.move_object(target, _table_pose(move_to), timeouts["recognition"])
    report.true_to_pose = _pose_tuple(_table_pose(move_to))
    event = cell.show_scene(DemoPhase.AFTER, timeouts["recognition"])
    report.recognized_object = event.object_name
    report.from_pose, report.to_pose = _pose_tuple(event.from_pose), _pose_tuple(event.to_pose)
    report.timed("recognition", t)
    say(f"[4/6] recognized: the {event.object_name} moved {report.from_pose[:2]} -> {report.to_pose[:2]} m, "
        f"grasp {human.grasp_type} (confidence {human.confidence:.2f})")
    return event


def execute(cell: Commander, config: dict, event, report: DemoReport, say: Callable[[str], None] = print) -> None:
    """The robot's part: the mapper's plan for `event`, executed by hand_sim + hybrid_controller (the
    ExecuteGrasp action)."""
    timeouts = config["timeouts_s"]

    t = time.monotonic()
    plan = cell.wait_plan(stamp_ns(event.header.stamp), timeouts["plan"])
    report.barrett_grasp, report.approach_source, report.plan_id = (plan.barrett_grasp, plan.approach_source,
                                                                    plan.plan_id)
    report.timed("plan", t)
    a = plan.approach
    say(f"[5/6] plan: {plan.barrett_grasp} ({plan.strategy}), approach theta {math.degrees(a.theta):.0f} "
        f"phi {math.degrees(a.phi):.0f} psi {math.degrees(a.psi):.0f} deg from {plan.approach_source}")

    t = time.monotonic()
    result = cell.start_grasp(plan, timeouts["recognition"]).result(timeouts["grasp"]).result
    report.timed("grasp", t)
    report.outcome, report.epsilon_l1, report.volume_l1 = result.outcome, result.epsilon_l1, result.volume_l1
    report.grasp_force_n, report.sim_time_s = round(result.grasp_force, 3), round(result.sim_time, 3)
    report.grasp_message = result.message
    why = f" ({result.message})" if result.outcome != FORCE_CLOSURE and result.message else ""
    say(f"[6/6] robot grasp: {result.outcome}{why}, epsilon_l1 {result.epsilon_l1:.4f}, volume_l1 "
        f"{result.volume_l1:.3g}, contact force {result.grasp_force:.2f} N (sum of the hand-object normal "
        f"forces) after {result.sim_time:.1f} s sim ({result.wall_time:.1f} s wall)")


# The parameters the demo sets per run (node_parameters): a --params-file may not set them.
PER_RUN = {"recorder": ("output",), "hand_sim": ("realtime", "snapshot_dir")}


def node_parameters(node: str, opts: DemoOptions, bag_dir: Path, snapshot_dir: Path) -> dict:
    """Per-run parameter overrides on top of config/<node>.yaml (and the user's overlay): PER_RUN."""
    if node == "recorder":
        return {"output": str(bag_dir)} | recorder_namespace_params(opts.namespace)
    if node == "hand_sim":
        return {"realtime": opts.realtime, "snapshot_dir": str(snapshot_dir)}
    return {}


def run_demo(opts: DemoOptions, execute_grasp: bool = True, recorder_params: dict | None = None) -> DemoReport:
    """Start the graph, run the scenario, stop everything (bag finalized); raises NodeDied or GraphTimeout.

    execute_grasp=False runs the teacher's part only (no controller): the sample bags.
    recorder_params: extra recorder parameters (e.g. exclude_regex).
    """
    config = load_demo_config()
    defaults = config["defaults"]
    report = DemoReport(object_name=opts.object_name or defaults["object"],
                        grasp_type=opts.grasp_type or defaults["grasp"])
    opts.demonstrator = defaults["demonstrator"] if opts.demonstrator is None else opts.demonstrator
    opts.seed = defaults["seed"] if opts.seed is None else opts.seed
    out = Path(opts.out_dir)
    safefile.folder(out)
    bag_dir = out / "bag"
    if bag_dir.exists():
        raise FileExistsError(f"{bag_dir} exists: choose another --out or remove it")
    report.bag = str(bag_dir)
    started = time.monotonic()
    refused = False
    launcher = Launcher(out / "logs", root=out, namespace=opts.namespace)
    wanted = NODES if execute_grasp else tuple(n for n in NODES if n != "hybrid_controller")
    here = tuple(n for n in wanted if n not in opts.external)
    external = tuple(n for n in wanted if n in opts.external)
    cell = connect(launcher, here, external, opts.domain_id, opts.namespace)
    where = f"{', '.join(external)} not started here, {discovery(launcher.env)}" if external else "localhost"
    opts.progress(f"demo: node processes in ROS_DOMAIN_ID={cell.client.context.get_domain_id()} ({where}); "
                  f"logs in {launcher.log_dir}")
    try:
        t = time.monotonic()
        params = {node: opts.params.get(node, {}) | node_parameters(node, opts, bag_dir, out) for node in here}
        if "recorder" in params:
            params["recorder"] |= recorder_params or {}
        start_nodes(launcher, params, opts.compose)
        if opts.bridge:
            launcher.start(BRIDGE, opts.params.get(BRIDGE))
            opts.progress(f"live view: Foxglove app -> Open connection -> ws://localhost:{bridge_port()} "
                          "(layout config/foxglove_layout.json)")
        up_s = config["timeouts_s"]["graph_up"]
        if external:
            opts.progress(f"[1/6] waiting for the contracts of {', '.join(external)} (docs/contracts.md): "
                          "nodes not started here")
            report.external = wait_for_roles(cell.client, external, here, up_s)
            opts.progress("[1/6] " + "; ".join(f"{role} is node {', '.join(nodes)}"
                                               for role, nodes in report.external.items()))
            cell.client.watch_remote(n for nodes in report.external.values() for n in nodes)
        cell.wait_until_ready(up_s)
        cell.client.wait_for_topics([cell.name("hand/joint_states"), cell.name("glove/joint_states")], up_s)
        not_recorded = (recorder_params or {}).get("exclude_regex") or \
            recorder_namespace_params(opts.namespace).get("exclude_regex", UNRECORDED_TOPICS)
        cell.client.wait_for_subscriber("recorder", not_recorded, up_s)
        cell.client.refuse_twins(NODES)
        cell.wait_for_phase_readers(up_s, tuple(report.external.get("object_recognizer", ("object_recognizer",))))
        report.step_times_s["graph_up"] = round(time.monotonic() - t, 3)
        opts.progress(f"[1/6] graph up: {len(launcher.processes)} node processes in "
                      f"{report.step_times_s['graph_up']:.1f} s")
        event = teach(cell, config, opts, report)
        if execute_grasp:
            execute(cell, config, event, report, opts.progress)
    except NodeDied as exc:
        opts.alarm(f"{exc}\nstopping the other nodes (the recorder last)")
        raise
    except CellRunning:
        refused = True
        raise
    finally:
        cell.close()
        cell.client.close()
        stop_recorder_last(launcher)
        if refused:  # the bag this run began holds the other cell's messages too
            shutil.rmtree(bag_dir, ignore_errors=True)
        report.wall_time_s = round(time.monotonic() - started, 2)
    return report


def bridge_port() -> int:
    """The port of config/foxglove_bridge.yaml."""
    return schema_of(BRIDGE).load()["port"]


def stop_recorder_last(launcher: Launcher) -> None:
    """Stop every node, the recorder last, so that the bag holds every message the others sent."""
    recorder = [p for p in launcher.processes if p.name == "recorder"]
    others = Launcher(launcher.log_dir, root=launcher.root,
                      processes=[p for p in launcher.processes if p.name != "recorder"], namespace=launcher.namespace)
    others.stop_all()
    for process in recorder:
        launcher.stop(process, timeout_s=15.0)
