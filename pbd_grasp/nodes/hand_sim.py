"""Node `hand_sim`: the MuJoCo cell (pbd_grasp.sim.HandSimulator) behind ROS topics and services.

One episode per goal of the ExecuteGrasp action hand_sim/execute_grasp (pbd_grasp.ros.grasp_action; the
old ExecuteGrasp service of the same name is a thin alias of its goal: same checks, same start, no
feedback): the scene is reset (last ResetScene/MoveObject state, target =
plan.object_name), the hand is placed on the plan's approach for the believed pose plan.object_pose
(precision: retracted), the plan goes out on /hand/episode (latched), then the lockstep protocol of
pbd_grasp.lane.lockstep runs at 1 kHz of simulated time (`realtime:=true` paces it to the wall clock) until
plan.duration; the result (outcome, quality, contacts) goes out on /grasp/result and as the goal's
result. A goal is rejected at acceptance (the reason logged at WARN) when the plan is bad, the object is
not in the scene, the start is beyond the arm's reach or another grasp runs; a cancel stops the episode
and opens the hand (outcome canceled); feedback goes out every FEEDBACK period of simulated time from the
lane (after the state of the tick went out). The scene and the
episodes are pbd_grasp.learning.sim_episodes.SimEpisodes. The 1 kHz path runs on a FastLane
(pbd_grasp.ros.lockstep_io); services, the camera timer and the rest on the executor.
Camera images (/camera/image_raw, /camera/camera_info) are rendered at camera_rate_hz while idle.
/scene/markers (visualization_msgs/MarkerArray, frame world, pbd_grasp.viz.markers) shows the table,
the objects, the hand's links, the contacts with their forces and the current plan's approach, when
pbd_grasp.viz.scene_feed says it is due (every 1 / markers_rate_hz of simulated time during an
episode, on every change, once a second while idle); it is built after the next state went out
(lockstep) or while the state is held for its release (real time), as CDR bytes (~0.2-0.4 ms for
45-75 markers; /diagnostics reports the mean and the largest).
Bad requests are refused with the reason (logged once); bad commands are dropped, counted and reported
in /diagnostics (the last good command is held).
"""
from __future__ import annotations

import functools

from diagnostic_msgs.msg import DiagnosticArray
from pbd_grasp_msgs.action import ExecuteGrasp as ExecuteGraspAction
from pbd_grasp_msgs.msg import ControllerStatus, GraspPlan, GraspResult, HandCommand
from pbd_grasp_msgs.srv import ExecuteGrasp, MoveObject, PlaceHand, ResetScene
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

from pbd_grasp.infra.cdr import LaneCommand
from pbd_grasp.learning.sim_episodes import EpisodeResult, SimEpisodes, save_snapshot
from pbd_grasp.parameters.hand_sim import PACER, SCHEMA, initial_objects, pacer_settings, sim_params
from pbd_grasp.ros.cell_node import CellNode, RateLimitedLog, enable_realtime, run_node
from pbd_grasp.ros.grasp_action import (
    ABORTED,
    SUCCEEDED,
    FeedbackBuffer,
    feedback_period_ticks,
    result_of,
    terminal_state,
)
from pbd_grasp.ros.lockstep_io import FastLane, StatePublisher, command_subscription
from pbd_grasp.ros.messages import (
    approach,
    camera_msgs,
    diagnostics_msg,
    grasp_result_msg,
    plan_from_msg,
    pose_msg,
    scene_objects,
    table_pose,
)
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import CAMERA, EVENTS, LATCHED, MARKERS, STATUS, reader
from pbd_grasp.sim import HandSimulator
from pbd_grasp.viz.markers import plan_markers
from pbd_grasp.viz.scene_feed import SceneFeed
from pbd_grasp.vocabulary import PLACED, TICK_NS

DIAGNOSTICS_PERIOD_S = 1.0  # /diagnostics while the node runs [s]
RESULT_KEEP_S = 60  # a finished goal's result is kept this long for its client's get_result [s]


