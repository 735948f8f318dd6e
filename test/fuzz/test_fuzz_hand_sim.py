"""Message fuzzer, hand_sim: its four services and /hand/effort_command (test/support/fuzz_values.py makes
the inputs, test/support/fuzz_harness.py counts them). After the bursts the node is alive and a valid
ExecuteGrasp still runs an episode to its GraspResult under a trivial controller (this test). The
ExecuteGrasp action's goals and cancels: test_fuzz_grasp_action."""
from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray
from fuzz_harness import (
    ANY,
    BAD,
    BURST_S,
    OK,
    Deadline,
    Tally,
    approach_ok,
    call,
    fuzz_seed,
    on_table,
    preshape_ok,
    wait_matched,
    warm_up,
    within,
)
from fuzz_values import LONG_STRING, Mutator
from pbd_grasp_msgs.msg import ApproachVector, GraspPlan, GraspResult, HandCommand, TablePose, TactileArray
from pbd_grasp_msgs.srv import ExecuteGrasp, MoveObject, PlaceHand, ResetScene

from pbd_grasp.parameters.hand_sim import SCHEMA as HAND_SIM
from pbd_grasp.robot import limits
from pbd_grasp.robot.sim_settings import SimParams
from pbd_grasp.ros.messages import approach, table_pose
from pbd_grasp.ros.qos import EVENTS, LOCKSTEP, STATUS
from pbd_grasp.sim import HandSimulator, scene
from pbd_grasp.vocabulary import (
    BARRETT_GRASPS,
    HAND_DOF_NAMES,
    OBJECTS,
    OUTCOMES,
    STRATEGIES,
    TICK_S,
    VARIANTS,
    ObjectPlacement,
)
from pbd_grasp.vocabulary import TablePose as PoseTuple

SEED = fuzz_seed(12)
SCENE = (("orange", (0.0, 0.0, 0.0)), ("mug", (0.1, 0.05, 0.0)))
PARAMS = {"camera_rate_hz": 0.0, "object_names": [n for n, _ in SCENE],
          "object_poses": [v for _, p in SCENE for v in p], "tick_timeout_s": 5.0, "start_timeout_s": 2.0,
          "controller_lost_s": 30.0}
SERVICES = ["/hand_sim/reset_scene", "/hand_sim/move_object", "/hand_sim/place_hand", "/hand_sim/execute_grasp"]
COUNTS = {"reset_scene": 110, "move_object": 110, "place_hand": 130, "execute_grasp": 130, "effort_command": 250}
CLOSE = [0.0, 0.2, 0.2, 0.2]  # spread, f1, f2, f3 torques [N m]


def base_reset() -> ResetScene.Request:
    return ResetScene.Request(object_names=[n for n, _ in SCENE], poses=[TablePose(x=x, y=y, phi=phi)
                                                                          for _, (x, y, phi) in SCENE],
                              variant="primitive", target="orange")


def orange_plan(plan_id: str, ticks: int) -> GraspPlan:
    return GraspPlan(plan_id=plan_id, object_name="orange", object_variant="primitive",
                     object_pose=TablePose(x=0.0, y=0.0, phi=0.0), barrett_grasp="precision_disc",
                     preshape=[math.pi / 3, 0.0, 0.0, 0.0], approach=ApproachVector(standoff=0.25),
                     strategy="power", duration=ticks * TICK_S)


# ---------------------------------------------------------------------------- oracles
def _overlap(names, poses, variant) -> str:
    """BAD when two footprints' inscribed circles overlap, OK when their bounding circles are apart,
    ANY in between (the node's polygon test decides)."""
    verdict = OK
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            d = math.hypot(poses[i].x - poses[j].x, poses[i].y - poses[j].y)
            outer = scene.footprint_radius(names[i], variant) + scene.footprint_radius(names[j], variant)
            inner = _inner_radius(names[i], variant) + _inner_radius(names[j], variant)
            if d < inner - 1e-3:
                return BAD
            if d <= outer + 1e-3:
                verdict = ANY
    return verdict


def _inner_radius(name: str, variant: str) -> float:
    """Radius of the largest circle about the body origin inside the footprint [m]."""
    poly = scene.footprint(name, variant)
    edges = [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))]
    return min(abs(a[0] * b[1] - a[1] * b[0]) / math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in edges)


