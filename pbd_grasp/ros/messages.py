"""Conversions between the cell's plain types and its messages, each in one function.

`plan_message` builds the GraspPlan of a PlannedGrasp (the mapper and `pbd-grasp grasp` both use it);
`plan_from_msg` reads one back (hand_sim and the controller), refusing what the cell cannot execute
with a ValueError that names the field (pbd_grasp.robot.limits).
"""
from __future__ import annotations

from pbd_grasp_msgs.msg import ApproachVector, GraspPlan
from pbd_grasp_msgs.msg import TablePose as TablePoseMsg

from pbd_grasp.planning.mapping import GraspScheme, PlannedGrasp
from pbd_grasp.vocabulary import POWER, Approach, TablePose

DEFAULT_DURATION_S = 5.0  # a GraspPlan with duration 0 runs the paper's 5-s episode [s]


def table_pose(msg) -> TablePose:
    """TablePose of a pbd_grasp_msgs/TablePose (or any object with x, y, phi)."""
    return TablePose(float(msg.x), float(msg.y), float(msg.phi))


def table_pose_msg(pose: TablePose) -> TablePoseMsg:
    """pbd_grasp_msgs/TablePose of a TablePose."""
    return TablePoseMsg(x=float(pose.x), y=float(pose.y), phi=float(pose.phi))


def approach(msg) -> Approach:
    """Approach of a pbd_grasp_msgs/ApproachVector."""
    return Approach(float(msg.theta), float(msg.phi), float(msg.psi), float(msg.standoff))


def plan_message(plan: PlannedGrasp, plan_id: str, variant: str) -> GraspPlan:
    """The GraspPlan message of `plan`, to be executed on the `variant` object models."""
    s, a = plan.scheme, plan.approach
    msg = GraspPlan(plan_id=plan_id, object_name=plan.object_name, object_variant=variant,
                    human_grasp=plan.human_grasp, barrett_grasp=s.barrett_grasp,
                    preshape=list(s.preshape_rad), approach_source=plan.approach_source,
                    expected_quality=float(plan.expected_quality), strategy=s.strategy,
                    retractions=s.retractions, retraction_distance=s.retraction_distance_m,
                    force_setpoint=s.force_setpoint_n, gains=list(s.gains), duration=s.duration_s,
                    approach=ApproachVector(theta=float(a.theta), phi=float(a.phi), psi=float(a.psi),
                                            standoff=float(a.standoff)))
    if plan.object_pose is not None:
        msg.object_pose = table_pose_msg(plan.object_pose)
    return msg


def plan_from_msg(msg: GraspPlan) -> PlannedGrasp:
    """The PlannedGrasp of a GraspPlan; its object_pose is the believed pose the approach is planned
    for. Empty strategy = power, duration 0 = DEFAULT_DURATION_S, gains all 0 = the controller's
    configured ones, force_setpoint 0 = the controller's default.

    Raises ValueError naming the bad field.
    """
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
