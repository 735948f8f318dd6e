"""Node `hand_sim`: the MuJoCo cell (pbd_grasp.sim.HandSimulator) behind ROS topics, services and an action.

One episode per goal of the ExecuteGrasp action `~/execute_grasp` (pbd_grasp.ros.grasp_server: goals
rejected at acceptance with the reason, cancel, feedback, result; the service of the same name is a thin
alias): the scene is reset (target = plan.object_name), the hand placed on the plan's approach for the
believed pose (precision: retracted), the plan goes out on hand/episode (latched), then the lockstep
protocol of pbd_grasp.lane.lockstep runs at 1 kHz of simulated time (`realtime:=true`: paced to the wall
clock) for plan.duration; the result goes out on grasp/result and as the goal's result. Episodes and scene:
pbd_grasp.learning.sim_episodes.SimEpisodes; camera, markers, snapshots: pbd_grasp.ros.scene_outputs;
the 1 kHz path on a FastLane (pbd_grasp.ros.lockstep_io), the rest on the executor. Bad requests are
refused with the reason; bad commands are dropped, counted and reported in /diagnostics.
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from pbd_grasp_msgs.msg import ControllerStatus, GraspPlan, GraspResult, HandCommand
from pbd_grasp_msgs.srv import MoveObject, PlaceHand, ResetScene

from pbd_grasp.infra.cdr import LaneCommand
from pbd_grasp.learning.sim_episodes import EpisodeResult, SimEpisodes
from pbd_grasp.parameters.hand_sim import PACER, SCHEMA, initial_objects, pacer_settings, sim_params
from pbd_grasp.ros.cell_node import CellNode, RateLimitedLog, enable_realtime, run_node
from pbd_grasp.ros.grasp_server import GraspGoals
from pbd_grasp.ros.lockstep_io import FastLane, StatePublisher, command_subscription
from pbd_grasp.ros.messages import (
    approach,
    diagnostics_msg,
    grasp_result_msg,
    plan_from_msg,
    pose_msg,
    scene_objects,
    table_pose,
)
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import EVENTS, LATCHED, STATUS, reader
from pbd_grasp.ros.scene_outputs import SceneOutputs
from pbd_grasp.sim import HandSimulator
from pbd_grasp.viz.markers import plan_markers
from pbd_grasp.vocabulary import PLACED

DIAGNOSTICS_PERIOD_S = 1.0  # /diagnostics while the node runs [s]


class HandSimNode(CellNode):
    """Thin wrapper: services and the lockstep loop around one HandSimulator (SimEpisodes)."""

    def __init__(self) -> None:
        super().__init__("hand_sim")
        p = self.p = declare(self, SCHEMA, self._apply)
        objects = initial_objects(p)
        self.sim = HandSimulator(objects, p["variant"], params=sim_params(p))
        self.state_out = StatePublisher(self)
        self.scene = SceneOutputs(self, self.sim, p, lambda: self.cell.running)
        self.feed = self.scene.feed
        self.cell = SimEpisodes(self.sim, objects, pacer_settings(p), send_state=self.state_out.publish_state,
                                resend=self.state_out.republish, rejected=self._rejected,
                                stepped=self._stepped, finished=self._publish_result, snapshot=self.scene.snapshot)
        self.episode_pub = self.create_publisher(GraspPlan, "hand/episode", LATCHED)
        self.result_pub = self.create_publisher(GraspResult, "grasp/result", EVENTS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", STATUS)
        self.create_subscription(ControllerStatus, "controller/status", self._on_status, reader(STATUS))
        self.cmd_sub = command_subscription(self, self._on_command)
        self.serve(ResetScene, "~/reset_scene", self._reset_scene)
        self.serve(MoveObject, "~/move_object", self._move_object)
        self.serve(PlaceHand, "~/place_hand", self._place_hand)
        self.goals = GraspGoals(self, self._start, self._cancel, self.cell.first_answer)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)
        self._errors = RateLimitedLog(self.get_logger())
        self.get_logger().info(f"hand_sim ready: {self.sim.names} ({self.sim.variant})")

    def _apply(self, name: str, value) -> None:
        """A dynamic parameter changed (ros2 param set): make it take effect."""
        if name in PACER and not self.cell.running:
            self.cell.pacer.settings = pacer_settings(self.p)
        elif name == "camera_rate_hz":
            self.scene.restart_camera()
        elif name == "markers_rate_hz":
            self.feed.set_rate(value, self.sim.tick)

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

    def _start(self, plan_msg) -> str:
        """Start the episode of `plan_msg` (the action's goal, the service's request): what it did, or a
        ValueError naming why not (nothing started)."""
        self.cell.check_idle()
        plan = plan_from_msg(plan_msg)
        variant = plan_msg.object_variant or self.sim.variant
        placed = self.cell.prepare(plan_msg.plan_id, plan, variant)  # from here on nothing is refused
        self.goals.prepared()
        label = f"{plan.scheme.barrett_grasp} on {plan.object_name} ({plan_msg.approach_source or 'plan'})"
        self.feed.scene_changed(self.sim.model, plan_markers(plan.object_name, variant, plan.approach,
                                                             plan.object_pose, label), contacts_valid=True)
        if placed != PLACED:
            message = f"approach discarded: {placed} ({self.sim.placement_message})"
            self.cell.finish(placed, message)
            return message
        n_ticks = self.cell.begin(pacer_settings(self.p))
        self.feed.clock.restart(self.sim.tick)
        self.goals.begin(self.sim.tick, plan.scheme.force_setpoint_n)
        self.episode_pub.publish(plan_msg)
        self.cell.send_current()
        message = self.cell.answer = f"episode '{plan_msg.plan_id}' started: {n_ticks} ticks"
        self.get_logger().info(message)
        return message

    def _cancel(self) -> bool:
        """Cancel the running episode (the action's cancel): the hand stops and opens, outcome canceled."""
        if not self.cell.running:
            return False
        self.cell.cancel(f"canceled by the client at tick {self.sim.tick}")
        self.feed.scene_changed(self.sim.model, contacts_valid=True)
        return True

    # ------------------------------------------------------------------ lockstep I/O, status, markers
    def _rejected(self, count: int, reason: str) -> None:
        self._errors.error(f"effort command dropped ({count} so far), holding the last one: {reason}")

    def _on_command(self, msg: HandCommand | LaneCommand | None) -> None:
        if msg is None:
            self.cell.reject("bytes on /hand/effort_command that are no HandCommand")
        else:
            self.cell.command(msg.plan_id, msg.tick, msg.joint_names, msg.effort)

    def _publish_result(self, result: EpisodeResult) -> None:
        self.goals.finished(result)
        self.result_pub.publish(grasp_result_msg(result))
        self.feed.clock.request()
        self.get_logger().info(self.cell.summary(result))

    def _publish_diagnostics(self) -> None:
        warn, message, values = self.cell.diagnostics()
        diag = diagnostics_msg("hand_sim", warn, message, values + self.feed.diagnostics())
        diag.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(diag)

    def _on_status(self, msg: ControllerStatus) -> None:
        """A controller phase change within the episode makes markers due."""
        if self.cell.phase_changed(msg.plan_id, msg.phase):
            self.feed.clock.request()
        if self.cell.running and msg.plan_id == self.cell.plan_id:
            self.goals.status(msg.phase, msg.force_setpoint)

    def _stepped(self) -> None:
        """After every step of an episode: the goal's feedback, then markers, each when due."""
        self.goals.stepped(self.sim.tick, lambda: (self.sim.state().tactile_n, self.sim.contact_count()))
        self.markers_if_due()

    def markers_if_due(self) -> None:
        """Publish /scene/markers when due (pbd_grasp.ros.scene_outputs)."""
        self.scene.markers_if_due(self.cell.pacer)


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
