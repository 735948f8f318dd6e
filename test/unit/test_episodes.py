"""The nodes' logic without rclpy: hand_sim's SimEpisodes and hybrid_controller's ControllerEpisodes run
the lockstep protocol in process through the lane's CDR bytes, as the two nodes do over DDS, and give
the grasp the in-process sweep episode (run_episode) gives."""
import math

import numpy as np
import pytest

from pbd_grasp.control import Watchdog
from pbd_grasp.infra import cdr
from pbd_grasp.lane import lockstep
from pbd_grasp.lane.lockstep import PacerSettings
from pbd_grasp.learning.controller_episodes import ControllerEpisodes
from pbd_grasp.learning.execution import run_episode
from pbd_grasp.learning.sim_episodes import SimEpisodes, command_order
from pbd_grasp.parameters.hybrid_controller import configured_law
from pbd_grasp.planning.mapping import GraspScheme, PlannedGrasp
from pbd_grasp.sim import HandSimulator
from pbd_grasp.vocabulary import (
    CANCELED,
    DISCARDED_TABLE,
    FAILED,
    FORCE_CLOSURE,
    HAND_DOF_NAMES,
    JOINT_NAMES,
    NS_PER_S,
    PAD_NAMES,
    PLACED,
    TICK_NS,
    Approach,
    ObjectPlacement,
    TablePose,
)

SCENE = [ObjectPlacement("rice_box", TablePose(0.0, 0.0))]
SIDE = Approach(math.pi / 2, 0.0, 0.0)  # from the side, fingers across the box's 6 cm depth


@pytest.fixture(scope="module")
def params():
    return configured_law("hybrid")


def wrap(duration_s, approach=SIDE):
    return PlannedGrasp(GraspScheme("wrap", "power", (0.0, 0.0, 0.0, 0.0), duration_s=duration_s), "rice_box",
                        approach)


class Cell:
    """A SimEpisodes whose I/O is recorded."""

    def __init__(self):
        self.states, self.results, self.rejections = [], [], []
        self.sim = HandSimulator(list(SCENE))
        self.episodes = SimEpisodes(self.sim, list(SCENE), PacerSettings(), send_state=self.states.append,
                                    resend=lambda: None, rejected=lambda n, why: self.rejections.append((n, why)),
                                    stepped=lambda: None, finished=self.results.append, snapshot=lambda plan_id: None)

    def start(self, plan, plan_id="p1"):
        placed = self.episodes.prepare(plan_id, plan, "primitive")
        if placed == PLACED:
            self.episodes.begin(PacerSettings())
            self.episodes.send_current()
        return placed


def run_lockstep(cell, loop, plan, plan_id="p1", corrupt_tick=None):
    """Both sides of the lane in process until hand_sim's episode ends; corrupt_tick: that tick's command
    gets a NaN effort. Returns the EpisodeResult."""
    js, tac, commands = cdr.joint_state(JOINT_NAMES), cdr.tactile(PAD_NAMES), cdr.CommandCodec(HAND_DOF_NAMES)
    loop.begin(plan_id, plan, plan.scheme.duration_s, 5.0, None)
    assert cell.start(plan, plan_id) == PLACED
    while cell.episodes.running:
        state = cell.states.pop()
        stamp = divmod(state.tick * TICK_NS, NS_PER_S)
        assert loop.joint_fields(js.unpack(js.pack(stamp, state.joint_positions_rad))) == lockstep.WAIT
        assert loop.tactile_fields(tac.unpack(tac.pack(stamp, (state.tick,), state.tactile_n))) == lockstep.STEP
        command = commands.unpack(loop.step())
        loop.record()
        effort = list(command.effort)
        if command.tick == corrupt_tick:
            effort[1] = math.nan
        cell.episodes.command(command.plan_id, command.tick, command.joint_names, effort)
    assert not cell.states
    return cell.results[-1]


def test_the_nodes_logic_in_lockstep_grasps_as_the_sweep_episode(params):
    cell = Cell()
    result = run_lockstep(cell, ControllerEpisodes("hybrid", params, Watchdog()), wrap(2.0))
    reference, _ = run_episode(HandSimulator(list(SCENE)), wrap(2.0), params=params)
    assert result.outcome == reference.outcome == FORCE_CLOSURE
    assert result.state.tick == 2000 and result.timeouts == 0
    # the law's time is the stamp (tick x 1 ms) in lockstep, MuJoCo's summed time in run_episode
    assert result.evaluation.epsilon_l1 == pytest.approx(reference.epsilon_l1, rel=1e-6)
    np.testing.assert_allclose(result.state.q_rad, reference.final_q_rad, atol=1e-6)


