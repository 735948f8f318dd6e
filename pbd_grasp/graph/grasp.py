"""One grasp through the two-process 1 kHz loop: hand_sim + hybrid_controller as node processes.

`execute(plan)` starts both executables in a ROS domain of their own, sets hand_sim's scene to the plan's
object, asks hand_sim to execute the GraspPlan (place the hand on the approach, precision: retract, then
lockstep control for the plan's duration) and returns a summary of the GraspResult and the controller's
last status. Either role may be filled by a node not started here (`external`: a user's own controller, or
the cell's node on another host, `pbd-grasp nodes` there), waited for by its contract (pbd_grasp.graph.roles):
then the domain is the shared one (`--domain-id` or ROS_DOMAIN_ID, the environment's discovery
settings), and the lockstep loop may run over the network. With `bag`, a
recorder records every topic of the grasp (the 3-D scene on /scene/markers included) into that folder.
A recorder started before (same domain: `--domain-id`) records the whole episode too: the episode
starts once every recorder on the graph subscribes to the episode's topics (at most RECORDER_S).
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray

from pbd_grasp.graph.client import START_S, private_client, shared_client
from pbd_grasp.graph.commander import Commander, Refused
from pbd_grasp.graph.demo import UNRECORDED_TOPICS, recorder_namespace_params, stop_recorder_last
from pbd_grasp.graph.processes import SIDES, Launcher, discovery, start_nodes
from pbd_grasp.graph.roles import wait_for_roles
from pbd_grasp.infra import safefile
from pbd_grasp.ros.messages import table_pose
from pbd_grasp.ros.qos import EVENTS
from pbd_grasp.vocabulary import CONTROLLER_LOST, stamp_s

NODES = SIDES["robot"]
STATUS_TAIL_S = 1.0  # after the result, the controller's last status of the episode [s]
RECORDER_S = 5.0  # longest wait for recorders on the graph to subscribe to the episode's topics [s]
# Then until hand_sim's and the controller's writers have matched them [s]: a match is known only to the
# writer's own process (pbd_grasp.ros.matching), not to this client, so this one wait stays a sleep.
MATCH_SETTLE_S = 0.5
# The parameters `execute` sets per grasp: a --params-file may not set them.
PER_RUN = {"recorder": ("output",), "hybrid_controller": ("episode_log_dir",),
           "hand_sim": ("object_names", "realtime", "object_poses", "variant", "camera_rate_hz", "snapshot_dir")}
EPISODE_TOPICS = ("hand/joint_states", "hand/tactile", "clock", "hand/effort_command", "hand/episode",
                  "grasp/result", "controller/status")  # relative: under the cell's namespace


def execute(plan, realtime: bool = False, snapshot: Path | None = None, timeout_s: float = 300.0,
            log_dir: Path | None = None, domain_id: int | None = None, progress=lambda line: None,
            bag: Path | None = None, external: tuple[str, ...] = (), params: dict | None = None,
            namespace: str = "/", compose: str = "none") -> dict:
    """Run one grasp (a pbd_grasp_msgs/GraspPlan) through the node processes; returns `summary`'s
    dict plus 'logs', 'domain_id', 'snapshot' (when asked for) and 'episode_log' (the controller's
    per-tick log, <log_dir>/<plan_id>.npz; None when the controller is not started here) and 'external'
    ({role: the nodes that provided it}). external: roles of NODES filled by nodes not started here
    (`realtime` and `snapshot` need hand_sim here). params: {node: parameters} over config/<node>.yaml (a
    checked --params-file, pbd_grasp.parameters.overlay; PER_RUN are this function's own). namespace: the
    cell's ROS namespace; compose: 'lane' runs both nodes as one process (processes.start_nodes). The grasp
    runs as an ExecuteGrasp goal of pbd_grasp.graph.commander."""
    here = tuple(n for n in NODES if n not in external)
    if "hand_sim" in external and (realtime or snapshot):
        raise ValueError("hand_sim is not started here: --realtime and --snapshot need it here "
                         "(start it there with realtime:=true / snapshot_dir:=DIR instead)")
    # hand_sim's snapshot folder: removed on every exit path (TemporaryDirectory's finalizer on an exception)
    snapshot_tmp = tempfile.TemporaryDirectory(prefix="pbd_grasp_snap_") if snapshot else None
    snapshot_dir = Path(snapshot_tmp.name) if snapshot_tmp else None
    log_dir = Path(log_dir or tempfile.mkdtemp(prefix="pbd_grasp_grasp_"))
    wall_start = time.perf_counter()
    with Launcher(log_dir, namespace=namespace) as launcher:
        if external:
            client, launcher.env = shared_client("pbd_grasp_grasp", launcher, here, domain_id, namespace)
            where = f"{', '.join(external)} not started here, {discovery(launcher.env)}"
        else:
            client, launcher.env = private_client("pbd_grasp_grasp", launcher, NODES, domain_id, namespace=namespace)
            where = "localhost"
        with client:
            domain = client.context.get_domain_id()
            progress(f"grasp: node processes in ROS_DOMAIN_ID={domain} ({where}); logs in {log_dir}")
            result, status, providers, verdict = _grasp(client, launcher, plan, realtime, snapshot_dir, log_dir,
                                                        timeout_s, progress, bag, here, params or {}, compose)
            stop_recorder_last(launcher)
    out = summary(result, status, time.perf_counter() - wall_start, verdict)
    out["external"] = providers
    if bag:
        out["bag"] = str(bag)
    out["logs"], out["domain_id"] = str(log_dir), domain
    if snapshot and snapshot_dir:
        made = snapshot_dir / f"{plan.plan_id}.png"
        if made.is_file():
            safefile.write(snapshot, made.read_bytes())  # never through a link at the named path
            out["snapshot"] = str(snapshot)
        snapshot_tmp.cleanup()
    episode_log = log_dir / f"{plan.plan_id}.npz"
    out["episode_log"] = str(episode_log) if episode_log.is_file() else None
    return out


def _grasp(client, launcher, plan, realtime, snapshot_dir, log_dir, timeout_s, progress, bag, here, params, compose):
    """Start the nodes `here` (and a recorder into `bag`), wait for all NODES, set the plan's scene, execute
    `plan`; (its GraspResult, the controller's statuses of it, {external role: its nodes}, the law and
    failure the controller's last /diagnostics of it name)."""
    cell = Commander(client=client)
    diagnostics = client.collect(DiagnosticArray, cell.name("diagnostics"), EVENTS)
    sim_params = {"object_names": [plan.object_name], "realtime": realtime,
                  "object_poses": [plan.object_pose.x, plan.object_pose.y, plan.object_pose.phi],
                  "variant": plan.object_variant, "camera_rate_hz": 0.0}
    if snapshot_dir:
        sim_params["snapshot_dir"] = str(snapshot_dir)
    if bag:
        launcher.start("recorder", params.get("recorder", {}) | {"output": str(bag)}
                       | recorder_namespace_params(launcher.namespace))
    own = {"hand_sim": sim_params, "hybrid_controller": {"episode_log_dir": str(log_dir)}}
    start_nodes(launcher, {n: params.get(n, {}) | own[n] for n in here}, compose)
    waiting = [n for n in NODES if n not in here]
    progress(f"grasp: started {', '.join(p.name for p in launcher.processes) or 'no node'}"
             + (f"; waiting for {', '.join(waiting)}" if waiting else ""))
    client.wait_for_nodes(here, START_S)
    providers = wait_for_roles(client, waiting, [p.name for p in launcher.processes], START_S)
    client.watch_remote(n for nodes in providers.values() for n in nodes)
    cell.wait_until_ready(START_S, teacher=False)
    client.wait_for_topics([cell.name("hand/effort_command")] + ([cell.name("controller/status")]
                                                                 if "hybrid_controller" in here else []), START_S)
    client.wait_for_subscribers({cell.name("hand/episode"): 1, cell.name("hand/joint_states"): 1}, START_S)
    if bag:
        client.wait_for_subscriber("recorder", recorder_namespace_params(launcher.namespace).get(
            "exclude_regex", UNRECORDED_TOPICS), START_S)
    client.refuse_twins(NODES)
    published = [cell.name(t) for t in EPISODE_TOPICS
                 if client.node.count_publishers(cell.name(t))]  # a user's controller: status or not
    recorders = client.wait_for_recorders(published, RECORDER_S)
    for recorder, left in recorders.items():
        if left:
            progress(f"grasp: recorder '{recorder}' does not record {sorted(left)}")
    if recorders:  # the publishers match a new subscription a moment after the graph shows it
        client.spin_for(MATCH_SETTLE_S)
    # The plan's object alone on the table at its pose (a hand_sim started elsewhere has its own scene).
    try:
        cell.reset_scene({plan.object_name: table_pose(plan.object_pose)}, plan.object_variant, plan.object_name,
                         START_S)
        result = cell.start_grasp(plan, START_S).result(timeout_s).result
    except Refused as exc:
        raise ValueError(str(exc)) from None
    client.spin_for(STATUS_TAIL_S)
    return (result, [s for s in cell.inbox["status"] if s.plan_id == plan.plan_id], providers,
            controller_verdict(diagnostics, plan.plan_id))


def controller_verdict(diagnostics: list, plan_id: str) -> dict[str, str]:
    """{'law': ..., 'failure': ...} of hybrid_controller's last /diagnostics about plan `plan_id` ({} if none)."""
    for array in reversed(diagnostics):
        for status in array.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name == "hybrid_controller" and values.get("plan_id") == plan_id:
                return {k: values.get(k, "") for k in ("law", "failure")}
    return {}


def summary(result, status: list, wall_s: float, verdict: dict | None = None) -> dict:
    """The printed fields: the GraspResult's (grasp_force_n = the simulator's sum of the hand-object
    contact normal forces) and the controller's last status (its grasp_force_n = the filtered pad
    force the law controls), with the range of the latter after 3 s of simulated time; verdict: the law
    and its failure ('' or e.g. "law 'x' returned NaN at tick 812") from the controller's /diagnostics. A
    controller that stopped answering (CONTROLLER_LOST) is quoted by nothing: its last status predates the
    episode's end."""
    last = status[-1] if status and result.outcome != CONTROLLER_LOST else None
    late = [s.grasp_force for s in status if stamp_s(s.header.stamp) >= 3.0]
    return {
        "outcome": result.outcome, "message": result.message, "plan_id": result.plan_id,
        "object": result.object_name, "grasp": result.barrett_grasp,
        "approach": [result.approach.theta, result.approach.phi, result.approach.psi],
        "epsilon_l1": result.epsilon_l1, "volume_l1": result.volume_l1,
        "contact_force_n": result.grasp_force,
        "final_joint_angles_rad": list(result.final_joint_angles), "contacts": len(result.contacts),
        "sim_time_s": result.sim_time, "wall_time_s": result.wall_time, "tick_timeouts": result.timeouts,
        "total_wall_s": round(wall_s, 2),
        "controller": None if last is None else {
            "phase": last.phase, "watchdog_trips": last.watchdog_trips, "settled": last.settled,
            "failed": last.failed, "pad_force_n": last.grasp_force, "force_setpoint_n": last.force_setpoint,
            "pad_force_after_3s_n": [min(late), max(late)] if late else None,
            "ticks": last.ticks, "rejected_inputs": last.rejected_inputs,
            "update_p50_s": last.update_p50, "update_p99_s": last.update_p99,
        } | (verdict or {}),
    }
