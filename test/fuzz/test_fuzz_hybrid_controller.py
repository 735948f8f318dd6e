"""Message fuzzer, hybrid_controller: /hand/joint_states, /hand/tactile (in one episode, one mutated
half per tick), /hand/episode and /grasp/result. Bad states must land in ControllerStatus.rejected_inputs
one each, bad plans refused (logged by plan_id); afterwards valid states of a new plan are still
answered with the right torques."""
from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from fuzz_harness import (
    ANY,
    BAD,
    OK,
    Deadline,
    LogWatch,
    Tally,
    fuzz_seed,
    pause,
    poll_until,
    stamp_ok,
    wait_matched,
    within,
)
from fuzz_values import LONG_STRING, UNICODE, Mutator, relative_stamp
from pbd_grasp_msgs.msg import GraspPlan, GraspResult, TactileArray
from sensor_msgs.msg import JointState
from test_fuzz_hand_sim import plan_expect

from pbd_grasp.graph.client import GraphTimeout
from pbd_grasp.graph.loop_peer import LockstepPeer
from pbd_grasp.planning.mapping import GraspScheme, PlannedGrasp
from pbd_grasp.robot import limits
from pbd_grasp.ros.messages import plan_message
from pbd_grasp.ros.qos import EVENTS, STATUS
from pbd_grasp.vocabulary import (
    ACTUATED_JOINTS,
    JOINT_NAMES,
    PAD_NAMES,
    POWER,
    TICK_NS,
    Approach,
    TablePose,
    set_stamp,
)

SEED = fuzz_seed(13)
PARAMS = {"gains": [2.0, 0.05, 0.5, 0.5], "close_force_n": 3.0, "torque_limit_nm": [10.0] * 4,
          "watchdog_s": 5.0, "watchdog_action": "hold"}
Q = (0.1, 0.4, 0.6, 0.5)  # spread, f1, f2, f3 proximal [rad]
NO_TOUCH = (0.0, 0.0, 0.0)
EXPECTED = [0.4, 0.175, -0.025, 0.15]  # hand-computed (test_hybrid_controller_node): e = (0.2, 3, 0, 0.2)
COUNTS = {"joint_states": 220, "tactile": 180, "episode": 140, "result": 60}
EPISODE_S = 10.0
STEPS, NO_STEP = "steps", "no_step"  # the mutant's pair reaches the law / is refused (or ignored) before


def positions(q):
    return [q[0], q[1], q[1] / 3, q[2], q[2] / 3, q[3], q[3] / 3]


def joints_expect(msg, tick: int) -> tuple[str, str]:
    """(BAD/OK/ANY, STEPS/NO_STEP) of a mutated JointState half of tick `tick`."""
    names = list(msg.name)
    if any(j not in names for j in ACTUATED_JOINTS) or len(msg.position) != len(names):
        return BAD, NO_STEP
    stamp = msg.header.stamp
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec
    if not stamp_ok(stamp) or ns < 0 or ns % TICK_NS or ns // TICK_NS >= EPISODE_S * 1000 or ns // TICK_NS > tick + 100:
        return BAD, NO_STEP
    if ns // TICK_NS < tick:
        return ANY, NO_STEP  # an older state: ignored by the protocol (re-sends), not counted
    q = [msg.position[names.index(j)] for j in ACTUATED_JOINTS]
    if not _q_in_range(q):
        return BAD, STEPS  # the pair completes; the law drops it (the last command is held)
    return OK, STEPS


def _q_in_range(q) -> bool:
    m = limits.STATE_MARGIN_RAD
    ranges = (limits.SPREAD_RANGE_RAD,) + (limits.PROXIMAL_RANGE_RAD,) * 3
    return all(within(v, lo - m, hi + m) for v, (lo, hi) in zip(q, ranges))


def tactile_expect(msg, tick: int) -> tuple[str, str]:
    stamp = msg.header.stamp
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec
    if len(msg.normal_force) != 3 or list(msg.pad_names) not in (list(PAD_NAMES), []):
        return BAD, NO_STEP
    if not stamp_ok(stamp) or ns < 0 or ns % TICK_NS or ns // TICK_NS >= EPISODE_S * 1000 or ns // TICK_NS > tick + 100:
        return BAD, NO_STEP
    if msg.tick * TICK_NS != ns:
        return BAD, NO_STEP
    if ns // TICK_NS < tick:
        return ANY, NO_STEP
    if not all(within(f, 0.0, limits.MAX_PAD_FORCE_N) for f in msg.normal_force):
        return BAD, STEPS
    return OK, STEPS


