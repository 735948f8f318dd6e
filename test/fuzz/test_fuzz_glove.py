"""Message fuzzer, glove: /glove/start_demonstration. An accepted request streams a whole demonstration
(~10 s) during which every other request is refused as busy, so the mutants the oracle finds out of
bound go first, while the node is idle (each must be refused with the reason), then one valid request
(it must stream: ground truth and samples), then the in-bound mutants (refused as busy)."""
from __future__ import annotations

from fuzz_harness import ANY, BAD, OK, Deadline, Tally, call, fuzz_seed, on_table, poll_until, warm_up
from fuzz_values import Mutator
from pbd_grasp_msgs.msg import HumanGrasp, TablePose
from pbd_grasp_msgs.srv import StartDemonstration
from sensor_msgs.msg import JointState

from pbd_grasp.glove.demonstration import generate_demonstration
from pbd_grasp.glove.demonstrator import Variability
from pbd_grasp.glove.hand_model import GRASP_NAMES
from pbd_grasp.ros.qos import EVENTS, STREAM, reader
from pbd_grasp.vocabulary import OBJECTS
from pbd_grasp.vocabulary import TablePose as TP

SEED = fuzz_seed(17)
COUNT = 560
SERVICE = "/glove/start_demonstration"


def start_expect(req) -> str:
    if req.grasp_type not in GRASP_NAMES or req.object_name not in OBJECTS:
        return BAD
    return OK if on_table(req.from_pose) and on_table(req.to_pose) else BAD


def _base() -> StartDemonstration.Request:
    return StartDemonstration.Request(grasp_type="power_sphere", object_name="orange",
                                      from_pose=TablePose(x=0.1, y=0.0), to_pose=TablePose(x=-0.1, y=0.1),
                                      demonstrator=1001, seed=5)


def test_fuzz_glove(launch_node, launcher, graph, tmp_path):
    process = launch_node("glove", topics=["/glove/joint_states"], services=[SERVICE])
    tally = Tally("glove", tmp_path, SEED)
    truth = graph.collect(HumanGrasp, "/glove/ground_truth", EVENTS)
    samples = graph.collect(JointState, "/glove/joint_states", reader(STREAM))
    refused = warm_up(graph, StartDemonstration, SERVICE, StartDemonstration.Request(grasp_type="fist"))
    assert not refused.accepted and "fist" in refused.message
    deadline = Deadline()
    mutants = []
    for mutant in Mutator(_base(), SEED).mutants(COUNT):
        if mutant.sendable:
            mutants.append((start_expect(mutant.msg), mutant))
        else:
            tally.unsendable("start_demonstration")
    bad = [m for m in mutants if m[0] == BAD]
    good = [m for m in mutants if m[0] != BAD]

    for verdict, mutant in bad:  # idle: each must be refused for its own fields
        if deadline.over:
            break
        answer = call(graph, tally, StartDemonstration, SERVICE, mutant.msg)
        if answer is None:
            break
        if not answer.accepted and (not answer.message or "already" in answer.message):
            tally.fail("start_demonstration", "refused without its reason", mutant, answer.message)
        tally.record("start_demonstration", answer.accepted, verdict, mutant, answer.message[:200])
        if answer.accepted:
            break  # streaming now: the rest would be refused as busy
    assert process.alive, process.tail()

    # The valid request streams a demonstration.
    n_truth, n_samples = len(truth), len(samples)
    answer = call(graph, tally, StartDemonstration, SERVICE, _base())
    if answer is None or not answer.accepted or not 5.0 < answer.duration < 15.0:
        tally.fail("start_demonstration", "a valid request was not accepted", detail=str(answer))
    else:
        try:
            poll_until(graph, lambda: any(t.demonstration_id == answer.demonstration_id for t in truth[n_truth:])
                       and len(samples) - n_samples >= 100, 10.0, "the demonstration's ground truth and samples")
        except Exception as exc:  # noqa: BLE001 - reported
            tally.fail("start_demonstration", "the accepted demonstration did not stream", detail=str(exc))

    for verdict, mutant in good:  # streaming: each is refused as busy, with that reason
        if deadline.over:
            break
        answer = call(graph, tally, StartDemonstration, SERVICE, mutant.msg)
        if answer is None:
            break
        if answer.accepted or "already" not in answer.message:
            tally.fail("start_demonstration", "not refused as busy while streaming", mutant, answer.message)
        tally.record("start_demonstration", answer.accepted, ANY, mutant, answer.message[:200])
    # What the busy node could not show: the in-bound extremes of demonstrator and seed (any uint32)
    # generate a demonstration (the node's own call, in this process).
    extremes = {(int(m.msg.demonstrator), int(m.msg.seed)) for _, m in good
                if {"demonstrator", "seed"} & set(m.paths)}
    for demonstrator, seed in sorted(extremes):
        try:
            generate_demonstration("power_sphere", "orange", TP(0.1, 0.0), TP(-0.1, 0.1), demonstrator, seed,
                                   Variability.default(), 100.0)
        except Exception as exc:  # noqa: BLE001 - the request would have been accepted, then failed
            tally.fail("start_demonstration", f"demonstrator {demonstrator}, seed {seed}: {exc}"[:200])
    if not process.alive:
        tally.fail("glove", "crash", detail=process.tail())
    tally.report()
    tally.check()