def reset_expect(req) -> str:
    names, poses = list(req.object_names), list(req.poses)
    if not names or len(names) != len(poses) or len(set(names)) != len(names):
        return BAD
    if any(n not in OBJECTS for n in names) or not all(on_table(p) for p in poses):
        return BAD
    variant = req.variant or "primitive"
    if variant not in VARIANTS or (req.target and req.target not in names):
        return BAD
    return _overlap(names, poses, variant)


def move_expect(req) -> str:
    names = [n for n, _ in SCENE]
    if req.object_name not in names or not on_table(req.pose):
        return BAD
    poses = [req.pose if n == req.object_name else TablePose(x=x, y=y, phi=phi) for n, (x, y, phi) in SCENE]
    return _overlap(names, poses, "primitive")


def place_expect(req) -> str:
    if not approach_ok(req.approach) or not preshape_ok(req.preshape):
        return BAD
    if req.use_believed_pose and not on_table(req.believed_pose):
        return BAD
    return OK


def plan_expect(plan, scene_names=tuple(n for n, _ in SCENE), variant_read: bool = True) -> str:
    """OK for a GraspPlan hand_sim can execute (pbd_grasp.robot.limits), else BAD; header, ids, human_grasp,
    approach_source and expected_quality are information only (and object_variant unless read), but every
    string is bounded (limits.MAX_ID_CHARS: a plan id rides on every 1 kHz message)."""
    strings = (plan.plan_id, plan.object_name, plan.object_variant, plan.human_grasp, plan.barrett_grasp,
               plan.approach_source, plan.strategy)
    if any(len(s) > limits.MAX_ID_CHARS for s in strings):
        return BAD
    if plan.object_name not in OBJECTS or plan.object_name not in scene_names:
        return BAD
    if plan.barrett_grasp not in BARRETT_GRASPS or (plan.strategy and plan.strategy not in STRATEGIES):
        return BAD
    if variant_read and plan.object_variant and plan.object_variant not in VARIANTS:
        return BAD
    if not preshape_ok(plan.preshape) or not all(within(g, 0.0, limits.MAX_GAIN) for g in plan.gains):
        return BAD
    if not within(plan.retraction_distance, 0.0, limits.MAX_RETRACTION_M):
        return BAD
    if not within(plan.force_setpoint, 0.0, limits.MAX_FORCE_SETPOINT_N):
        return BAD
    if plan.duration != 0.0 and not within(plan.duration, TICK_S, limits.MAX_EPISODE_S):
        return BAD
    if not approach_ok(plan.approach) or not on_table(plan.object_pose):
        return BAD
    return OK


def execute_expect(plan, sims: dict) -> str:
    """plan_expect, and BAD when the plan's start is beyond the arm's reach (refused at acceptance: an
    independent HandSimulator of the scene per variant and target, cached in `sims`)."""
    verdict = plan_expect(plan)
    if verdict != OK:
        return verdict
    variant = plan.object_variant or "primitive"
    key = (variant, plan.object_name)
    if key not in sims:
        sims[key] = HandSimulator([ObjectPlacement(n, PoseTuple(*p)) for n, p in SCENE], variant, plan.object_name,
                                  SimParams(arm_base_m=tuple(HAND_SIM["arm_base_m"].default),
                                            reach_m=HAND_SIM["reach_m"].default,
                                            wrist_offset_m=HAND_SIM["wrist_offset_m"].default))
    sim = sims[key]
    distance = sim.arm_distance_m(approach(plan.approach), table_pose(plan.object_pose))
    if abs(distance - sim.params.reach_m) < 1e-6:
        return ANY
    return BAD if distance > sim.params.reach_m else OK


def command_expect(msg, tick: int, plan_id: str) -> str:
    """Which counter of hand_sim's /diagnostics a command must land in: 'stale' (another plan or an
    older tick), 'future' (a tick not reached), 'rejected' (bad joint names or torques) or OK."""
    if msg.plan_id != plan_id or msg.tick < tick:
        return "stale"
    if msg.tick > tick:
        return "future"
    names = list(msg.joint_names)
    if names and sorted(names) != sorted(HAND_DOF_NAMES):
        return "rejected"
    effort = list(msg.effort)
    if len(effort) != 4 or not all(within(e, -lim, lim) for e, lim in zip(effort, limits.TORQUE_LIMIT_NM)):
        return "rejected"
    return OK