def _state_messages(tick: int):
    js = JointState(name=list(JOINT_NAMES), position=positions(Q))
    tac = TactileArray(pad_names=list(PAD_NAMES), normal_force=list(NO_TOUCH), tick=tick)
    set_stamp(js.header.stamp, tick * TICK_NS)
    set_stamp(tac.header.stamp, tick * TICK_NS)
    return js, tac


def _plan(plan_id: str) -> GraspPlan:
    scheme = GraspScheme("wrap", POWER, (0.3, 0.0, 0.0, 0.0), force_setpoint_n=5.0, duration_s=EPISODE_S)
    return plan_message(PlannedGrasp(scheme, "rice_box", Approach(math.pi / 2, 0.0, 0.0), TablePose(0.0, 0.0)),
                        plan_id, "primitive")


def _diag(msgs) -> dict:
    for msg in reversed(msgs):
        for status in msg.status:
            if status.name == "hybrid_controller":
                return {kv.key: kv.value for kv in status.values}
    return {}


def start_episode(graph, peer, process, plan_id: str) -> None:
    """peer.start_episode once the plan's writer has matched the node's reader (the graph's
    subscriber count can come first: a sample published then may never arrive)."""
    poll_until(graph, lambda: peer.plan_pub.get_subscription_count() > 0
               and peer.state_out.js_pub.get_subscription_count() > 0
               and peer.state_out.tac_pub.get_subscription_count() > 0, 20.0, "the controller's readers matched")
    try:
        peer.start_episode(plan_id, [0.3, 0.0, 0.0, 0.0], duration_s=EPISODE_S)
    except GraphTimeout as exc:
        last = peer.status[-1] if peer.status else None
        raise AssertionError(f"{exc}; last status {last and (last.plan_id, last.phase)}, "
                             f"{len(peer.status)} statuses; node log:\n{process.tail(8)}") from None


