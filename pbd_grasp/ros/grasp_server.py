"""hand_sim's side of the ExecuteGrasp action (`~/execute_grasp`): goals, cancels, feedback, results.

`GraspGoals` owns the rclpy ActionServer, the running goal's handle and the old ExecuteGrasp service of
the same name, a thin alias of the goal's start (same checks, same start; no feedback, no cancel; a
re-sent request of the running plan gets its first answer); the node keeps the episode.
- A goal starts its episode inside the goal callback (`start(plan)`, the node's own start), so a bad
  plan, an object not in the scene, a start beyond the arm's reach or a grasp already running is
  rejected at acceptance (the reason logged at WARN: the action protocol's goal response has no
  text), never accepted then failed. A second goal is rejected, not queued.
- A cancel of the running goal calls `cancel()` (the node stops the episode and opens the hand: outcome
  canceled); a cancel of a finished or unknown goal is rejected and changes nothing.
- Feedback (pbd_grasp.ros.grasp_action.FeedbackBuffer) goes out from the lane after a step, every
  FEEDBACK_RATE_HZ of simulated time and at most FEEDBACK_RATE_HZ of wall time: in lockstep the lane
  runs faster than real time, and every feedback costs its client's executor ~1-2 ms of CPU beside the
  lane's two processes (measured: a 5-s grasp's lane 1.9 s wall with 125 feedbacks, 1.7 s with the
  wall-time bound, as without feedback).
- The result: the episode's GraspResult with its error code (`result_of`), once `finished(result)`;
  a finished goal's result is kept RESULT_KEEP_S for a client's get_result.
"""
from __future__ import annotations

import functools
import time
from collections.abc import Callable

from pbd_grasp_msgs.action import ExecuteGrasp
from pbd_grasp_msgs.srv import ExecuteGrasp as ExecuteGraspService
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future

from pbd_grasp.ros.grasp_action import (
    ABORTED,
    FEEDBACK_RATE_HZ,
    SUCCEEDED,
    FeedbackBuffer,
    feedback_period_ticks,
    result_of,
    terminal_state,
)
from pbd_grasp.ros.messages import grasp_result_msg
from pbd_grasp.vocabulary import TICK_NS

RESULT_KEEP_S = 60  # a finished goal's result is kept this long for its client's get_result [s]


class GraspGoals:
    """The ExecuteGrasp action server of a node.

    Args:
        node: the serving node (hand_sim).
        start: start(plan_msg) starts the plan's episode (returns what it did) or raises ValueError naming
            why not.
        cancel: cancel() stops the running episode (True) or says there is none (False).
        first_answer: first_answer(plan_id) is the answer given to the running plan (None: another plan).
        clock: wall clock for the feedback's wall-time bound [s].
    """

    def __init__(self, node, start: Callable, cancel: Callable[[], bool], first_answer: Callable,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self._node, self._start, self._cancel, self._clock = node, start, cancel, clock
        self._first_answer = first_answer
        self._goal = None  # the running goal's ServerGoalHandle (None: idle, or an episode of the service)
        self._done = Future()  # the running episode's EpisodeResult
        self._feedback = FeedbackBuffer()
        self._every_ticks = feedback_period_ticks()
        self._next_tick = 0  # simulator tick of the next feedback
        self._next_wall_s = 0.0  # clock() of the next feedback
        ActionServer(node, ExecuteGrasp, "~/execute_grasp", self._result, goal_callback=self._goal_request,
                     handle_accepted_callback=self._goal_accepted, cancel_callback=self._cancel_request,
                     result_timeout=RESULT_KEEP_S)
        node.serve(ExecuteGraspService, "~/execute_grasp", self._service, "accepted")

    # ------------------------------------------------------------------ the node's episode
    def prepared(self) -> None:
        """An episode is about to run (or to end at once, e.g. a discarded approach): a new result."""
        self._done = Future()

    def begin(self, tick: int, force_setpoint_n: float) -> None:
        """The episode's lane starts at simulator tick `tick` with the plan's set-point [N]."""
        self._feedback.begin(tick, force_setpoint_n)
        self._next_tick, self._next_wall_s = tick, 0.0

    def status(self, phase: str, force_setpoint_n: float) -> None:
        """The controller's last status of the running episode (phase, set-point [N])."""
        self._feedback.status(phase, force_setpoint_n)

    def stepped(self, tick: int, read: Callable[[], tuple]) -> None:
        """After a step at simulator tick `tick`: the goal's feedback when due; read() gives the pad
        forces (3,) [N] and the hand-object contact count (called only then)."""
        if self._goal is None or tick < self._next_tick:
            return
        now = self._clock()
        if now < self._next_wall_s:
            return
        self._next_tick, self._next_wall_s = tick + self._every_ticks, now + 1.0 / FEEDBACK_RATE_HZ
        pads, contacts = read()
        self._goal.publish_feedback(self._feedback.fill(tick, tick * TICK_NS, pads, contacts))

    def finished(self, result) -> None:
        """The episode ended with EpisodeResult `result`: the goal (if any) takes its terminal state."""
        self._goal = None
        if not self._done.done():
            self._done.set_result(result)

    # ------------------------------------------------------------------ the callbacks
    def _service(self, req, res):
        """The service alias: the same start as a goal (a ValueError: refused with the reason)."""
        first = self._first_answer(req.plan.plan_id)
        res.message = first if first is not None else self._start(req.plan)
        res.accepted = True
        return res

    def _goal_request(self, goal) -> GoalResponse:
        """Start the goal's episode at once (so a bad plan is rejected at acceptance), or reject it."""
        try:
            self._start(goal.plan)
        except ValueError as exc:
            self._node.get_logger().warning(f"execute_grasp refused: {exc}")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _goal_accepted(self, goal_handle) -> None:
        """The goal of the episode just started: feedback goes to it, its result waits for the episode."""
        done = self._done
        if not done.done():
            self._goal = goal_handle
        goal_handle.execute(functools.partial(self._result, done))

    async def _result(self, done: Future, goal_handle):
        """The goal's terminal state and Result, once its episode ended (`done`)."""
        result = await done
        state = terminal_state(result.outcome)
        if state == SUCCEEDED:
            goal_handle.succeed()
        elif state == ABORTED:
            goal_handle.abort()
        else:
            goal_handle.canceled()
        return result_of(grasp_result_msg(result), result.evaluation is not None)

    def _cancel_request(self, goal_handle) -> CancelResponse:
        """Cancel the running goal (the node stops the episode); a finished or unknown one: rejected."""
        if goal_handle is not self._goal or not self._cancel():
            return CancelResponse.REJECT
        return CancelResponse.ACCEPT
