"""Node `grasp_mapper`: recognized human grasp + moved object -> BarrettHand GraspPlan.

Subscribes /demo/event (DemonstrationEvent: object, poses and the recognized HumanGrasp) and publishes
/grasp/plan (GraspPlan, transient-local); the service /grasp_mapper/plan_grasp (PlanGrasp) returns the
same plan on request without publishing it. The table is config/grasp_mapping.yaml
(pbd_grasp.planning.mapping); the approach comes from the grasp-experience database when it has a learned
grasp, else from the table's default. Bad requests and events are refused with the reason, logged.
"""
from __future__ import annotations

from pbd_grasp_msgs.msg import DemonstrationEvent, GraspPlan
from pbd_grasp_msgs.srv import PlanGrasp

from pbd_grasp.parameters.grasp_mapper import SCHEMA
from pbd_grasp.planning.mapping import GraspMapping, experience_lookup
from pbd_grasp.robot import limits
from pbd_grasp.ros.cell_node import CellNode, run_node
from pbd_grasp.ros.messages import plan_message, table_pose
from pbd_grasp.ros.parameters import declare
from pbd_grasp.ros.qos import EVENTS, LATCHED


class GraspMapperNode(CellNode):
    """Thin wrapper: DemonstrationEvent / PlanGrasp request -> GraspMapping.plan -> GraspPlan."""

    def __init__(self) -> None:
        super().__init__("grasp_mapper")
        self.p = declare(self, SCHEMA, self._apply)
        self.mapping = GraspMapping.load(self.p["mapping_file"] or None)
        self.lookup = None
        self._apply("use_experience", self.p["use_experience"])
        self._count = 0
        self.pub = self.create_publisher(GraspPlan, "grasp/plan", LATCHED)
        self.create_subscription(DemonstrationEvent, "demo/event", self._on_event, EVENTS)
        self.create_service(PlanGrasp, "~/plan_grasp", self._on_request)

    def _apply(self, name: str, value) -> None:
        """A dynamic parameter changed: the experience lookup is rebuilt for the next plan."""
        if name in ("use_experience", "robust_retrieval", "object_variant"):
            self.lookup = experience_lookup(self.p["experience_db_path"] or None, robust=self.p["robust_retrieval"],
                                            variant=self.p["object_variant"]) if self.p["use_experience"] else None

    def _plan(self, grasp, object_name: str, pose, plan_id: str) -> GraspPlan:
        """Raises ValueError naming what is wrong with the request."""
        limits.text("grasp.demonstration_id (the plan's id)", plan_id)
        human = grasp.grasp_type or self.mapping.grasp_for_cutkosky(int(grasp.cutkosky_number))
        planned = self.mapping.plan(human, object_name, table_pose(pose), self.lookup)
        msg = plan_message(planned, plan_id, self.p["object_variant"])
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = "table"
        return msg

    def _on_event(self, event: DemonstrationEvent) -> None:
        self._count += 1
        pose = event.to_pose if self.p["plan_at"] == "to_pose" else event.from_pose
        try:
            msg = self._plan(event.grasp, event.object_name, pose, event.demonstration_id or f"plan-{self._count}")
        except Exception as exc:  # noqa: BLE001 - a bad event (or database) must not stop the node
            self.get_logger().warning(f"demonstration event {event.demonstration_id!r} not planned: {exc}")
            return
        self.pub.publish(msg)
        self.get_logger().info(f"plan {msg.plan_id}: {msg.human_grasp} -> {msg.barrett_grasp} "
                               f"({msg.strategy}) on {msg.object_name}, approach {msg.approach_source}")

    def _on_request(self, request, response):
        self._count += 1
        try:
            response.plan = self._plan(request.grasp, request.object_name, request.object_pose,
                                       request.grasp.demonstration_id or f"plan-{self._count}")
        except Exception as exc:  # noqa: BLE001 - answered with the reason
            response.success, response.message = False, str(exc)
            self.get_logger().warning(f"plan_grasp refused: {exc}")
            return response
        response.success, response.message = True, f"approach from {response.plan.approach_source}"
        return response


def main(args=None) -> int:
    """Run the node until Ctrl-C, SIGTERM or external shutdown (all normal exits)."""
    return run_node(GraspMapperNode, "grasp_mapper", args)