def test_a_bad_command_is_dropped_counted_and_the_last_one_held(params):
    cell = Cell()
    result = run_lockstep(cell, ControllerEpisodes("hybrid", params, Watchdog()), wrap(0.2), corrupt_tick=50)
    assert cell.rejections and cell.rejections[0][0] == 1 and "nan" in cell.rejections[0][1].lower()
    assert cell.episodes.rejected == 1 and result.state.tick == 200
    warn, _message, values = cell.episodes.diagnostics()
    assert warn and dict(values)["rejected_commands"] == 1


def test_a_command_of_another_plan_is_not_stepped_on(params):
    cell = Cell()
    assert cell.start(wrap(0.2)) == PLACED
    cell.states.clear()
    cell.episodes.command("another plan", 0, HAND_DOF_NAMES, [0.0, 0.1, 0.1, 0.1])
    assert cell.sim.tick == 0 and not cell.states and cell.episodes.running
    cell.episodes.abort("test over")
    assert cell.results[-1].outcome == FAILED and cell.results[-1].evaluation is None
    assert "aborted: test over" in cell.results[-1].message and not cell.episodes.running


def test_a_discarded_approach_ends_the_episode_at_once():
    cell = Cell()
    below = Approach(math.pi, 0.0, 0.0, standoff=0.25)  # from below: through the table
    assert cell.start(wrap(0.2, below)) == DISCARDED_TABLE
    cell.episodes.finish(DISCARDED_TABLE, cell.sim.placement_message)
    assert cell.results[-1].outcome == DISCARDED_TABLE and not cell.episodes.running


def test_a_start_beyond_the_arms_reach_is_refused_before_the_episode():
    cell = Cell()
    far = Approach(0.0, 0.0, 0.0, standoff=1.5)  # the arm's reach ends well before
    with pytest.raises(ValueError, match=r"reach 1\.\d+ m from its shoulder .* beyond its reach of 1\.0 m"):
        cell.start(wrap(0.2, far))
    assert not cell.episodes.running and not cell.results


def test_a_canceled_episode_opens_the_hand_and_ends_canceled():
    cell = Cell()
    cell.start(wrap(0.2))
    for tick in range(60):
        cell.episodes.command("p1", tick, HAND_DOF_NAMES, (0.0, 0.3, 0.3, 0.3))
    assert cell.sim.state().q_rad[1:].max() > 0.05  # closing
    cell.episodes.cancel("canceled by the client")
    result = cell.results[-1]
    assert result.outcome == CANCELED and result.evaluation is None and not cell.episodes.running
    assert result.state.q_rad[1:].max() == 0.0 and not result.state.qd_rad_s.any()  # open and at rest
    cell.episodes.cancel("again")  # idle: nothing happens
    assert len(cell.results) == 1


def test_command_order_names_the_standard_order_a_permutation_or_nothing():
    assert command_order(()) == () and command_order(HAND_DOF_NAMES) == ()
    assert command_order(tuple(reversed(HAND_DOF_NAMES))) == (3, 2, 1, 0)
    assert command_order(("spread", "f1")) is None


def test_the_controller_refuses_malformed_states_naming_them(params):
    loop = ControllerEpisodes("hybrid", params, Watchdog())
    loop.begin("p1", wrap(0.2), 0.2, 5.0, None)
    assert loop.joint_state(0, 0, ["spread"], [0.0]) == lockstep.REJECT
    assert loop.tactile(0, 0, 0, [], [1.0, 2.0]) == lockstep.REJECT
    assert loop.joints(0, NS_PER_S, (0.0, 0.0, 0.0, 0.0)) == lockstep.REJECT
    report = loop.report()
    assert report.rejected_inputs == 3 and report.last_rejection.startswith("/hand/joint_states: ")
    warn, _message, values = loop.diagnostics(report)
    assert warn and dict(values)["rejected_inputs"] == 3
