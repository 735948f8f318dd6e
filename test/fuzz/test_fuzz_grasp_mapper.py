"""Message fuzzer, grasp_mapper: /grasp_mapper/plan_grasp and /demo/event. An accepted request or event
must give an executable plan; afterwards a valid event still gives the mapped plan."""
from __future__ import annotations

from fuzz_harness import (
    BAD,
    OK,
    Deadline,
    LogWatch,
    Tally,
    call,
    fuzz_seed,
    on_table,
    poll_until,
    wait_matched,
    warm_up,
)
from fuzz_values import Mutator
from pbd_grasp_msgs.msg import DemonstrationEvent, GraspPlan, HumanGrasp, TablePose
from pbd_grasp_msgs.srv import PlanGrasp
from test_fuzz_hand_sim import plan_expect

from pbd_grasp.glove.hand_model import GRASP_TYPES
from pbd_grasp.graph.client import GraphTimeout
from pbd_grasp.robot import limits
from pbd_grasp.ros.qos import EVENTS, LATCHED
from pbd_grasp.vocabulary import OBJECTS

SEED = fuzz_seed(14)
COUNTS = {"plan_grasp": 300, "event": 220}


def human_expect(grasp) -> str:
    """The grasp the mapper reads: grasp_type, or (when empty) the Cutkosky number; the rest is ANY."""
    if grasp.grasp_type:
        return OK if grasp.grasp_type in GRASP_TYPES else BAD
    return OK if grasp.cutkosky_number in GRASP_TYPES.values() else BAD


def request_expect(grasp, object_name, pose, plan_id: str) -> str:
    # plan_id: the demonstration's id that becomes the plan's, which every node bounds (limits.MAX_ID_CHARS)
    if object_name not in OBJECTS or not on_table(pose) or len(plan_id) > limits.MAX_ID_CHARS:
        return BAD
    return human_expect(grasp)


def _grasp() -> HumanGrasp:
    return HumanGrasp(demonstration_id="d1", grasp_type="tripod", cutkosky_number=14, confidence=0.9,
                      class_names=list(GRASP_TYPES), class_scores=[0.1] * len(GRASP_TYPES))


def _plan_ok(tally, target, plan, mutant) -> None:
    """An answered plan must be executable by hand_sim (the node's output is in bounds)."""
    if plan_expect(plan, scene_names=OBJECTS) != OK:
        tally.fail(target, "the plan it answered is not executable", mutant, f"{plan}"[:300])


def test_fuzz_grasp_mapper(launch_node, launcher, graph, tmp_path):
    process = launch_node("grasp_mapper", {"experience_db_path": str(tmp_path / "none.sqlite")},
                          topics=["/grasp/plan"], services=["/grasp_mapper/plan_grasp"])
    tally = Tally("grasp_mapper", tmp_path, SEED)
    plans = graph.collect(GraspPlan, "/grasp/plan", LATCHED)
    events = graph.node.create_publisher(DemonstrationEvent, "/demo/event", EVENTS)
    base = PlanGrasp.Request(grasp=_grasp(), object_name="mug", object_pose=TablePose(x=0.1, y=-0.1, phi=0.3))
    assert warm_up(graph, PlanGrasp, "/grasp_mapper/plan_grasp", base).success
    deadline = Deadline()

    for mutant in Mutator(base, SEED).mutants(COUNTS["plan_grasp"]):
        if deadline.over:
            break
        if not mutant.sendable:
            tally.unsendable("plan_grasp")
            continue
        req = mutant.msg
        answer = call(graph, tally, PlanGrasp, "/grasp_mapper/plan_grasp", req)
        if answer is None:
            break
        if not answer.success and not answer.message:
            tally.fail("plan_grasp", "refused without a reason", mutant)
        if answer.success:
            _plan_ok(tally, "plan_grasp", answer.plan, mutant)
        tally.record("plan_grasp", answer.success, request_expect(req.grasp, req.object_name, req.object_pose,
                                                                    req.grasp.demonstration_id),
                     mutant, answer.message[:200])

    wait_matched(graph, events)
    watch = LogWatch(process.log_path)
    base_event = DemonstrationEvent(demonstration_id="ev", object_name="mug", grasp=_grasp(),
                                    from_pose=TablePose(x=0.1), to_pose=TablePose(x=-0.1, y=0.2, phi=0.5))
    for i, mutant in enumerate(Mutator(base_event, SEED + 1, skip=("demonstration_id",)).mutants(COUNTS["event"])):
        if deadline.over:
            break
        if not mutant.sendable:
            tally.unsendable("event")
            continue
        event = mutant.msg
        event.demonstration_id = plan_id = f"ev-{i}"
        n = len(plans)
        events.publish(event)

        def answered() -> bool:
            return any(p.plan_id == plan_id for p in plans[n:]) or f"'{plan_id}' not planned" in watch.poll()[-5000:]

        try:
            poll_until(graph, answered, 5.0, f"event {plan_id} planned or refused")
        except GraphTimeout:
            tally.fail("event", "neither planned nor refused (hang)", mutant)
            break
        planned = [p for p in plans[n:] if p.plan_id == plan_id]
        if planned:
            _plan_ok(tally, "event", planned[0], mutant)
        tally.record("event", bool(planned), request_expect(event.grasp, event.object_name, event.to_pose,
                                                                     event.demonstration_id), mutant)

    # A valid event still gives the mapped plan (test_grasp_mapper_node's numbers).
    n = len(plans)
    events.publish(DemonstrationEvent(demonstration_id="final", object_name="mug", grasp=_grasp(),
                                      from_pose=TablePose(x=0.1), to_pose=TablePose(x=-0.1, y=0.2, phi=0.5)))
    poll_until(graph, lambda: any(p.plan_id == "final" for p in plans[n:]), 10.0, "the valid event's plan")
    plan = next(p for p in plans[n:] if p.plan_id == "final")
    got = (plan.human_grasp, plan.barrett_grasp, plan.strategy, plan.object_pose.x, plan.object_pose.y,
           plan.retractions)
    if got != ("tripod", "precision_disc", "precision", -0.1, 0.2, 6):
        tally.fail("event", "a valid event got a wrong plan", detail=str(got))
    if not process.alive:
        tally.fail("grasp_mapper", "crash", detail=process.tail())
    tally.report()
    tally.check()
