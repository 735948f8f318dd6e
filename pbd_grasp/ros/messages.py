"""Conversions between the cell's plain types and its messages, each in one function.

`plan_message` builds the GraspPlan of a PlannedGrasp (the mapper and `pbd-grasp grasp` both use it);
`plan_from_msg` reads one back (hand_sim and the controller), refusing what the cell cannot execute
with a ValueError that names the field (pbd_grasp.robot.limits). `grasp_result_msg` is hand_sim's
GraspResult of an episode, `controller_status_msg` the controller's status, `camera_msgs` an image and
its camera model, `diagnostics_msg` the /diagnostics array of a node's key-value pairs.
"""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from pbd_grasp_msgs.msg import ApproachVector, Contact, ControllerStatus, GraspPlan, GraspResult
from pbd_grasp_msgs.msg import TablePose as TablePoseMsg
from sensor_msgs.msg import CameraInfo, Image

from pbd_grasp.learning.controller_episodes import ControllerReport
from pbd_grasp.learning.sim_episodes import EpisodeResult
from pbd_grasp.planning.mapping import GraspScheme, PlannedGrasp
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import POWER, TICK_NS, Approach, ObjectPlacement, TablePose, set_stamp

HARDWARE_ID = "barrett_hand_sim"  # /diagnostics hardware_id of the cell's hand

DEFAULT_DURATION_S = 5.0  # a GraspPlan with duration 0 runs the paper's 5-s episode [s]


def time_msg(ns: int) -> Time:
    """A builtin_interfaces/Time of `ns` [ns]."""
    stamp = Time()
    set_stamp(stamp, ns)
    return stamp


def table_pose(msg) -> TablePose:
    """TablePose of a pbd_grasp_msgs/TablePose (or any object with x, y, phi)."""
    return TablePose(float(msg.x), float(msg.y), float(msg.phi))


def scene_objects(names, poses) -> list[ObjectPlacement]:
    """The objects of a scene request: names and pbd_grasp_msgs/TablePose poses, pairwise; ValueError
    when the two lists differ in length."""
    if len(names) != len(poses):
        raise ValueError(f"object_names ({len(names)}) and poses ({len(poses)}) differ in length")
    return [ObjectPlacement(n, table_pose(p)) for n, p in zip(names, poses)]


def table_pose_msg(pose: TablePose) -> TablePoseMsg:
    """pbd_grasp_msgs/TablePose of a TablePose."""
    return TablePoseMsg(x=float(pose.x), y=float(pose.y), phi=float(pose.phi))


def approach(msg) -> Approach:
    """Approach of a pbd_grasp_msgs/ApproachVector."""
    return Approach(float(msg.theta), float(msg.phi), float(msg.psi), float(msg.standoff))


def approach_msg(a: Approach) -> ApproachVector:
    """pbd_grasp_msgs/ApproachVector of an Approach."""
    return ApproachVector(theta=float(a.theta), phi=float(a.phi), psi=float(a.psi), standoff=float(a.standoff))


