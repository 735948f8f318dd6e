"""Two-process 1 kHz loop: hybrid_controller (its own process) against a real MuJoCo hand stepped here.

This process plays hand_sim's side of the lockstep protocol (pbd_grasp.lockstep; the peer is
pbd_grasp.graph.loop_peer.LockstepPeer): per tick it publishes
/hand/joint_states + /hand/tactile (stamp = sim time), waits for the /hand/effort_command of that
tick and steps the simulator with it. Lockstep mode steps as fast as the commands come back;
real-time mode releases tick k at wall time k ms (catching up after a stall, never skipping) and
counts a tick late when its command arrives more than 0.5 ms after its release time
(`late_fraction`); `release_late_fraction` counts the ticks whose state went out more than 0.5 ms
after their due time (the simulated clock's jitter against the wall clock).
Goals (issue 4): lockstep >= 2,000 steps/s; real-time 1,000 Hz with < 0.5 % late ticks.
`--bridge` runs the same loop with a live viewer on it (pbd_grasp.graph.viewer: the foxglove_bridge
node and a Foxglove WebSocket client subscribed to every topic) and reports their CPU use: run it
with and without to see what watching the cell costs the 1 kHz lane.
"""
from __future__ import annotations

import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from pbd_grasp.lockstep import LATE_S, SPIN_S
from pbd_grasp.vocabulary import PLACED, TICK_S, Approach, ObjectPlacement, TablePose

GOALS = {"lockstep_steps_per_s": 2000.0, "realtime_rate_hz": 1000.0, "realtime_late_fraction": 0.005}
FLOOR_S = 5.0  # longest run of each machine-floor loop [s]
# --bridge: the client subscribes before the loop runs to at least these many topics (/clock,
# /hand/joint_states, /hand/tactile, /hand/episode, /hand/effort_command, /controller/status, /diagnostics)
VIEWED_TOPICS = 7


def add_arguments(parser) -> None:
    parser.add_argument("--seconds", type=float, default=20.0,
                        help="wall time of each mode [s] (lockstep, then real-time)")
    parser.add_argument("--mode", choices=("both", "lockstep", "realtime"), default="both")
    parser.add_argument("--object", default="rice_box")
    parser.add_argument("--spin-s", type=float, default=SPIN_S,
                        help=f"busy-poll window of both processes [s] (default {SPIN_S}, as the nodes)")
    parser.add_argument("--png", default="out/bench/loop_latency.png",
                        help="histogram of the command latency per mode ('' = none)")
    parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: a private random one)")
    parser.add_argument("--bridge", action="store_true",
                        help="with foxglove_bridge and a Foxglove client subscribed to every topic")
    parser.add_argument("--bridge-rate", type=float, default=None,
                        help="the bridge's max_rate_hz (default config/foxglove_bridge.yaml: 100)")


def machine_floor(seconds: float) -> dict:
    """What this machine allows without ROS: a bare Python loop paced to 1 kHz for `seconds` [s],
    once by busy waiting and once by time.sleep; the fraction of its ticks that start more than
    LATE_S after their due time (VM steal and wake-up latency). A two-process ROS loop cannot beat
    the busy-wait number."""
    floor = {}
    for how in ("busy_wait", "sleep"):
        n = int(seconds / TICK_S)
        late = 0
        start = time.perf_counter()
        for k in range(n):
            due = start + k * TICK_S
            if how == "sleep":
                if (left := due - time.perf_counter()) > 0:
                    time.sleep(left)
            else:
                while time.perf_counter() < due:
                    pass
            if time.perf_counter() - due > LATE_S:
                late += 1
        floor[f"{how}_late_fraction"] = round(late / n, 5)
    return floor


def _loop(peer, sim, seconds: float, realtime: bool, tick0: int) -> tuple[dict, np.ndarray]:
    """Run ticks for `seconds` of wall time; returns rate, latency and lateness statistics and the
    (ticks,) command latencies [s]."""
    n_max = int(seconds / TICK_S) * (1 if realtime else 20)  # lockstep: up to 20x real time
    latency = np.zeros(n_max)
    late = release_late = 0
    state = sim.state()
    start = time.perf_counter()
    k = 0
    while k < n_max:
        due = start + k * TICK_S
        if realtime:
            peer.wait_until(due)
        elif time.perf_counter() - start > seconds:
            break
        sent = time.perf_counter()
        if realtime and sent - due > LATE_S:
            release_late += 1
        peer.send_state(tick0 + k, state.joint_positions_rad, state.tactile_n)
        cmd = peer.command_for(tick0 + k)
        latency[k] = peer.command_time - sent
        if realtime and peer.command_time - due > LATE_S:
            late += 1
        state = sim.step(cmd.effort)
        k += 1
    wall = time.perf_counter() - start
    lat = latency[:k]
    result = {"ticks": k, "wall_s": round(wall, 3), "rate_hz": round(k / wall, 1),
              "latency_p50_us": round(float(np.percentile(lat, 50)) * 1e6, 1),
              "latency_p99_us": round(float(np.percentile(lat, 99)) * 1e6, 1),
              "load_avg_1min": round(os.getloadavg()[0], 2)}
    if realtime:
        result["late_fraction"] = round(late / k, 5)
        result["release_late_fraction"] = round(release_late / k, 5)
    result["state_resends"] = peer.resends
    peer.resends = 0
    return result, lat


