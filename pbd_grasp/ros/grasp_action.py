"""The ExecuteGrasp action's messages on both sides (hand_sim serves it, the commander sends goals).

- `result_of(grasp_result)`: the action's Result of a GraspResult (what /grasp/result carries) with
  its error code and message, and `terminal_state(outcome)`: which terminal state the goal takes
  (force closure: succeeded; canceled: canceled; everything else: aborted, as nav2's actions do);
- `FeedbackBuffer`: one Feedback message filled in place from the lane's numbers (no allocation per
  feedback but the middleware's own).
"""
from __future__ import annotations

from pbd_grasp_msgs.action import ExecuteGrasp

from pbd_grasp.vocabulary import (
    CANCELED,
    DISCARDS,
    FAILED,
    FORCE_CLOSURE,
    NS_PER_S,
    SIMULATION_ERROR,
    TICK_NS,
    TICK_S,
)

Result = ExecuteGrasp.Result
SUCCEEDED, ABORTED = "succeeded", "aborted"  # the goal's terminal states besides CANCELED
FEEDBACK_RATE_HZ = 25.0  # feedback per second of simulated time, and at most per second of wall time [Hz]


def error_code(outcome: str, evaluated: bool) -> int:
    """The Result error code of an episode's outcome; `evaluated`: the grasp was evaluated at the
    episode's end (a FAILED outcome without evaluation is ABORTED: no controller, scene reset)."""
    if outcome == FORCE_CLOSURE:
        return Result.NONE
    if outcome == CANCELED:
        return Result.CANCELED
    if outcome in DISCARDS:
        return Result.DISCARDED
    if outcome == SIMULATION_ERROR:
        return Result.SIMULATION_ERROR
    if outcome == FAILED and evaluated:
        return Result.NO_FORCE_CLOSURE
    return Result.ABORTED  # every other end the cell made (no controller, controller lost, scene reset)


def result_of(grasp_result, evaluated: bool) -> Result:
    """The action Result of a pbd_grasp_msgs/GraspResult (`evaluated`: see error_code)."""
    code = error_code(grasp_result.outcome, evaluated)
    return Result(result=grasp_result, error_code=code,
                  error_msg="" if code == Result.NONE else f"{grasp_result.outcome}: {grasp_result.message}")


def terminal_state(outcome: str) -> str:
    """SUCCEEDED, ABORTED or CANCELED: the goal's state for an episode that ended with `outcome`."""
    if outcome == FORCE_CLOSURE:
        return SUCCEEDED
    return CANCELED if outcome == CANCELED else ABORTED


class FeedbackBuffer:
    """One ExecuteGrasp.Feedback, refilled for every feedback of an episode."""

    def __init__(self) -> None:
        self.msg = ExecuteGrasp.Feedback()
        self.first_tick = 0

    def begin(self, tick: int, force_setpoint_n: float) -> None:
        """An episode starts at simulator tick `tick`; its plan's set-point until the controller says."""
        self.first_tick = tick
        msg = self.msg
        msg.phase = ""
        msg.force_setpoint = float(force_setpoint_n)

    def status(self, phase: str, force_setpoint_n: float) -> None:
        """The controller's last status (ControllerStatus.phase, .force_setpoint [N])."""
        self.msg.phase = phase
        self.msg.force_setpoint = float(force_setpoint_n)

    def fill(self, tick: int, stamp_ns: int, pad_forces_n, contacts: int) -> ExecuteGrasp.Feedback:
        """The feedback of simulator tick `tick` stamped `stamp_ns` [ns], pad forces (3,) [N] and the
        hand-object contact count."""
        msg = self.msg
        msg.stamp.sec, msg.stamp.nanosec = divmod(stamp_ns, NS_PER_S)
        msg.tick = tick - self.first_tick
        msg.episode_time = msg.tick * TICK_S
        f1, f2, f3 = float(pad_forces_n[0]), float(pad_forces_n[1]), float(pad_forces_n[2])
        msg.pad_forces[0], msg.pad_forces[1], msg.pad_forces[2] = f1, f2, f3
        msg.pad_force_sum = f1 + f2 + f3
        msg.contacts = contacts
        return msg


def feedback_period_ticks(rate_hz: float = FEEDBACK_RATE_HZ) -> int:
    """Ticks between two feedback messages at rate_hz of simulated time."""
    return max(1, int(round(NS_PER_S / (rate_hz * TICK_NS))))