def test_fuzz_hybrid_controller(launch_node, launcher, graph, tmp_path):
    process = launch_node("hybrid_controller", dict(PARAMS, episode_log_dir=str(tmp_path / "episode_logs")),
                          topics=["/hand/effort_command"])
    tally = Tally("hybrid_controller", tmp_path, SEED)
    peer = LockstepPeer(graph)
    peer.keep_commands = True
    diagnostics = graph.collect(DiagnosticArray, "/diagnostics", STATUS)
    results = graph.node.create_publisher(GraspResult, "/grasp/result", EVENTS)
    peer.wait_for_controller()
    wait_matched(graph, results)
    deadline = Deadline()

    # ---- the state streams, in one episode: tick k gets one mutated half and the other valid.
    start_episode(graph, peer, process, "fz-states")
    js_mutants = Mutator(_state_messages(0)[0], SEED).mutants(COUNTS["joint_states"])
    tac_mutants = Mutator(_state_messages(0)[1], SEED + 1).mutants(COUNTS["tactile"])
    queue = [("joint_states", m) for m in js_mutants] + [("tactile", m) for m in tac_mutants]
    np.random.default_rng(SEED).shuffle(queue)
    expected_rejected = 0
    tick = 0
    for target, mutant in queue:
        if deadline.over:
            break
        if not mutant.sendable:
            tally.unsendable(target)
            continue
        js, tac = _state_messages(tick)
        msg = mutant.msg
        relative_stamp(mutant, "header.stamp", (js.header.stamp.sec, js.header.stamp.nanosec))
        if target == "tactile" and "tick" not in mutant.paths:
            msg.tick = tick
        verdict, reach = (joints_expect if target == "joint_states" else tactile_expect)(msg, tick)
        if target == "joint_states":
            peer.state_out.js_pub.publish(msg)
            peer.state_out.tac_pub.publish(tac)
        else:
            peer.state_out.tac_pub.publish(msg)
            peer.state_out.js_pub.publish(js)
        try:
            if reach == NO_STEP:  # the tick still needs its valid pair
                peer.send_state(tick, positions(Q), NO_TOUCH)
                peer.command_for(tick, timeout_s=3.0)
            else:
                peer.command_for(tick, timeout_s=3.0, resend_s=10.0)
        except TimeoutError:
            tally.fail(target, "hang (no command for the tick)", mutant)
            break
        expected_rejected += verdict == BAD
        tally.record(target, verdict != BAD, verdict, None)  # counted below, all at once
        tick += 1
    last = tick - 1
    graph.spin_until(lambda: peer.status and peer.status[-1].header.stamp.sec * 1_000_000_000
                     + peer.status[-1].header.stamp.nanosec >= last * TICK_NS, 5.0, "a status after the burst")
    status = peer.status[-1]
    if status.plan_id != "fz-states" or status.rejected_inputs != expected_rejected:
        # fewer: a bad state was taken as good (silent accept); more: a good one was dropped
        tally.fail("joint_states+tactile", "rejected_inputs differs",
                   detail=f"expected {expected_rejected}, got {status.rejected_inputs} ({_diag(diagnostics)})")
    assert process.alive, process.tail()

    # ---- /hand/episode: plans, one at a time; the node logs each by its plan_id, accepted ("episode
    # '<id>'") or refused ("plan '<id>' refused").
    watch = LogWatch(process.log_path)
    for i, mutant in enumerate(Mutator(_plan("fz"), SEED + 2, skip=("plan_id",)).mutants(COUNTS["episode"])):
        if deadline.over:
            break
        if not mutant.sendable:
            tally.unsendable("episode")
            continue
        plan_id = mutant.msg.plan_id = f"fz-plan-{i}"
        verdict = plan_expect(mutant.msg, scene_names=(mutant.msg.object_name,), variant_read=False)
        peer.plan_pub.publish(mutant.msg)
        try:
            poll_until(graph, lambda: f"'{plan_id}'" in watch.poll()[-20000:], 5.0, f"plan {plan_id} logged")
        except GraphTimeout:
            tally.fail("episode", "neither accepted nor refused (hang)", mutant)
            break
        accepted = f"episode '{plan_id}'" in watch.text[-20000:]
        tally.record("episode", accepted, verdict, mutant)

    # ---- plan ids as file names: each episode's log is <episode_log_dir>/<plan_id>.npz; an id must
    # not put it anywhere else (../, an absolute path) nor stop the node (unicode, ''); one over
    # limits.MAX_ID_CHARS (4 kB: it would ride on every 1 kHz message) is refused naming the bound.
    peer.plan_pub.publish(_plan(LONG_STRING))
    try:
        poll_until(graph, lambda: f"more than the {limits.MAX_ID_CHARS} allowed" in watch.poll()[-20000:], 5.0,
                   "the long plan id refused")
        tally.record("episode", False, BAD, None)
    except GraphTimeout:
        tally.fail("episode", "a 4 kB plan id was not refused naming the bound")
    for plan_id in ("../escape", f"{tmp_path}/absolute_escape", "sub/dir", UNICODE, ""):
        n_logged = watch.poll().count("episode log")
        start_episode(graph, peer, process, plan_id) if plan_id else peer.plan_pub.publish(_plan(""))
        results.publish(GraspResult(plan_id=plan_id))
        try:
            poll_until(graph, lambda: watch.poll().count("episode log") > n_logged
                       or "cannot write the episode log" in watch.text[-6000:], 5.0, "the episode log")
        except GraphTimeout:
            tally.fail("episode", "no episode log written or refused", detail=repr(plan_id[:40]))
        tally.record("episode", True, ANY, None)
    logs = tmp_path / "episode_logs"
    strays = [p for p in tmp_path.rglob("*.npz") if logs not in p.parents]
    if strays:
        tally.fail("episode", "an episode log was written outside episode_log_dir", detail=str(strays))

    # ---- /grasp/result: information only (ends the episode of its plan_id); the node must live on.
    for mutant in Mutator(GraspResult(plan_id="fz-other"), SEED + 3).mutants(COUNTS["result"]):
        if not mutant.sendable:
            tally.unsendable("result")
            continue
        results.publish(mutant.msg)
        tally.record("result", True, ANY, mutant)
    pause(graph, 0.5)
    assert process.alive, process.tail()

    # ---- valid states of a new plan get the hand-computed torques.
    start_episode(graph, peer, process, "fz-final")
    for k in range(20):
        peer.command = None
        peer.send_state(k, positions(Q), NO_TOUCH)
        cmd = peer.command_for(k, timeout_s=5.0)
        if cmd.plan_id != "fz-final" or not np.allclose(cmd.effort, EXPECTED, atol=1e-12):
            tally.fail("joint_states+tactile", "a valid state got a wrong command",
                       detail=f"tick {k}: {cmd.plan_id} {list(cmd.effort)}")
            break
    if not process.alive:
        tally.fail("hybrid_controller", "crash", detail=process.tail())
    tally.report()
    tally.check()
