"""Node `hand_sim`: the MuJoCo cell (pbd_grasp.sim.HandSimulator) behind ROS topics and services.

One episode per /hand_sim/execute_grasp: the scene is reset (last ResetScene/MoveObject state, target =
plan.object_name), the hand is placed on the plan's approach for the believed pose plan.object_pose
(precision: retracted), the plan goes out on /hand/episode (latched), then the lockstep protocol of
pbd_grasp.lane.lockstep runs at 1 kHz of simulated time (`realtime:=true` paces it to the wall clock) until
plan.duration; the result (outcome, quality, contacts) goes out on /grasp/result. The 1 kHz path runs on
a FastLane (pbd_grasp.ros.lockstep_io); services, the camera timer and the rest on the executor.
Camera images (/camera/image_raw, /camera/camera_info) are rendered at camera_rate_hz while idle.
/scene/markers (visualization_msgs/MarkerArray, frame world, pbd_grasp.viz.markers) shows the table,
the objects, the hand's links, the contacts with their forces and the current plan's approach: every
1 / markers_rate_hz of simulated time during an episode, at its start and end, on every controller
phase change and on every scene change, and once a second while idle. Each message holds the whole
scene (a viewer that jumps in a bag still sees it) and deletes what is gone; it is built only when
due, after the next state went out (lockstep) or while the state is held for its release (real
time), as CDR bytes
(pbd_grasp.viz.cdr: ~0.2-0.4 ms for 45-75 markers; /diagnostics reports the mean and the largest).
Bad requests are refused with the reason (logged once); bad commands are dropped, counted and reported
in /diagnostics (the last good command is held).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from pbd_grasp_msgs.msg import Contact, ControllerStatus, GraspPlan, GraspResult, HandCommand
from pbd_grasp_msgs.srv import ExecuteGrasp, MoveObject, PlaceHand, ResetScene
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

from pbd_grasp.infra.cdr import LaneCommand
from pbd_grasp.lane import lockstep
from pbd_grasp.lane.lockstep import Pacer, PacerSettings
from pbd_grasp.learning.execution import approach_object
from pbd_grasp.nodes.cell_node import CellNode, RateLimitedLog, enable_realtime, run_node
from pbd_grasp.parameters.hand_sim import SCHEMA
from pbd_grasp.robot import limits
from pbd_grasp.ros.lockstep_io import FastLane, StatePublisher, command_subscription
from pbd_grasp.ros.messages import approach, plan_from_msg, table_pose
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import CAMERA, EVENTS, LATCHED, MARKERS, STATUS, reader
from pbd_grasp.sim import HandSimulator, SimParams
from pbd_grasp.viz.cdr import encode_marker_array
from pbd_grasp.viz.markers import MarkerClock, MarkerStream, SceneMarkers, plan_markers
from pbd_grasp.vocabulary import (
    FAILED,
    HAND_DOF_NAMES,
    IDLE,
    PLACED,
    TICK_NS,
    TICK_S,
    ObjectPlacement,
    TablePose,
    set_stamp,
)

DIAGNOSTICS_PERIOD_S = 1.0  # /diagnostics while the node runs [s]
MARKER_BUDGET_S = 0.001  # real time: markers only while the held state's release is this far off [s]
IDLE_MARKERS_S = 1.0  # while idle the scene is re-sent this often (a viewer that joins sees it) [s]


def command_order(names) -> tuple[int, ...] | None:
    """Indices that put a HandCommand's efforts in HAND_DOF_NAMES order: () for the standard order or
    no names (by position), a permutation for the same names in another order, None otherwise."""
    names = tuple(names)
    if not names or names == HAND_DOF_NAMES:
        return ()
    if sorted(names) != sorted(HAND_DOF_NAMES):
        return None
    return tuple(names.index(n) for n in HAND_DOF_NAMES)


class HandSimNode(CellNode):
    """Thin wrapper: services and the lockstep loop around one HandSimulator."""

    def __init__(self) -> None:
        super().__init__("hand_sim")
        self.p = declare(self, SCHEMA, self._apply)
        p = self.p
        self._writable_snapshot_dir(p["snapshot_dir"])
        poses = np.reshape(p["object_poses"], (-1, 3))
        self.objects = [ObjectPlacement(n, TablePose(*map(float, xyz))) for n, xyz in zip(p["object_names"], poses)]
        params = SimParams(arm_base_m=tuple(p["arm_base_m"]), reach_m=p["reach_m"],
                           wrist_offset_m=p["wrist_offset_m"], breakaway=p["breakaway"],
                           breakaway_force_n=p["breakaway_force_n"])
        self.sim = HandSimulator(self.objects, p["variant"], params=params)
        self.pacer = Pacer(self._pacer_settings())

        self.state_out = StatePublisher(self)
        self.episode_pub = self.create_publisher(GraspPlan, "/hand/episode", LATCHED)
        self.result_pub = self.create_publisher(GraspResult, "/grasp/result", EVENTS)
        self.image_pub = self.create_publisher(Image, "/camera/image_raw", CAMERA)
        self.info_pub = self.create_publisher(CameraInfo, "/camera/camera_info", CAMERA)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", STATUS)
        self.markers_pub = self.create_publisher(MarkerArray, "/scene/markers", MARKERS)
        self.create_subscription(ControllerStatus, "/controller/status", self._on_status, reader(STATUS))
        self.cmd_sub = command_subscription(self, self._on_command)
        self.create_service(ResetScene, "/hand_sim/reset_scene", self._reset_scene)
        self.create_service(MoveObject, "/hand_sim/move_object", self._move_object)
        self.create_service(PlaceHand, "/hand_sim/place_hand", self._place_hand)
        self.create_service(ExecuteGrasp, "/hand_sim/execute_grasp", self._execute_grasp)
        self._camera_timer = None
        self._start_camera()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)

        self.plan: GraspPlan | None = None
        self.rejected = 0  # commands dropped since start (bad efforts or joint names)
        self.last_rejection = ""
        self._errors = RateLimitedLog(self.get_logger())
        self._torque = np.zeros(4)
        self._episode_wall = 0.0
        self._scene_markers = SceneMarkers(self.sim.model)
        self._marker_stream = MarkerStream()
        self._marker_clock = MarkerClock(p["markers_rate_hz"])
        self._plan_markers: list = []  # the current plan's approach and believed pose
        self._contacts_valid = False  # the simulator's contact list belongs to its current state
        self._phase = ""  # the controller's last reported phase of this episode
        self.marker_cost_s = [0, 0.0, 0.0]  # marker messages, their total and largest build time [s]
        self._marker_wall_s = 0.0  # time.monotonic() of the last markers [s]
        self._marker_clock.request()
        self.get_logger().info(f"hand_sim ready: {self.sim.names} ({self.sim.variant})")

    # ------------------------------------------------------------------ parameters
    def _pacer_settings(self) -> PacerSettings:
        p = self.p
        return PacerSettings(p["start_timeout_s"], p["tick_timeout_s"], p["resend_s"], p["realtime"])

    def _apply(self, name: str, value) -> None:
        """A dynamic parameter changed (ros2 param set): make it take effect."""
        if name in ("start_timeout_s", "tick_timeout_s", "resend_s", "realtime") and self.plan is None:
            self.pacer.settings = self._pacer_settings()
        elif name == "camera_rate_hz":
            self._start_camera()
        elif name == "snapshot_dir":
            self._writable_snapshot_dir(value)
        elif name == "markers_rate_hz":
            self._marker_clock = MarkerClock(value)
            self._marker_clock.restart(self.sim.tick)

    def _writable_snapshot_dir(self, folder: str) -> None:
        if folder:
            try:
                Path(folder).mkdir(parents=True, exist_ok=True)
                probe = Path(folder) / ".hand_sim_write_test"
                probe.touch()
                probe.unlink()
            except OSError as exc:
                raise ValueError(f"parameter 'snapshot_dir' {folder!r} is not a writable folder: {exc}") from None

    def _start_camera(self) -> None:
        if self._camera_timer is not None:
            self.destroy_timer(self._camera_timer)
            self._camera_timer = None
        if self.p["camera_rate_hz"] > 0:
            self._camera_timer = self.create_timer(1.0 / self.p["camera_rate_hz"], self._publish_camera)

    # ------------------------------------------------------------------ services
    def _refuse(self, service: str, res, exc: Exception, field: str = "success"):
        setattr(res, field, False)
        res.message = str(exc)
        self.get_logger().warning(f"{service} refused: {exc}")
        return res

    def _reset_scene(self, req, res):
        try:
            if len(req.object_names) != len(req.poses):
                raise ValueError(f"object_names ({len(req.object_names)}) and poses ({len(req.poses)}) differ "
                                 "in length")
            objects = [ObjectPlacement(n, table_pose(p)) for n, p in zip(req.object_names, req.poses)]
            self.sim.validate(objects, req.variant or self.sim.variant, req.target or None)
            self._abort("scene reset")
            self.sim.reset(objects, req.variant or self.sim.variant, req.target or None)
            self.objects = objects
            self._scene_changed(plan_markers=[])
        except ValueError as exc:
            return self._refuse("reset_scene", res, exc)
        res.success, res.message = True, f"scene {self.sim.names}, target {self.sim.target}"
        return res

    def _move_object(self, req, res):
        try:
            pose = table_pose(req.pose)
            moved = [ObjectPlacement(o.name, pose if o.name == req.object_name else o.pose) for o in self.objects]
            if req.object_name not in self.sim.names:
                raise ValueError(f"object {req.object_name!r} is not in the scene {list(self.sim.names)}")
            self.sim.validate(moved, self.sim.variant, self.sim.target)
            self.sim.move_object(req.object_name, pose)
            self.objects = moved
            self._scene_changed()
        except ValueError as exc:
            return self._refuse("move_object", res, exc)
        res.success, res.message = True, f"{req.object_name} at {pose}"
        return res

    def _place_hand(self, req, res):
        if self.plan is not None:
            return self._refuse("place_hand", res, ValueError(f"episode '{self.plan.plan_id}' is running"))
        try:
            believed = table_pose(req.believed_pose) if req.use_believed_pose else None
            outcome = self.sim.place_hand(approach(req.approach), tuple(req.preshape), believed)
        except ValueError as exc:
            res.outcome = ""
            return self._refuse("place_hand", res, exc)
        pos, quat = self.sim.palm_pose()
        res.hand_pose = Pose(position=Point(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                             orientation=Quaternion(w=float(quat[0]), x=float(quat[1]), y=float(quat[2]),
                                                    z=float(quat[3])))
        self._scene_changed(contacts_valid=True)
        res.success, res.outcome = outcome == PLACED, outcome
        res.message = "placed just before contact" if res.success else self.sim.placement_message
        return res

    def _execute_grasp(self, req, res):
        plan_msg = req.plan
        try:
            if self.plan is not None:
                raise ValueError(f"episode '{self.plan.plan_id}' is still running")
            plan = plan_from_msg(plan_msg)
            variant = plan_msg.object_variant or self.sim.variant
            self.sim.validate(self.objects, variant, plan.object_name)
            self.sim.reset(self.objects, variant, plan.object_name)
            placed = approach_object(self.sim, plan)
        except ValueError as exc:
            return self._refuse("execute_grasp", res, exc, "accepted")
        label = f"{plan.scheme.barrett_grasp} on {plan.object_name} ({plan_msg.approach_source or 'plan'})"
        self._scene_changed(plan_markers=plan_markers(plan.object_name, variant, plan.approach, plan.object_pose,
                                                      label), contacts_valid=True)
        self._phase = ""
        self.plan = plan_msg
        self._episode_wall = time.perf_counter()
        res.accepted = True
        if placed != PLACED:
            res.message = f"approach discarded: {placed} ({self.sim.placement_message})"
            self._finish(placed, res.message)
            return res
        self.pacer.settings = self._pacer_settings()
        self._torque[:] = 0.0
        self.pacer.begin(int(round(plan.scheme.duration_s / TICK_S)))
        self._marker_clock.restart(self.sim.tick)
        self.episode_pub.publish(plan_msg)
        self._publish_state(self.sim.state())
        res.message = f"episode '{plan_msg.plan_id}' started: {self.pacer.n_ticks} ticks"
        self.get_logger().info(res.message)
        return res

    # ------------------------------------------------------------------ lockstep
    def _publish_state(self, state) -> None:
        self.state_out.publish(state.tick, state.joint_positions_rad, state.tactile_n)
        self.pacer.sent()

    def _reject(self, reason: str) -> None:
        self.rejected += 1
        self.last_rejection = reason
        self._errors.error(f"effort command dropped ({self.rejected} so far), holding the last one: {reason}")

    def _on_command(self, msg: HandCommand | LaneCommand | None) -> None:
        if msg is None:
            self._reject("bytes on /hand/effort_command that are no HandCommand")
            return
        if self.plan is None or msg.plan_id != self.plan.plan_id:
            self.pacer.foreign_command()
            return
        if not self.pacer.command(msg.tick):
            return
        effort = msg.effort
        order = command_order(msg.joint_names)
        why = limits.efforts(effort) if order is not None else f"joint_names {list(msg.joint_names)} are not " \
                                                                 f"{list(HAND_DOF_NAMES)}"
        if why:
            self._reject(why)
        elif order:
            self._torque[:] = [effort[i] for i in order]
        else:
            self._torque[:] = effort
        self._advance()

    def _advance(self) -> None:
        """Step with the current torque; then publish the next state, hold it (real time) or finish."""
        state = self.sim.step(self._torque)
        if self.sim.diverged:
            self._finish(None, "")
            return
        action = self.pacer.stepped()
        if action == lockstep.FINISHED:
            self._finish(None, "")
        elif action == lockstep.PUBLISH:
            self._publish_state(state)
        self.markers_if_due()  # after the state went out (or while it is held): overlaps the controller

    def poll(self) -> None:
        """The time-driven part of the loop, run after every wake-up (pbd_grasp.lane.lockstep.Pacer.poll)."""
        action = self.pacer.poll()
        if action == lockstep.NOTHING:
            return
        if action == lockstep.PUBLISH:
            self._publish_state(self.sim.state())
        elif action == lockstep.RESEND:
            self.state_out.republish()  # the state or its command was lost (or not yet subscribed)
        elif action == lockstep.TIMEOUT:
            self._advance()  # on the last command
        elif action == lockstep.START_TIMEOUT:
            self._finish(FAILED, f"no effort command within start_timeout_s = {self.p['start_timeout_s']} s")

    def _abort(self, why: str) -> None:
        if self.plan is not None:
            self._finish(FAILED, f"episode aborted: {why}")

    def _finish(self, outcome: str | None, message: str) -> None:
        """Evaluate (unless `outcome` is given), publish the GraspResult, go idle."""
        plan, self.plan = self.plan, None
        self.pacer.end()
        result = GraspResult(plan_id=plan.plan_id, object_name=plan.object_name,
                             barrett_grasp=plan.barrett_grasp, approach=plan.approach)
        if outcome is None:
            evaluation = self.sim.evaluate()
            outcome, message = evaluation.outcome, evaluation.message
            result.epsilon_l1, result.volume_l1 = evaluation.epsilon_l1, evaluation.volume_l1
            result.grasp_force = evaluation.grasp_force_n
            c = evaluation.contacts
            result.contacts = [] if c is None else [
                Contact(position=Point(x=p[0], y=p[1], z=p[2]), normal=Vector3(x=n[0], y=n[1], z=n[2]),
                        friction=float(mu), normal_force=float(f), hand_body=b)
                for p, n, mu, f, b in zip(c.positions_m.tolist(), c.normals.tolist(), c.mu, c.normal_force_n,
                                          c.bodies)]
            self._snapshot(plan.plan_id)
        state = self.sim.state()
        pacer = self.pacer
        result.outcome, result.message = outcome, message
        result.final_joint_angles = state.q_rad.tolist()
        result.sim_time, result.wall_time = state.time_s, time.perf_counter() - self._episode_wall
        result.timeouts = pacer.timeouts
        set_stamp(result.header.stamp, state.tick * TICK_NS)
        self.result_pub.publish(result)
        self._marker_clock.request()
        late = f", {pacer.late_ticks} late ticks (> {lockstep.LATE_S * 1e3} ms)" if pacer.settings.realtime else ""
        self.get_logger().info(f"episode '{plan.plan_id}': {outcome} (epsilon {result.epsilon_l1:.4f}, "
                               f"{pacer.timeouts} tick timeouts, {pacer.resends} state re-sends{late}) {message}")

    def _snapshot(self, plan_id: str) -> None:
        folder = self.p["snapshot_dir"]
        if not folder:
            return
        try:
            Path(folder).mkdir(parents=True, exist_ok=True)
            self.sim.snapshot_png(Path(folder) / f"{limits.file_stem(plan_id, 'grasp')}.png")
        except Exception as exc:  # noqa: BLE001 - a failed snapshot must not stop the cell
            self.get_logger().error(f"snapshot failed: {exc}")

    def _publish_diagnostics(self) -> None:
        pacer = self.pacer
        level = DiagnosticStatus.WARN if self.rejected or pacer.future_commands else DiagnosticStatus.OK
        status = DiagnosticStatus(name="hand_sim", hardware_id="barrett_hand_sim", level=level,
                                  message="episode running" if self.plan is not None else IDLE)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ("plan_id", self.plan.plan_id if self.plan is not None else ""), ("tick", pacer.tick),
            ("rejected_commands", self.rejected), ("last_rejection", self.last_rejection),
            ("stale_commands", pacer.stale_commands), ("future_commands", pacer.future_commands),
            ("tick_timeouts", pacer.timeouts), ("state_resends", pacer.resends),
            ("marker_messages", self.marker_cost_s[0]),
            ("marker_build_mean_ms", round(1e3 * self.marker_cost_s[1] / max(self.marker_cost_s[0], 1), 3)),
            ("marker_build_max_ms", round(1e3 * self.marker_cost_s[2], 3)))]
        diag = DiagnosticArray(status=[status])
        diag.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(diag)

    # ------------------------------------------------------------------ markers
    def _scene_changed(self, plan_markers: list | None = None, contacts_valid: bool = False) -> None:
        """The scene (or the plan) changed: markers are due at once; a new model gets new markers."""
        if self._scene_markers.model is not self.sim.model:
            self._scene_markers = SceneMarkers(self.sim.model)
        if plan_markers is not None:
            self._plan_markers = plan_markers
        self._contacts_valid = contacts_valid
        self._marker_clock.request()

    def _on_status(self, msg: ControllerStatus) -> None:
        """A controller phase change within the episode makes markers due."""
        if self.plan is not None and msg.plan_id == self.plan.plan_id and msg.phase != self._phase:
            self._phase = msg.phase
            self._marker_clock.request()

    def markers_if_due(self) -> None:
        """Publish /scene/markers when due (never when a real-time release is nearer than
        MARKER_BUDGET_S: then at the next chance)."""
        running = self.plan is not None
        tick = self.sim.tick
        idle_due = not running and self._marker_clock.period_ticks and \
            time.monotonic() - self._marker_wall_s >= IDLE_MARKERS_S
        if not (self._marker_clock.due(tick) or idle_due):
            return
        if not self.markers_pub.get_subscription_count():
            self._marker_clock.skip(tick)  # nobody listens (yet): a request stays pending
            return
        if running and self.pacer.settings.realtime and not (
                self.pacer.holding and self.pacer.wait_s() > MARKER_BUDGET_S):
            return
        start = time.perf_counter()
        stamp = tick * TICK_NS
        markers = self._scene_markers.markers(self.sim.data, stamp)
        if running or self._contacts_valid:
            markers += self._scene_markers.contacts(self.sim.data, stamp)
        for m in self._plan_markers:
            m.stamp_ns = stamp
        self.markers_pub.publish(encode_marker_array(self._marker_stream.update(markers + self._plan_markers)))
        self._marker_clock.sent(tick)
        self._marker_wall_s = time.monotonic()
        cost = self.marker_cost_s
        spent = time.perf_counter() - start
        cost[0], cost[1], cost[2] = cost[0] + 1, cost[1] + spent, max(cost[2], spent)

    # ------------------------------------------------------------------ camera
    def _publish_camera(self) -> None:
        if self.plan is not None:
            return  # rendering takes ~10-30 ms: never inside the lockstep loop
        w, h = self.p["camera_width"], self.p["camera_height"]
        try:
            rgb = self.sim.render("table_cam", w, h)
        except Exception as exc:  # noqa: BLE001 - no GL: keep the node alive, say why once in a while
            self.get_logger().error(f"camera rendering failed: {exc}", throttle_duration_sec=30.0)
            return
        k = self.sim.camera_info("table_cam", w, h)["K"]
        image = Image(height=h, width=w, encoding="rgb8", step=3 * w, data=rgb.tobytes())
        image.header.stamp, image.header.frame_id = self.get_clock().now().to_msg(), "table_cam_optical"
        cam = CameraInfo(height=h, width=w, distortion_model="plumb_bob", d=[0.0] * 5,
                         k=k.reshape(-1).tolist(), r=np.eye(3).reshape(-1).tolist(),
                         p=np.hstack([k, np.zeros((3, 1))]).reshape(-1).tolist())
        cam.header = image.header
        self.image_pub.publish(image)
        self.info_pub.publish(cam)


def _fast_lane_spin(node: HandSimNode, executor):
    """Idle: services and camera through the executor; during an episode the commands through the
    fast lane, then the protocol's time-driven part."""
    enable_realtime(node, node.p["rt_priority"], node.p["lock_memory"])
    lane = FastLane([node.cmd_sub], executor, spin_s=node.p["spin_s"], logger=node.get_logger())

    def spin() -> None:
        if node.plan is None:
            lane.spin_s = node.p["spin_s"]
            executor.spin_once(timeout_sec=0.05)
        else:
            lane.spin_once(node.pacer.wait_s(), paced=node.pacer.holding)
            node.poll()
        node.markers_if_due()

    return spin


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(HandSimNode, "hand_sim", args, _fast_lane_spin)


if __name__ == "__main__":
    main()