# ---------------------------------------------------------------------------- the test
def _diagnostics(msgs) -> dict | None:
    for msg in reversed(msgs):
        for status in msg.status:
            if status.name == "hand_sim":
                return {kv.key: kv.value for kv in status.values}
    return None


def test_fuzz_hand_sim(launch_node, launcher, graph, tmp_path):
    (tmp_path / "snapshots").mkdir()  # snapshot_dir: an existing folder (hand_sim creates none)
    process = launch_node("hand_sim", dict(PARAMS, snapshot_dir=str(tmp_path / "snapshots")), services=SERVICES)
    tally = Tally("hand_sim", tmp_path, SEED)
    results = graph.collect(GraspResult, "/grasp/result", EVENTS)
    tactile = graph.collect(TactileArray, "/hand/tactile", LOCKSTEP)
    diagnostics = graph.collect(DiagnosticArray, "/diagnostics", STATUS)
    commands = graph.node.create_publisher(HandCommand, "/hand/effort_command", LOCKSTEP)
    assert warm_up(graph, ResetScene, "/hand_sim/reset_scene", base_reset()).success

    def restore() -> None:
        answer = call(graph, tally, ResetScene, "/hand_sim/reset_scene", base_reset())
        if answer is not None and not answer.success:
            tally.fail("reset_scene", "a valid scene was refused", detail=answer.message)

    sims: dict = {}
    deadline = Deadline(2 * BURST_S)  # services and the command stream: two bursts
    bursts = [
        ("reset_scene", ResetScene, base_reset(), reset_expect, "success"),
        ("move_object", MoveObject, MoveObject.Request(object_name="mug", pose=TablePose(x=0.1, y=-0.06, phi=0.5)),
         move_expect, "success"),
        ("place_hand", PlaceHand, PlaceHand.Request(
            approach=ApproachVector(theta=0.0, standoff=0.25), preshape=[math.pi / 3, 0.0, 0.0, 0.0],
            use_believed_pose=True, believed_pose=TablePose()), place_expect, "outcome"),
        ("execute_grasp", ExecuteGrasp, ExecuteGrasp.Request(plan=orange_plan("fz", 50)),
         lambda req: execute_expect(req.plan, sims), "accepted"),
    ]
    for i, (name, srv, base, expect, field) in enumerate(bursts):
        for mutant in Mutator(base, SEED + i).mutants(COUNTS[name]):
            if deadline.over:
                break
            if not mutant.sendable:
                tally.unsendable(name)
                continue
            expected = expect(mutant.msg)
            answer = call(graph, tally, srv, f"/hand_sim/{name}", mutant.msg)
            if answer is None:
                break
            accepted = bool(getattr(answer, field))
            if not accepted and not answer.message:
                tally.fail(name, "refused without a reason", mutant)
            tally.record(name, accepted, expected, mutant, answer.message[:200])
            if accepted and name != "place_hand":
                restore()  # the scene (and any episode) back to the base for the next mutant
        assert process.alive, process.tail()

    # /hand/effort_command: one episode of as many ticks as mutants; per tick one mutant. A bad command
    # for the tick is dropped and counted and the tick steps on the last good torque (held); one for
    # another plan or tick is counted and the tick waits for a valid command. Each bad one lands in
    # exactly one counter: a shortfall is a bad command taken as good.
    mutants = Mutator(HandCommand(plan_id="fz-cmd", joint_names=list(HAND_DOF_NAMES), effort=CLOSE),
                      SEED + 10, skip=("header",)).mutants(COUNTS["effort_command"])
    sendable = [m for m in mutants if m.sendable]
    for m in mutants:
        if not m.sendable:
            tally.unsendable("effort_command")
    expected_counts = {"stale": 0, "future": 0, "rejected": 0}
    n_before, n_tac = len(results), len(tactile)
    wait_matched(graph, commands)
    answer = call(graph, tally, ExecuteGrasp, "/hand_sim/execute_grasp",
                  ExecuteGrasp.Request(plan=orange_plan("fz-cmd", len(sendable))))
    assert answer is not None and answer.accepted, answer
    for tick, mutant in enumerate(sendable):
        graph.spin_until(lambda: len(tactile) > n_tac and tactile[-1].tick >= tick, 10.0, f"the state of tick {tick}")
        msg = mutant.msg
        if "tick" not in mutant.paths:
            msg.tick = tick
        verdict = command_expect(msg, tick, "fz-cmd")
        commands.publish(msg)
        if verdict != OK:
            expected_counts[verdict] += 1
        if verdict in ("stale", "future"):  # not this tick's command: the tick still waits for one
            commands.publish(HandCommand(tick=tick, plan_id="fz-cmd", joint_names=list(HAND_DOF_NAMES), effort=CLOSE))
        tally.record("effort_command", verdict == OK, OK if verdict == OK else BAD, mutant)
    result = graph.wait_new(results, n_before, 30.0, "the fuzzed episode's result",
                            lambda r: r.plan_id == "fz-cmd")
    if result.timeouts or abs(result.sim_time - len(sendable) * TICK_S) > 1e-6:
        tally.fail("effort_command", "the episode skipped or stretched ticks",
                   detail=f"{result.timeouts} timeouts, sim_time {result.sim_time}")
    n_diag = len(diagnostics)
    graph.spin_until(lambda: (d := _diagnostics(diagnostics[n_diag:])) is not None and d["plan_id"] == "", 5.0,
                     "/diagnostics after the episode")
    diag = _diagnostics(diagnostics)
    got = {"stale": int(diag["stale_commands"]), "future": int(diag["future_commands"]),
           "rejected": int(diag["rejected_commands"])}
    if got != expected_counts:  # a shortfall is a bad command stepped the simulator: a silent accept
        tally.fail("effort_command", "drop counters differ", detail=f"expected {expected_counts}, got {got}")

    def episode(plan_id: str, ticks: int):
        """A valid episode under a trivial controller (constant torques); its GraspResult."""
        n_before, n_tac = len(results), len(tactile)
        answer = call(graph, tally, ExecuteGrasp, "/hand_sim/execute_grasp", ExecuteGrasp.Request(
            plan=orange_plan(plan_id, ticks)))
        assert answer is not None and answer.accepted, answer
        answered = -1

        def step() -> bool:
            nonlocal answered
            if len(tactile) > n_tac and tactile[-1].tick > answered:
                answered = tactile[-1].tick
                commands.publish(HandCommand(tick=answered, plan_id=plan_id, joint_names=list(HAND_DOF_NAMES),
                                             effort=CLOSE))
            return any(r.plan_id == plan_id for r in results[n_before:])

        graph.spin_until(step, 30.0, f"the result of episode {plan_id[:40]!r}")
        return next(r for r in results[n_before:] if r.plan_id == plan_id)

    # Plan ids become snapshot file names: none may land outside snapshot_dir (../, an absolute path);
    # one over limits.MAX_ID_CHARS (4 kB) is refused naming the bound, the node lives on.
    for plan_id in ("../escape", f"{tmp_path}/absolute_escape"):
        episode(plan_id, 5)
        tally.record("execute_grasp", True, ANY, None)
    answer = call(graph, tally, ExecuteGrasp, "/hand_sim/execute_grasp",
                  ExecuteGrasp.Request(plan=orange_plan(LONG_STRING, 5)))
    if answer is None or answer.accepted or f"more than the {limits.MAX_ID_CHARS} allowed" not in answer.message:
        tally.fail("execute_grasp", "a 4 kB plan id was not refused naming the bound", detail=str(answer)[:200])
    tally.record("execute_grasp", False, BAD, None)
    strays = [p for p in tmp_path.rglob("*.png") if tmp_path / "snapshots" not in p.parents]
    if strays:
        tally.fail("execute_grasp", "a snapshot was written outside snapshot_dir", detail=str(strays))

    # A valid episode after both bursts.
    final = episode("fz-final", 40)
    if final.outcome not in OUTCOMES or final.timeouts or abs(final.sim_time - 0.04) > 1e-6:
        tally.fail("execute_grasp", "a valid episode went wrong",
                   detail=f"{final.outcome} {final.message} timeouts {final.timeouts} sim_time {final.sim_time}")
    if not process.alive:
        tally.fail("hand_sim", "crash", detail=process.tail())
    tally.report()
    tally.check()