class HandSimNode(CellNode):
    """Thin wrapper: services and the lockstep loop around one HandSimulator (SimEpisodes)."""

    def __init__(self) -> None:
        super().__init__("hand_sim")
        self.p = declare(self, SCHEMA, self._apply)
        p = self.p
        objects = initial_objects(p)
        self.sim = HandSimulator(objects, p["variant"], params=sim_params(p))
        self.state_out = StatePublisher(self)
        self.cell = SimEpisodes(self.sim, objects, pacer_settings(p), send_state=self._send_state,
                                resend=self.state_out.republish, rejected=self._rejected,
                                stepped=self._stepped, finished=self._publish_result, snapshot=self._snapshot)
        self.episode_pub = self.create_publisher(GraspPlan, "hand/episode", LATCHED)
        self.result_pub = self.create_publisher(GraspResult, "grasp/result", EVENTS)
        self.image_pub = self.create_publisher(Image, "camera/image_raw", CAMERA)
        self.info_pub = self.create_publisher(CameraInfo, "camera/camera_info", CAMERA)
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", STATUS)
        self.markers_pub = self.create_publisher(MarkerArray, "scene/markers", MARKERS)
        self.create_subscription(ControllerStatus, "controller/status", self._on_status, reader(STATUS))
        self.cmd_sub = command_subscription(self, self._on_command)
        self.serve(ResetScene, "~/reset_scene", self._reset_scene)
        self.serve(MoveObject, "~/move_object", self._move_object)
        self.serve(PlaceHand, "~/place_hand", self._place_hand)
        self.serve(ExecuteGrasp, "~/execute_grasp", self._execute_grasp, "accepted")
        self._goal = None  # the running goal's ServerGoalHandle (None: idle, or an episode of the service)
        self._episode_done = Future()  # the running episode's EpisodeResult
        self._feedback = FeedbackBuffer()
        self._feedback_every = feedback_period_ticks()
        self._feedback_next = 0  # simulator tick of the next feedback
        # (the node keeps the server; each goal's execute callback is given when it is accepted)
        ActionServer(self, ExecuteGraspAction, "~/execute_grasp", self._goal_result,
                     goal_callback=self._goal_request, handle_accepted_callback=self._goal_accepted,
                     cancel_callback=self._cancel_request, result_timeout=RESULT_KEEP_S)
        self._camera_timer = None
        self._start_camera()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)

        self._errors = RateLimitedLog(self.get_logger())
        self.feed = SceneFeed(self.sim.model, p["markers_rate_hz"])
        self.get_logger().info(f"hand_sim ready: {self.sim.names} ({self.sim.variant})")

    # ------------------------------------------------------------------ parameters
    def _apply(self, name: str, value) -> None:
        """A dynamic parameter changed (ros2 param set): make it take effect."""
        if name in PACER and not self.cell.running:
            self.cell.pacer.settings = pacer_settings(self.p)
        elif name == "camera_rate_hz":
            self._start_camera()
        elif name == "markers_rate_hz":
            self.feed.set_rate(value, self.sim.tick)

    def _start_camera(self) -> None:
        self._camera_timer = self.retimer(self._camera_timer, self.p["camera_rate_hz"], self._publish_camera)

    # ------------------------------------------------------------------ services (ValueError: refused)
    def _reset_scene(self, req, res):
        objects = scene_objects(req.object_names, req.poses)
        res.message = self.cell.reset_scene(objects, req.variant or self.sim.variant, req.target or None)
        self.feed.scene_changed(self.sim.model, plan_markers=[])
        res.success = True
        return res

    def _move_object(self, req, res):
        pose = table_pose(req.pose)
        self.cell.move_object(req.object_name, pose)
        self.feed.scene_changed(self.sim.model)
        res.success, res.message = True, f"{req.object_name} at {pose}"
        return res

    def _place_hand(self, req, res):
        believed = table_pose(req.believed_pose) if req.use_believed_pose else None
        res.success, res.outcome, res.message = self.cell.place_hand(approach(req.approach), tuple(req.preshape),
                                                                     believed)
        res.hand_pose = pose_msg(*self.sim.palm_pose())
        self.feed.scene_changed(self.sim.model, contacts_valid=True)
        return res

    def _execute_grasp(self, req, res):
        first = self.cell.first_answer(req.plan.plan_id)
        if first is not None:  # the same request again (the client's re-send): the same answer
            res.accepted, res.message = True, first
            return res
        res.message = self._start(req.plan)
        res.accepted = True
        return res

    def _start(self, plan_msg) -> str:
        """Start the episode of `plan_msg` (the action's goal, the service's request): what it did, or a
        ValueError naming why not (nothing started)."""
        self.cell.check_idle()
        plan = plan_from_msg(plan_msg)
        variant = plan_msg.object_variant or self.sim.variant
        placed = self.cell.prepare(plan_msg.plan_id, plan, variant)  # from here on nothing is refused
        self._episode_done = Future()
        label = f"{plan.scheme.barrett_grasp} on {plan.object_name} ({plan_msg.approach_source or 'plan'})"
        self.feed.scene_changed(self.sim.model, plan_markers(plan.object_name, variant, plan.approach,
                                                             plan.object_pose, label), contacts_valid=True)
        if placed != PLACED:
            message = f"approach discarded: {placed} ({self.sim.placement_message})"
            self.cell.finish(placed, message)
            return message
        n_ticks = self.cell.begin(pacer_settings(self.p))
        self.feed.clock.restart(self.sim.tick)
        self._feedback.begin(self.sim.tick, plan.scheme.force_setpoint_n)
        self._feedback_next = self.sim.tick
        self.episode_pub.publish(plan_msg)
        self.cell.send_current()
        message = self.cell.answer = f"episode '{plan_msg.plan_id}' started: {n_ticks} ticks"
        self.get_logger().info(message)
        return message

    # ------------------------------------------------------------------ the ExecuteGrasp action
    def _goal_request(self, goal) -> GoalResponse:
        """Start the goal's episode at once (so a bad plan is rejected at acceptance), or reject it."""
        try:
            self._start(goal.plan)
        except ValueError as exc:
            self.get_logger().warning(f"execute_grasp refused: {exc}")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _goal_accepted(self, goal_handle) -> None:
        """The goal of the episode just started: feedback goes to it, its result waits for the episode."""
        done = self._episode_done
        if not done.done():
            self._goal = goal_handle
        goal_handle.execute(functools.partial(self._goal_result, done))

    async def _goal_result(self, done: Future, goal_handle):
        """The goal's terminal state and Result, once its episode ended (`done`)."""
        result: EpisodeResult = await done
        state = terminal_state(result.outcome)
        if state == SUCCEEDED:
            goal_handle.succeed()
        elif state == ABORTED:
            goal_handle.abort()
        else:
            goal_handle.canceled()
        return result_of(grasp_result_msg(result), result.evaluation is not None)

    def _cancel_request(self, goal_handle) -> CancelResponse:
        """Cancel the running goal: the hand stops and opens, the episode ends canceled."""
        if goal_handle is not self._goal or not self.cell.running:
            return CancelResponse.REJECT
        self.cell.cancel("canceled by the client")
        self.feed.scene_changed(self.sim.model, contacts_valid=True)
        return CancelResponse.ACCEPT

    def _send_feedback(self) -> None:
        """After a step: the goal's feedback when its tick is due (every FEEDBACK_RATE_HZ of simulated time)."""
        tick = self.sim.tick
        if self._goal is not None and tick >= self._feedback_next:
            self._feedback_next = tick + self._feedback_every
            self._goal.publish_feedback(self._feedback.fill(tick, tick * TICK_NS, self.sim.state().tactile_n,
                                                            self.sim.contact_count()))

    # ------------------------------------------------------------------ lockstep I/O
    def _send_state(self, state) -> None:
        self.state_out.publish(state.tick, state.joint_positions_rad, state.tactile_n)

    def _rejected(self, count: int, reason: str) -> None:
        self._errors.error(f"effort command dropped ({count} so far), holding the last one: {reason}")

    def _on_command(self, msg: HandCommand | LaneCommand | None) -> None:
        if msg is None:
            self.cell.reject("bytes on /hand/effort_command that are no HandCommand")
        else:
            self.cell.command(msg.plan_id, msg.tick, msg.joint_names, msg.effort)

    def _publish_result(self, result: EpisodeResult) -> None:
        self._goal = None
        if not self._episode_done.done():
            self._episode_done.set_result(result)
        self.result_pub.publish(grasp_result_msg(result))
        self.feed.clock.request()
        self.get_logger().info(self.cell.summary(result))

    def _snapshot(self, plan_id: str) -> None:
        try:
            if self.p["snapshot_dir"]:
                save_snapshot(self.sim, self.p["snapshot_dir"], plan_id)
        except Exception as exc:  # noqa: BLE001 - a failed snapshot must not stop the cell
            self.get_logger().error(f"snapshot failed: {exc}")

    def _publish_diagnostics(self) -> None:
        warn, message, values = self.cell.diagnostics()
        diag = diagnostics_msg("hand_sim", warn, message, values + self.feed.diagnostics())
        diag.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(diag)

    # ------------------------------------------------------------------ markers and camera
    def _on_status(self, msg: ControllerStatus) -> None:
        """A controller phase change within the episode makes markers due."""
        if self.cell.phase_changed(msg.plan_id, msg.phase):
            self.feed.clock.request()
        if self.cell.running and msg.plan_id == self.cell.plan_id:
            self._feedback.status(msg.phase, msg.force_setpoint)

    def _stepped(self) -> None:
        """After every step of an episode: the goal's feedback, then markers, each when due."""
        self._send_feedback()
        self.markers_if_due()

    def markers_if_due(self) -> None:
        """Publish /scene/markers when due (pbd_grasp.viz.scene_feed)."""
        tick = self.sim.tick
        payload = self.feed.message(self.sim.data, tick, self.cell.running, self.cell.pacer,
                                    self.markers_pub.get_subscription_count)
        if payload is not None:
            self.markers_pub.publish(payload)
            self.feed.sent(tick)

    def _publish_camera(self) -> None:
        if self.cell.running:
            return  # rendering takes ~10-30 ms: never inside the lockstep loop
        w, h = self.p["camera_width"], self.p["camera_height"]
        try:
            rgb = self.sim.render("table_cam", w, h)
        except Exception as exc:  # noqa: BLE001 - no GL: keep the node alive, say why once in a while
            self.get_logger().error(f"camera rendering failed: {exc}", throttle_duration_sec=30.0)
            return
        image, cam = camera_msgs(rgb, self.sim.camera_info("table_cam", w, h)["K"], self.get_clock().now().to_msg(),
                                 "table_cam_optical")
        self.image_pub.publish(image)
        self.info_pub.publish(cam)


def _fast_lane_spin(node: HandSimNode, executor):
    """Idle: services and camera through the executor; during an episode the commands through the
    fast lane, then the protocol's time-driven part."""
    enable_realtime(node, node.p["rt_priority"], node.p["lock_memory"])
    lane = FastLane([node.cmd_sub], executor, spin_s=node.p["spin_s"], logger=node.get_logger())
    cell = node.cell

    def spin() -> None:
        if not cell.running:
            lane.spin_s = node.p["spin_s"]
            executor.spin_once(timeout_sec=0.05)
        else:
            lane.spin_once(cell.pacer.wait_s(), paced=cell.pacer.holding)
            cell.poll()
        node.markers_if_due()

    return spin


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(HandSimNode, "hand_sim", args, _fast_lane_spin)


if __name__ == "__main__":
    main()
