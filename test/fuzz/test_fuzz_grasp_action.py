"""Message fuzzer, hand_sim's ExecuteGrasp action: goal requests (mutants of a valid plan) and cancel
requests (mutants of a cancel of a running goal, of unknown goal ids and stamps), the way
test_fuzz_hand_sim fuzzes the services. A goal hand_sim can execute is accepted, any other rejected
(the oracle is test_fuzz_hand_sim's execute_expect: plan_expect plus the arm's reach); an accepted goal is canceled at
once and must end canceled; every cancel request is answered. After the bursts the node is alive and
a valid goal is accepted and canceled again."""
from __future__ import annotations

from action_msgs.srv import CancelGoal
from fuzz_harness import ANY, BAD, OK, Deadline, Tally, call, fuzz_seed, warm_up
from fuzz_values import Mutator
from pbd_grasp_msgs.action import ExecuteGrasp
from pbd_grasp_msgs.srv import ResetScene
from rclpy.action import ActionClient
from test_fuzz_hand_sim import PARAMS, base_reset, execute_expect, orange_plan

from pbd_grasp.graph.client import GraphTimeout
from pbd_grasp.vocabulary import CANCELED, DISCARDS

SEED = fuzz_seed(31)
COUNTS = {"goal": 280, "cancel": 330}
ACTION = "/hand_sim/execute_grasp"
ANSWER_S = 10.0  # a goal or cancel request unanswered this long is a hang [s]


def test_fuzz_grasp_action(launch_node, graph, tmp_path):
    process = launch_node("hand_sim", PARAMS, services=["/hand_sim/reset_scene"])
    tally = Tally("hand_sim_action", tmp_path, SEED)
    assert warm_up(graph, ResetScene, "/hand_sim/reset_scene", base_reset()).success
    client = ActionClient(graph.node, ExecuteGrasp, ACTION)
    graph.spin_until(client.server_is_ready, 30.0, "the ExecuteGrasp action server")
    sims: dict = {}

    def send(goal):
        """The goal's ClientGoalHandle, None when unanswered (a hang)."""
        future = client.send_goal_async(goal)
        try:
            graph.spin_until(future.done, ANSWER_S, "goal response")
        except GraphTimeout:
            tally.fail("goal", f"hang (no answer within {ANSWER_S} s)")
            return None
        return future.result()

    def cancel_and_check(handle, mutant) -> None:
        """Cancel an accepted goal; its result must say canceled, or (the cancel not taken) the discard
        outcome of an approach that ended the episode at acceptance."""
        future = handle.cancel_goal_async()
        graph.spin_until(future.done, ANSWER_S, "cancel response")
        taken = bool(future.result().goals_canceling)
        result = handle.get_result_async()
        graph.spin_until(result.done, ANSWER_S, "result of a canceled goal")
        outcome = result.result().result.result.outcome
        if outcome != (CANCELED if taken else outcome if outcome in DISCARDS else CANCELED):
            tally.fail("goal", "an accepted goal canceled at once did not end canceled", mutant,
                       f"{outcome}, cancel {'taken' if taken else 'refused'}")

    deadline = Deadline()
    for mutant in Mutator(ExecuteGrasp.Goal(plan=orange_plan("fza", 200)), SEED).mutants(COUNTS["goal"]):
        if deadline.over:
            break
        if not mutant.sendable:
            tally.unsendable("goal")
            continue
        expected = execute_expect(mutant.msg.plan, sims)
        handle = send(mutant.msg)
        if handle is None:
            break
        tally.record("goal", handle.accepted, expected, mutant)
        if handle.accepted:
            cancel_and_check(handle, mutant)
        assert process.alive, process.tail()

    # Cancel requests: a running goal's (its id, then mutated ids and stamps). Every one is answered;
    # only the running goal's id cancels it.
    running = send(ExecuteGrasp.Goal(plan=orange_plan("fzc", 200)))
    assert running is not None and running.accepted
    base = CancelGoal.Request()
    base.goal_info.goal_id = running.goal_id
    deadline = Deadline()
    canceled = False
    for mutant in Mutator(base, SEED + 1).mutants(COUNTS["cancel"]):
        if deadline.over:
            break
        if not mutant.sendable:
            tally.unsendable("cancel")
            continue
        info = mutant.msg.goal_info
        zero_id, zero_stamp = not any(info.goal_id.uuid), info.stamp.sec == 0 and info.stamp.nanosec == 0
        ours = bytes(info.goal_id.uuid) == bytes(running.goal_id.uuid)
        # the action protocol: its id cancels it, a zero id with a zero stamp every goal, any stamp the
        # goals accepted at or before it (ANY: the stamp against the acceptance time)
        if canceled:
            expected = BAD
        elif ours or (zero_id and zero_stamp):
            expected = OK
        else:
            expected = BAD if zero_stamp else ANY
        answer = call(graph, tally, CancelGoal, f"{ACTION}/_action/cancel_goal", mutant.msg, ANSWER_S)
        if answer is None:
            break
        took = bool(answer.goals_canceling)
        tally.record("cancel", took, expected, mutant, f"return code {answer.return_code}")
        canceled = canceled or took
        assert process.alive, process.tail()
    if canceled:
        result = running.get_result_async()
        graph.spin_until(result.done, ANSWER_S, "result of the canceled goal")
        if result.result().result.result.outcome != CANCELED:
            tally.fail("cancel", "the canceled goal did not end canceled")
    else:
        cancel_and_check(running, None)

    final = send(ExecuteGrasp.Goal(plan=orange_plan("fz-final", 200)))
    if final is None or not final.accepted:
        tally.fail("goal", "a valid goal was rejected after the bursts")
    else:
        cancel_and_check(final, None)
    if not process.alive:
        tally.fail("hand_sim", "crash", detail=process.tail())
    tally.report()
    tally.check()