def pose_msg(position, quaternion) -> Pose:
    """geometry_msgs/Pose of a position (3,) [m] and a quaternion (4,) (w, x, y, z)."""
    pos, quat = position, quaternion
    return Pose(position=Point(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                orientation=Quaternion(w=float(quat[0]), x=float(quat[1]), y=float(quat[2]), z=float(quat[3])))


def plan_message(plan: PlannedGrasp, plan_id: str, variant: str) -> GraspPlan:
    """The GraspPlan message of `plan`, to be executed on the `variant` object models."""
    s, a = plan.scheme, plan.approach
    msg = GraspPlan(plan_id=plan_id, object_name=plan.object_name, object_variant=variant,
                    human_grasp=plan.human_grasp, barrett_grasp=s.barrett_grasp,
                    preshape=list(s.preshape_rad), approach_source=plan.approach_source,
                    expected_quality=float(plan.expected_quality), strategy=s.strategy,
                    retractions=s.retractions, retraction_distance=s.retraction_distance_m,
                    force_setpoint=s.force_setpoint_n, gains=list(s.gains), duration=s.duration_s,
                    approach=approach_msg(a))
    if plan.object_pose is not None:
        msg.object_pose = table_pose_msg(plan.object_pose)
    return msg


def plan_from_msg(msg: GraspPlan) -> PlannedGrasp:
    """The PlannedGrasp of a GraspPlan; its object_pose is the believed pose the approach is planned
    for. Empty strategy = power, duration 0 = DEFAULT_DURATION_S, gains all 0 = the controller's
    configured ones, force_setpoint 0 = the controller's default.

    Raises ValueError naming the bad field (every string at most limits.MAX_ID_CHARS: a plan id is carried
    on every 1 kHz message of its episode).
    """
    for field in ("plan_id", "object_name", "object_variant", "human_grasp", "barrett_grasp", "approach_source",
                  "strategy"):
        limits.text(f"plan field {field}", getattr(msg, field))
    if len(msg.preshape) != 4 or len(msg.gains) != 4:
        raise ValueError(f"plan '{msg.plan_id}': preshape and gains need 4 values each (spread, f1, f2, f3), "
                         f"got {len(msg.preshape)} and {len(msg.gains)}")
    try:
        scheme = GraspScheme(barrett_grasp=msg.barrett_grasp, strategy=msg.strategy or POWER,
                             preshape_rad=tuple(msg.preshape), retractions=int(msg.retractions),
                             retraction_distance_m=msg.retraction_distance, force_setpoint_n=msg.force_setpoint,
                             gains=tuple(msg.gains), duration_s=msg.duration if msg.duration != 0.0 else
                             DEFAULT_DURATION_S)
        return PlannedGrasp(scheme, msg.object_name, approach(msg.approach), table_pose(msg.object_pose),
                            msg.human_grasp, msg.approach_source, float(msg.expected_quality))
    except ValueError as exc:
        raise ValueError(f"plan '{msg.plan_id}': {exc}") from None


def grasp_result_msg(result: EpisodeResult) -> GraspResult:
    """The GraspResult of an episode (quality, force and contacts only when it was evaluated)."""
    plan = result.plan
    msg = GraspResult(plan_id=result.plan_id, object_name=plan.object_name, barrett_grasp=plan.scheme.barrett_grasp,
                      approach=approach_msg(plan.approach))
    evaluation = result.evaluation
    if evaluation is not None:
        msg.epsilon_l1, msg.volume_l1 = evaluation.epsilon_l1, evaluation.volume_l1
        msg.grasp_force = evaluation.grasp_force_n
        c = evaluation.contacts
        msg.contacts = [] if c is None else [
            Contact(position=Point(x=p[0], y=p[1], z=p[2]), normal=Vector3(x=n[0], y=n[1], z=n[2]),
                    friction=float(mu), normal_force=float(f), hand_body=b)
            for p, n, mu, f, b in zip(c.positions_m.tolist(), c.normals.tolist(), c.mu, c.normal_force_n, c.bodies)]
    state = result.state
    msg.outcome, msg.message = result.outcome, result.message
    msg.final_joint_angles = state.q_rad.tolist()
    msg.sim_time, msg.wall_time = state.time_s, result.wall_time_s
    msg.timeouts = result.timeouts
    set_stamp(msg.header.stamp, state.tick * TICK_NS)
    return msg


def camera_msgs(rgb: np.ndarray, k: np.ndarray, stamp, frame_id: str) -> tuple[Image, CameraInfo]:
    """Image (rgb8) of an (height, width, 3) uint8 image and the CameraInfo of its pinhole matrix k
    (3, 3) [px] (no distortion), both with the stamp (builtin_interfaces/Time) and frame_id."""
    h, w = rgb.shape[:2]
    image = Image(height=h, width=w, encoding="rgb8", step=3 * w, data=rgb.tobytes())
    image.header.stamp, image.header.frame_id = stamp, frame_id
    cam = CameraInfo(height=h, width=w, distortion_model="plumb_bob", d=[0.0] * 5,
                     k=k.reshape(-1).tolist(), r=np.eye(3).reshape(-1).tolist(),
                     p=np.hstack([k, np.zeros((3, 1))]).reshape(-1).tolist())
    cam.header = image.header
    return image, cam


def diagnostics_msg(name: str, warn: bool, message: str, values, header=None) -> DiagnosticArray:
    """/diagnostics of one node: its status (WARN or OK, message) with the (key, value) pairs as strings
    (header: a std_msgs/Header, default unstamped)."""
    status = DiagnosticStatus(name=name, hardware_id=HARDWARE_ID, message=message,
                              level=DiagnosticStatus.WARN if warn else DiagnosticStatus.OK)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values]
    diag = DiagnosticArray(status=[status])
    if header is not None:
        diag.header = header
    return diag


def controller_status_msg(r: ControllerReport) -> ControllerStatus:
    """/controller/status of a report, stamped with the simulated time of the last state the law saw."""
    status = ControllerStatus(plan_id=r.plan_id, phase=r.phase, error=r.error, effort=r.effort,
                              grasp_force=r.grasp_force_n, force_setpoint=r.force_setpoint_n, settled=r.settled,
                              failed=r.failed, ticks=r.ticks, rejected_inputs=r.rejected_inputs,
                              watchdog_trips=r.watchdog_trips, update_p50=r.update_p50_s, update_p99=r.update_p99_s)
    set_stamp(status.header.stamp, r.stamp_ns)
    return status