def _save_png(latencies: dict[str, np.ndarray], result: dict, path: Path) -> str:
    """Histogram of the (ticks,) command latencies [s] per mode, with the 0.5 ms line; its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    bins = np.geomspace(50e-6, 20e-3, 80)
    for mode, lat in latencies.items():
        stats = result[mode]
        ax.hist(np.clip(lat, bins[0], bins[-1]), bins=bins, histtype="step", linewidth=1.5,
                label=f"{mode}: {stats['rate_hz']:.0f} steps/s, p50 {stats['latency_p50_us']:.0f} us, "
                      f"p99 {stats['latency_p99_us']:.0f} us")
    ax.axvline(LATE_S, color="k", linestyle="--", linewidth=1, label="0.5 ms")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("command latency: state published -> its command back [s]")
    ax.set_ylabel("ticks")
    floor = result["machine_floor"]["busy_wait_late_fraction"]
    ax.set_title(f"Two-process 1 kHz loop, spin_s {result['spin_s'] * 1e3:g} ms "
                 f"(a bare busy-wait loop: {100 * floor:.1f} % of ticks > 0.5 ms late)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return str(path)


def run(args) -> dict:
    from pbd_grasp.graph.client import GraphClient
    from pbd_grasp.graph.loop_peer import LockstepPeer
    from pbd_grasp.graph.processes import Launcher, ProcessWatch, private_domain
    from pbd_grasp.graph.viewer import LiveViewer
    from pbd_grasp.sim import HandSimulator

    sim = HandSimulator([ObjectPlacement(args.object, TablePose(0.0, 0.0))])
    approach, preshape = Approach(math.pi / 2, 0.0, 0.0), np.zeros(4)
    if sim.place_hand(approach, preshape) != PLACED:
        raise RuntimeError(f"cannot place the hand at {approach} on {args.object}: {sim.placement_message}")
    domain, env = private_domain(args.domain_id)
    result: dict = {"goals": GOALS, "object": args.object, "seconds": args.seconds, "spin_s": args.spin_s,
                    "machine_floor": machine_floor(min(args.seconds, FLOOR_S))}
    latencies: dict[str, np.ndarray] = {}
    with Launcher(tempfile.mkdtemp(prefix="bench_loop_"), env=env) as launcher, \
            GraphClient("bench_loop", domain_id=domain, watch=ProcessWatch(launcher)) as client:
        launcher.start("hybrid_controller", {"spin_s": args.spin_s})
        peer = LockstepPeer(client, args.spin_s)
        peer.wait_for_controller()
        peer.start_episode("bench", preshape)
        viewer = None
        if args.bridge:
            viewer = LiveViewer(launcher, args.bridge_rate)
            result["bridge_topics"] = viewer.wait_subscribed(VIEWED_TOPICS)
        tick0 = 0
        for mode in ("lockstep", "realtime"):
            if args.mode in (mode, "both"):
                cpu = viewer.cpu_s() if viewer else {}
                stats, latencies[mode] = _loop(peer, sim, args.seconds, mode == "realtime", tick0)
                if viewer:
                    stats["viewer_cpu_percent"] = {k: round(100 * (v - cpu[k]) / stats["wall_s"], 1)
                                                   for k, v in viewer.cpu_s().items()}
                tick0 += stats["ticks"]
                result[mode] = stats
                client.watch.check()
        if viewer:
            result["bridge_client_received"] = viewer.stop().get("counts", {})
    if "lockstep" in result:
        result["lockstep_steps_per_s"] = result["lockstep"]["rate_hz"]
        result["lockstep_goal_met"] = result["lockstep_steps_per_s"] >= GOALS["lockstep_steps_per_s"]
    if "realtime" in result:
        rt = result["realtime"]
        result["realtime_goal_met"] = (rt["rate_hz"] >= 0.995 * GOALS["realtime_rate_hz"]
                                       and rt["late_fraction"] < GOALS["realtime_late_fraction"])
    if args.png and latencies:
        result["latency_png"] = _save_png(latencies, result, Path(args.png))
    result["cpu_count"] = os.cpu_count()
    result["load_avg_1min"] = round(os.getloadavg()[0], 2)
    return result
