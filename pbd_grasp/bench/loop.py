"""Two-process 1 kHz loop: hybrid_controller (its own process) against a real MuJoCo hand stepped here.

This process plays hand_sim's side of the lockstep protocol (pbd_grasp.lane.lockstep; the peer is
pbd_grasp.graph.loop_peer.LockstepPeer): per tick it publishes /hand/joint_states + /hand/tactile +
/clock (stamp = sim time), waits for the /hand/effort_command of that tick and steps the simulator with
it. Lockstep mode steps as fast as the commands come back; real-time mode releases tick k at wall
time k ms (catching up after a stall, never skipping). Each is run quiet and under a competing load
(one CPU-bound process per core at normal priority, for the run only), with normal scheduling and,
with --rt, under SCHED_FIFO (pbd_grasp.lane.realtime) in both processes.

Measured in the same run, for comparison: the limit of the loop (a raw ping-pong with the same QoS
and lane against a process that answers at once: no simulator, no control law), and the machine's
own floor (a bare Python loop paced to 1 kHz by busy waiting).
Real time, per tick: late = the command came back more than 0.5 ms after the tick was due;
miss = it came back after the next tick was due (1 ms); latency = state out -> its command back.
Goals: lockstep >= 0.8 x the ping-pong quiet, >= 0.6 x under load; real time: 1,000 Hz held quiet and
loaded, misses <= 1 % quiet and <= 5 % loaded, late <= 2 x the machine floor quiet.

The composed lane, in the same run: the controller as a node of this process (as cell_container hosts
it: the same HybridControllerNode, its subscriptions served by this process's FastLane before the
command, the messages still on their topics), lockstep and real time; and the in-process bound of
the same work: the simulator's step, the law and the lane's own message handling (CDR pack/unpack,
pairing) without the middleware, 1 / its per-tick time. Goals of the composed lane and the
two-process lane (each a top-level key with `<key>_goal` and `<key>_met`, None when the run did not
measure it): composed lockstep >= 2 x the two-process lockstep and >= 0.7 x the in-process bound; composed
real time (normal scheduling) misses <= 0.1 % quiet and <= 1 % loaded, p99 latency <= 0.25 ms quiet;
with --bridge <= 0.1 point of misses added quiet; two-process per-tick middleware cost (tick time -
the measured work) <= 1.15 x the ping-pong round trip; two-process real time quiet misses <= 1 %;
SCHED_FIFO loaded misses <= 2 %.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import safefile
from pbd_grasp.lane.lockstep import LATE_S, SPIN_S
from pbd_grasp.vocabulary import OBJECTS, PLACED, TICK_S, Approach, ObjectPlacement, TablePose

GOALS = {"lockstep_over_pingpong_quiet": 0.8, "lockstep_over_pingpong_loaded": 0.6, "realtime_rate_hz": 1000.0,
         "realtime_miss_fraction_quiet": 0.01, "realtime_miss_fraction_loaded": 0.05,
         "realtime_late_over_floor_quiet": 2.0}
# (goal, True if the figure must be at most the goal), keyed by the figure's name (`lane_goals`)
LANE_GOALS = {"composed_lockstep_over_two_process": (2.0, False), "composed_lockstep_over_bound": (0.7, False),
              "composed_realtime_miss_fraction_quiet": (0.001, True),
              "composed_realtime_miss_fraction_loaded": (0.01, True),
              "composed_realtime_p99_us_quiet": (250.0, True), "composed_bridge_added_miss_points": (0.1, True),
              "two_process_middleware_over_pingpong": (1.15, True),
              "two_process_realtime_miss_fraction_quiet": (0.01, True),
              "two_process_fifo_miss_fraction_loaded": (0.02, True)}
BOUND_S = 5.0  # length of each in-process bound measurement [s]
FLOOR_S = 5.0  # length of each machine-floor measurement [s]
RT_PRIORITY = 40  # --rt: SCHED_FIFO priority of both processes' main threads (middleware threads 41)
# --bridge: the client subscribes before the loop runs to at least these many topics (/clock,
# /hand/joint_states, /hand/tactile, /hand/episode, /hand/effort_command, /controller/status, /diagnostics)
VIEWED_TOPICS = 7


def add_arguments(parser) -> None:
    parser.add_argument("--seconds", type=_args.number(0.0, 3600.0, open_low=True), default=10.0,
                        help="wall time of each run [s]")
    parser.add_argument("--object", default="rice_box", choices=OBJECTS)
    parser.add_argument("--spin-s", type=_args.number(0.0, 0.01), default=SPIN_S,
                        help=f"busy-poll window of both processes [s] (default {SPIN_S}, as the nodes)")
    parser.add_argument("--loads", choices=("quiet", "loaded", "both"), default="both",
                        help="quiet, under the competing load, or both")
    parser.add_argument("--rt", choices=("off", "on", "both"), default="both",
                        help="normal scheduling, SCHED_FIFO (needs the privilege), or both")
    parser.add_argument("--no-clock", action="store_true", help="publish no /clock per tick (its cost)")
    parser.add_argument("--png", type=_args.out_file, default=Path("out/bench/loop_latency.png"),
                        help="histogram of the command latency per run")
    parser.add_argument("--domain-id", type=_args.domain_id, help="ROS_DOMAIN_ID (default: a private random one)")
    parser.add_argument("--bridge", action="store_true",
                        help="with foxglove_bridge and a Foxglove client subscribed to every topic (their CPU use)")
    parser.add_argument("--bridge-rate", type=_args.rate, default=None,
                        help="the bridge's max_rate_hz [Hz] (default config/foxglove_bridge.yaml: 30)")


def machine_floor(seconds: float) -> dict:
    """What this machine allows without ROS: a bare Python loop paced to 1 kHz by busy waiting for
    `seconds` [s]; the fraction of its ticks that start more than 0.5 ms (late) and 1 ms (miss) after
    their due time (VM steal, preemption). A two-process ROS loop cannot beat it."""
    n = int(seconds / TICK_S)
    lateness = np.zeros(n)
    start = time.perf_counter()
    for k in range(n):
        due = start + k * TICK_S
        while time.perf_counter() < due:
            pass
        lateness[k] = time.perf_counter() - due
    return {"late_fraction": round(float(np.mean(lateness > LATE_S)), 5),
            "miss_fraction": round(float(np.mean(lateness > TICK_S)), 5),
            "max_us": round(float(lateness.max()) * 1e6, 1)}


def _stats(latency: np.ndarray) -> dict:
    return {"latency_p50_us": round(float(np.percentile(latency, 50)) * 1e6, 1),
            "latency_p99_us": round(float(np.percentile(latency, 99)) * 1e6, 1),
            "latency_max_us": round(float(latency.max()) * 1e6, 1)}


def _loop(peer, sim, seconds: float, realtime: bool, clock: bool) -> tuple[dict, np.ndarray]:
    """Ticks for `seconds` of wall time (sim None: the ping-pong, no stepping); statistics and the
    (ticks,) command latencies [s]."""
    n_max = int(seconds / TICK_S) * (1 if realtime else 20)  # lockstep: up to 20x real time
    latency, from_due = np.zeros(n_max), np.zeros(n_max)
    state = sim.state() if sim is not None else None
    positions = state.joint_positions_rad if state is not None else np.zeros(7)
    pads = state.tactile_n if state is not None else np.zeros(3)
    peer.state_out.clock_every = 1 if clock else 0
    backoffs = peer.lane.governor.backoffs
    start = time.perf_counter()
    k = 0
    while k < n_max:
        due = start + k * TICK_S
        if realtime:
            peer.wait_until(due)
        elif time.perf_counter() - start > seconds:
            break
        sent = time.perf_counter()
        peer.send_state(k, positions, pads)
        cmd = peer.command_for(k)
        latency[k] = peer.command_time - sent
        from_due[k] = peer.command_time - due
        if sim is not None:
            state = sim.step(cmd.effort)
            positions, pads = state.joint_positions_rad, state.tactile_n
        k += 1
    wall = time.perf_counter() - start
    result = {"ticks": k, "wall_s": round(wall, 3), "rate_hz": round(k / wall, 1), **_stats(latency[:k]),
              "state_resends": peer.resends, "spin_backoffs": peer.lane.governor.backoffs - backoffs,
              "load_avg_1min": round(os.getloadavg()[0], 2)}
    if realtime:
        result["late_fraction"] = round(float(np.mean(from_due[:k] > LATE_S)), 5)
        result["miss_fraction"] = round(float(np.mean(from_due[:k] > TICK_S)), 5)
    peer.resends = 0
    return result, latency[:k]


def competing_load(seconds: float) -> list[subprocess.Popen]:
    """One CPU-bound process per core at normal priority (SCHED_OTHER even when started from a
    real-time process, which children otherwise inherit), ending on its own after `seconds` [s]."""
    code = f"import time\nend = time.monotonic() + {seconds}\nwhile time.monotonic() < end:\n    pass\n"
    return [subprocess.Popen(["chrt", "--other", "0", sys.executable, "-c", code]) for _ in range(os.cpu_count() or 1)]


def _save_png(latencies: dict[str, np.ndarray], path: Path) -> str:
    """Histogram of the (ticks,) command latencies [s] per run, with the 0.5 ms and 1 ms lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    bins = np.geomspace(50e-6, 50e-3, 90)
    for name, lat in latencies.items():
        ax.hist(np.clip(lat, bins[0], bins[-1]), bins=bins, histtype="step", linewidth=1.2,
                label=f"{name}: p50 {np.percentile(lat, 50) * 1e6:.0f} us, p99 {np.percentile(lat, 99) * 1e6:.0f} us")
    for x, style in ((LATE_S, "--"), (TICK_S, ":")):
        ax.axvline(x, color="k", linestyle=style, linewidth=1)
    ax.set(xscale="log", yscale="log", xlabel="command latency: state published -> its command back [s]",
           ylabel="ticks", title="Two-process 1 kHz loop (dashed 0.5 ms, dotted 1 ms)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    safefile.figure(fig, path, dpi=100)
    plt.close(fig)
    return str(path)


def _config(client, launcher, args, sim, rt_priority: int, loaded: bool) -> tuple[dict, dict[str, np.ndarray]]:
    """Lockstep, real time and the ping-pong under one scheduling and load; their statistics."""
    from pbd_grasp.graph.loop_peer import LockstepPeer
    from pbd_grasp.graph.viewer import LiveViewer

    name = f"{'rt' if rt_priority else 'normal'}_{'loaded' if loaded else 'quiet'}"
    load = competing_load(3 * args.seconds + FLOOR_S + 60.0) if loaded else []
    out: dict = {}
    latencies: dict[str, np.ndarray] = {}
    viewer = None
    try:
        out["machine_floor"] = machine_floor(min(args.seconds, FLOOR_S))
        peer = LockstepPeer(client, args.spin_s)
        controller = launcher.start("hybrid_controller", {"spin_s": args.spin_s, "rt_priority": rt_priority},
                                    name=f"hybrid_controller_{name}")
        peer.wait_for_controller()
        if args.bridge:
            viewer = LiveViewer(launcher, args.bridge_rate, name=f"foxglove_bridge_{name}")
            out["bridge_topics"] = viewer.wait_subscribed(VIEWED_TOPICS)
        for mode in ("lockstep", "realtime"):
            peer.start_episode(f"{name}_{mode}", np.zeros(4))
            cpu = viewer.cpu_s() if viewer else {}
            out[mode], latencies[f"{name} {mode}"] = _loop(peer, sim, args.seconds, mode == "realtime",
                                                          not args.no_clock)
            if viewer:
                out[mode]["viewer_cpu_percent"] = {k: round(100 * (v - cpu[k]) / out[mode]["wall_s"], 1)
                                                   for k, v in viewer.cpu_s().items()}
        if viewer:
            out["bridge_client_received"] = viewer.stop().get("counts", {})
            _stop(launcher, viewer.bridge)
        _stop(launcher, controller)
        out["in_process_bound"] = in_process_bound(sim, min(args.seconds, BOUND_S), args.object)
        _composed(client, launcher, args, sim, name, out, latencies)
        pong = launcher.run(f"pong_{name}", [sys.executable, "-m", "pbd_grasp.graph.bench_pong", str(args.spin_s),
                                            str(rt_priority)])
        client.spin_until(lambda: peer.state_out.tac_pub.get_subscription_count() == 1
                          and client.node.count_publishers("/hand/effort_command") == 1, 30.0, "the pong process")
        client.spin_for(0.5)
        peer.plan_id, peer.command = "", None
        out["pingpong"], latencies[f"{name} pingpong"] = _loop(peer, None, args.seconds, False, not args.no_clock)
        _stop(launcher, pong)
        peer.close()
    finally:
        if viewer:
            viewer.stop()
        for process in load:
            process.kill()
            process.wait()
    out["lockstep_over_pingpong"] = round(out["lockstep"]["rate_hz"] / out["pingpong"]["rate_hz"], 3)
    floor = out["machine_floor"]["late_fraction"]
    out["realtime_late_over_floor"] = round(out["realtime"]["late_fraction"] / floor, 2) if floor else None
    return out, latencies


def in_process_bound(sim, seconds: float, object_name: str) -> dict:
    """The lane's own work of a tick without the middleware, for `seconds` [s] of ticks: the state's
    CDR bytes packed and read back, the controller's pairing and law (ControllerEpisodes, as the node
    runs them; the plan's object_name is only its label), the command's bytes packed and read,
    `sim.step` on it. Steps/s and the per-tick work [us]."""
    from pbd_grasp.control import DEFAULT_LAW, Watchdog
    from pbd_grasp.control.law import PAPER_FORCE_N
    from pbd_grasp.infra import cdr
    from pbd_grasp.learning.controller_episodes import ControllerEpisodes
    from pbd_grasp.parameters import load_node_params
    from pbd_grasp.parameters.hybrid_controller import configured_law
    from pbd_grasp.planning.mapping import GraspScheme, PlannedGrasp
    from pbd_grasp.vocabulary import HAND_DOF_NAMES, JOINT_NAMES, NS_PER_S, PAD_NAMES, POWER, TICK_NS

    loop = ControllerEpisodes(DEFAULT_LAW, configured_law(), Watchdog.from_dict(load_node_params("hybrid_controller")))
    plan = PlannedGrasp(GraspScheme("wrap", POWER, (0.0,) * 4, force_setpoint_n=PAPER_FORCE_N, duration_s=600.0),
                        object_name, Approach(math.pi / 2, 0.0, 0.0), TablePose(0.0, 0.0))
    loop.begin("bound", plan, plan.scheme.duration_s, PAPER_FORCE_N, None)
    js, tac, codec = cdr.joint_state(JOINT_NAMES), cdr.tactile(PAD_NAMES), cdr.CommandCodec(HAND_DOF_NAMES)
    state = sim.state()
    start = time.perf_counter()
    k = 0
    while time.perf_counter() - start < seconds:
        stamp = divmod(k * TICK_NS, NS_PER_S)
        loop.joint_fields(js.unpack(js.pack(stamp, state.joint_positions_rad)))
        loop.tactile_fields(tac.unpack(tac.pack(stamp, (k,), state.tactile_n)))
        command = codec.unpack(loop.step())
        loop.record()
        state = sim.step(command.effort)
        k += 1
    wall = time.perf_counter() - start
    return {"ticks": k, "steps_per_s": round(k / wall, 1), "work_per_tick_us": round(wall / k * 1e6, 2),
            "load_avg_1min": round(os.getloadavg()[0], 2)}


def _composed(client, launcher, args, sim, name: str, out: dict, latencies: dict) -> None:
    """The composed lane: a HybridControllerNode in this process's context and executor, its plan and
    state subscriptions in the peer's FastLane; lockstep, real time and (--bridge) real time with the
    viewer, into out['composed_*'] and `latencies`."""
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from pbd_grasp.graph.loop_peer import LockstepPeer
    from pbd_grasp.graph.viewer import LiveViewer
    from pbd_grasp.nodes.hybrid_controller import HybridControllerNode

    node = HybridControllerNode(context=client.context, parameter_overrides=[
        Parameter("spin_s", value=args.spin_s), Parameter("rt_priority", value=0)])
    client.executor.add_node(node)
    peer = LockstepPeer(client, args.spin_s, hosted=(node.plan_sub, *node.state_subs))
    viewer = None
    try:
        peer.wait_for_controller()
        runs = [("lockstep", False), ("realtime", True)] + ([("realtime_bridge", True)] if args.bridge else [])
        for mode, realtime in runs:
            if mode == "realtime_bridge":
                viewer = LiveViewer(launcher, args.bridge_rate, name=f"foxglove_bridge_{name}_composed")
                out["composed_bridge_topics"] = viewer.wait_subscribed(VIEWED_TOPICS)
            peer.start_episode(f"{name}_composed_{mode}", np.zeros(4))
            out[f"composed_{mode}"], latencies[f"{name} composed {mode}"] = _loop(peer, sim, args.seconds, realtime,
                                                                                not args.no_clock)
    finally:
        if viewer:
            viewer.stop()
            _stop(launcher, viewer.bridge)
        peer.close()
        client.executor.remove_node(node)
        Node.destroy_node(node)  # not CellNode's: its PUBLISHED line would go into the JSON on stdout


def lane_goals(runs: dict) -> dict:
    """Each of LANE_GOALS with its figure from `runs` (None when not measured), `_goal` and `_met`."""
    quiet, loaded, fifo = runs.get("normal_quiet", {}), runs.get("normal_loaded", {}), runs.get("rt_loaded", {})

    def get(config: dict, *path):
        for key in path:
            if not isinstance(config, dict) or key not in config:
                return None
            config = config[key]
        return config

    def ratio(a, b):
        return None if a is None or b is None or not b else round(a / b, 3)

    bridge, plain = get(quiet, "composed_realtime_bridge", "miss_fraction"), get(quiet, "composed_realtime",
                                                                                   "miss_fraction")
    tick_us = ratio(1e6, get(quiet, "lockstep", "rate_hz"))
    work_us, round_trip_us = get(quiet, "in_process_bound", "work_per_tick_us"), ratio(1e6, get(quiet, "pingpong",
                                                                                               "rate_hz"))
    figures = {
        "composed_lockstep_over_two_process": ratio(get(quiet, "composed_lockstep", "rate_hz"),
                                                    get(quiet, "lockstep", "rate_hz")),
        "composed_lockstep_over_bound": ratio(get(quiet, "composed_lockstep", "rate_hz"),
                                              get(quiet, "in_process_bound", "steps_per_s")),
        "composed_realtime_miss_fraction_quiet": plain,
        "composed_realtime_miss_fraction_loaded": get(loaded, "composed_realtime", "miss_fraction"),
        "composed_realtime_p99_us_quiet": get(quiet, "composed_realtime", "latency_p99_us"),
        "composed_bridge_added_miss_points": None if bridge is None or plain is None else
        round(100 * (bridge - plain), 3),
        "two_process_middleware_over_pingpong": None if None in (tick_us, work_us) else
        ratio(tick_us - work_us, round_trip_us),
        "two_process_realtime_miss_fraction_quiet": get(quiet, "realtime", "miss_fraction"),
        "two_process_fifo_miss_fraction_loaded": get(fifo, "realtime", "miss_fraction"),
    }
    out = {}
    for key, (goal, at_most) in LANE_GOALS.items():
        value = figures[key]
        out[key], out[f"{key}_goal"] = value, goal
        out[f"{key}_met"] = None if value is None else (value <= goal if at_most else value >= goal)
    return out


def _stop(launcher, process) -> None:
    launcher.stop(process)
    launcher.processes.remove(process)


def _goals(result: dict) -> dict:
    """Which goals each configuration met."""
    met = {}
    for name, c in result["runs"].items():
        quiet = name.endswith("quiet")
        rt = c["realtime"]
        checks = {"lockstep_over_pingpong": c["lockstep_over_pingpong"] >= GOALS[
                      f"lockstep_over_pingpong_{'quiet' if quiet else 'loaded'}"],
                  "realtime_rate": rt["rate_hz"] >= 0.995 * GOALS["realtime_rate_hz"],
                  "realtime_misses": rt["miss_fraction"] <= GOALS[
                      f"realtime_miss_fraction_{'quiet' if quiet else 'loaded'}"]}
        if quiet and c["realtime_late_over_floor"] is not None:
            checks["realtime_late_vs_floor"] = c["realtime_late_over_floor"] <= GOALS["realtime_late_over_floor_quiet"]
        met[name] = checks
    return met


def run(args) -> dict:
    from pbd_grasp.graph.client import private_client
    from pbd_grasp.graph.processes import Launcher
    from pbd_grasp.sim import HandSimulator

    sim = HandSimulator([ObjectPlacement(args.object, TablePose(0.0, 0.0))])
    approach = Approach(math.pi / 2, 0.0, 0.0)
    if sim.place_hand(approach, np.zeros(4)) != PLACED:
        raise RuntimeError(f"cannot place the hand at {approach} on {args.object}: {sim.placement_message}")
    priorities = {"off": (0,), "on": (RT_PRIORITY,), "both": (0, RT_PRIORITY)}[args.rt]
    loads = {"quiet": (False,), "loaded": (True,), "both": (False, True)}[args.loads]
    result: dict = {"goals": GOALS, "object": args.object, "seconds": args.seconds, "spin_s": args.spin_s,
                    "clock_per_tick": not args.no_clock, "cpu_count": os.cpu_count(), "runs": {}}
    latencies: dict[str, np.ndarray] = {}
    with Launcher(tempfile.mkdtemp(prefix="bench_loop_")) as launcher:
        client, launcher.env = private_client("bench_loop", launcher, ("hybrid_controller", "hand_sim"),
                                              args.domain_id)
        with client:
            _configs(client, launcher, args, sim, priorities, loads, result, latencies)
    result["goals_met"] = _goals(result)
    result.update(lane_goals(result["runs"]))
    if args.png and latencies:
        result["latency_png"] = _save_png(latencies, Path(args.png))
    result["load_avg_1min"] = round(os.getloadavg()[0], 2)
    return result


def _configs(client, launcher, args, sim, priorities, loads, result: dict, latencies: dict) -> None:
    """Every scheduling x load configuration asked for, into result['runs'] and `latencies`."""
    from pbd_grasp.lane import realtime

    for priority in priorities:
        if priority:
            problems = realtime.enable(priority, True)  # this process: hand_sim's side of the loop
            if problems:
                result["rt_refused"] = problems
                continue
        for loaded in loads:
            name = f"{'rt' if priority else 'normal'}_{'loaded' if loaded else 'quiet'}"
            result["runs"][name], lat = _config(client, launcher, args, sim, priority, loaded)
            latencies.update(lat)
        realtime.set_normal()
