"""Drive a running cell from Python, in the style of nav2_simple_commander.

```python
from pbd_grasp.graph.commander import Commander
with Commander(namespace="/") as cell:           # a cell started with `pbd-grasp nodes` (or demo)
    cell.wait_until_ready()
    cell.reset_scene({"rice_box": TablePose(0.0, 0.0, 0.0)}, target="rice_box")
    task = cell.start_grasp(plan)                  # a pbd_grasp_msgs/GraspPlan
    while not task.is_complete():
        print(task.feedback())                     # ExecuteGrasp.Feedback, <= 25 Hz (docs/commander.md)
    print(task.result().result.outcome)            # ExecuteGrasp.Result (its GraspResult, error code)
```

Every call that waits takes a timeout and raises GraphTimeout naming what did not come; a request the
cell refuses raises `Refused` with the node's reason. The teacher side: `show_scene(phase)` (the
recognizer's snapshot of the scene), `demonstrate(...)` (the glove's demonstration and the
classifier's grasp), `move_object`, `wait_event` / `wait_plan` (the recognizer's DemonstrationEvent and
the mapper's GraspPlan), or `plan(human, object, pose)` on the mapper's service, or `plan_grasp` from the
grasp mapping without the teacher side; `best_approach` reads the experience database.
`pbd-grasp demo` and `pbd-grasp grasp` drive the cell through this class.
Names are relative: a Commander in namespace /cell2 drives the cell whose nodes run in /cell2.
"""
from __future__ import annotations

import time
from collections.abc import Mapping

from action_msgs.msg import GoalStatus
from pbd_grasp_msgs.action import ExecuteGrasp
from pbd_grasp_msgs.msg import (
    ControllerStatus,
    DemonstrationEvent,
    DemoPhase,
    GraspPlan,
    GraspResult,
    HumanGrasp,
    ObjectDetectionArray,
)
from pbd_grasp_msgs.srv import MoveObject, PlanGrasp, ResetScene, StartDemonstration
from rcl_interfaces.msg import Log
from rclpy.action import ActionClient

from pbd_grasp.graph.client import RECORDER_NODES, GraphClient, GraphTimeout
from pbd_grasp.planning import experience
from pbd_grasp.planning.mapping import APPROACH_COMMAND_LINE, APPROACH_DEFAULT, GraspMapping, PlannedGrasp
from pbd_grasp.ros.grasp_action import ABORTED, SUCCEEDED
from pbd_grasp.ros.messages import plan_message, table_pose_msg
from pbd_grasp.ros.qos import EVENTS, LATCHED, STATUS, best_effort, reader
from pbd_grasp.vocabulary import CANCELED, Approach, TablePose, stamp_ns

EXECUTE_GRASP = "hand_sim/execute_grasp"  # the action (relative: under the commander's namespace)
RESET_SCENE, MOVE_OBJECT = "hand_sim/reset_scene", "hand_sim/move_object"
START_DEMONSTRATION, PLAN_GRASP = "glove/start_demonstration", "grasp_mapper/plan_grasp"
REQUEST_S = 15.0  # default bound of one request [s]
REASON_S = 1.0  # after a rejected goal, how long hand_sim's log line with the reason is waited for [s]
STATUS_NAMES = {GoalStatus.STATUS_SUCCEEDED: SUCCEEDED, GoalStatus.STATUS_ABORTED: ABORTED,
                GoalStatus.STATUS_CANCELED: CANCELED}


class Refused(RuntimeError):
    """The cell refused a request; the message is the node's reason."""


class GraspTask:
    """One ExecuteGrasp goal (from Commander.start_grasp): poll it, watch it, cancel it, get its result."""

    def __init__(self, commander: Commander, plan: GraspPlan, goal_handle, feedbacks: list) -> None:
        self.plan = plan
        self.feedbacks = feedbacks  # every ExecuteGrasp.Feedback received, oldest first
        self._commander = commander
        self._goal = goal_handle
        self._result_future = goal_handle.get_result_async()

    def is_complete(self, spin_s: float = 0.05) -> bool:
        """Serve the graph for up to spin_s [s]; True once the result has arrived."""
        try:
            self._commander.client.spin_until(self._result_future.done, spin_s, f"grasp '{self.plan.plan_id}'")
        except GraphTimeout:
            pass
        return self._result_future.done()

    def feedback(self):
        """The latest ExecuteGrasp.Feedback (None before the first)."""
        return self.feedbacks[-1] if self.feedbacks else None

    def cancel(self, timeout_s: float = REQUEST_S) -> bool:
        """Ask hand_sim to cancel the grasp (the hand stops and opens); True when it took the request
        (False: the goal had already finished). The result (outcome canceled) follows."""
        future = self._goal.cancel_goal_async()
        self._commander.client.spin_until(future.done, timeout_s, f"cancel of grasp '{self.plan.plan_id}'")
        return bool(future.result().goals_canceling)

    def result(self, timeout_s: float = 300.0) -> ExecuteGrasp.Result:
        """Wait for the goal's result (ExecuteGrasp.Result: .result is the GraspResult, .error_code,
        .error_msg); GraphTimeout after timeout_s [s]."""
        self._commander.client.spin_until(self._result_future.done, timeout_s, f"result of grasp '{self.plan.plan_id}'")
        return self._result_future.result().result

    @property
    def status(self) -> str:
        """succeeded, aborted or canceled once complete, else running."""
        if not self._result_future.done():
            return "running"
        status = self._result_future.result().status
        return STATUS_NAMES.get(status, f"status {status}")


class Commander:
    """A connection to a running cell (nodes in `namespace` on ROS domain `domain_id`).

    Args:
        namespace: the cell's namespace ("/" for a cell started without --namespace).
        domain_id: ROS_DOMAIN_ID (None: the environment's).
        client: a GraphClient to use (its namespace and domain; None: a new one, closed with this).
    """

    def __init__(self, namespace: str = "/", domain_id: int | None = None, client: GraphClient | None = None,
                 name: str = "pbd_commander") -> None:
        self._own_client = client is None
        self.client = client or GraphClient(name, domain_id=domain_id, namespace=namespace)
        node = self.client.node
        self.inbox = {key: self.client.collect(msg_type, topic, qos) for key, msg_type, topic, qos in (
            ("human", HumanGrasp, "grasp/human", EVENTS),
            ("event", DemonstrationEvent, "demo/event", EVENTS),
            ("plan", GraspPlan, "grasp/plan", LATCHED),
            ("result", GraspResult, "grasp/result", EVENTS),
            ("detections", ObjectDetectionArray, "objects/detections", LATCHED),
            ("status", ControllerStatus, "controller/status", reader(STATUS)))}
        self._phase = node.create_publisher(DemoPhase, "demo/phase", EVENTS)
        self._grasp = ActionClient(node, ExecuteGrasp, EXECUTE_GRASP)
        self._hand_sim = node.resolve_service_name("hand_sim").lstrip("/").replace("/", ".")  # its logger name
        # best effort: a reliable reader of the cell's logs would ask for repairs, and with rmw_fastrtps a
        # reliable reader stuck on repairs can cost its node its service answers (docs/DEVELOPING.md, QoS)
        self._log = self.client.collect(Log, "/rosout", best_effort(100))

    def close(self) -> None:
        """Destroy the action client and, if this Commander made it, the GraphClient."""
        self._grasp.destroy()
        if self._own_client:
            self.client.close()

    def __enter__(self) -> Commander:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def name(self, relative: str) -> str:
        """The absolute name of a topic or service of the cell (`relative` under the namespace)."""
        return self.client.node.resolve_topic_name(relative)

    # ------------------------------------------------------------------ the cell
    def wait_until_ready(self, timeout_s: float = 60.0, teacher: bool = True) -> None:
        """Until hand_sim serves its services and the grasp action (and, with `teacher`, the glove
        and the mapper theirs); GraphTimeout naming what is missing."""
        services = [RESET_SCENE, MOVE_OBJECT] + ([START_DEMONSTRATION, PLAN_GRASP] if teacher else [])
        self.client.wait_for_services([self.name(s) for s in services], timeout_s)
        self.client.spin_until(self._grasp.server_is_ready, timeout_s, f"action server {self.name(EXECUTE_GRASP)}")

    def call(self, srv_type, service: str, request, timeout_s: float = REQUEST_S):
        """A service call to the cell's `service` (relative name); GraphTimeout naming it."""
        return self.client.call(srv_type, self.name(service), request, timeout_s)

    def reset_scene(self, objects: Mapping[str, TablePose], variant: str = "primitive", target: str = "",
                    timeout_s: float = REQUEST_S) -> str:
        """Put `objects` {name: TablePose} on the table (the hand goes home); `target`: the object the next
        grasp is for ('' = the first). Returns hand_sim's answer; Refused with its reason."""
        request = ResetScene.Request(object_names=list(objects), poses=[table_pose_msg(p) for p in objects.values()],
                                     variant=variant, target=target)
        return self._ok(self.call(ResetScene, RESET_SCENE, request, timeout_s), "hand_sim refused the scene")

    def move_object(self, name: str, pose: TablePose, timeout_s: float = REQUEST_S) -> str:
        """Move one object of the scene to `pose`; Refused with hand_sim's reason."""
        answer = self.call(MoveObject, MOVE_OBJECT, MoveObject.Request(object_name=name, pose=table_pose_msg(pose)),
                           timeout_s)
        return self._ok(answer, f"hand_sim could not move the {name}")

    @staticmethod
    def _ok(answer, what: str) -> str:
        if not answer.success:
            raise Refused(f"{what}: {answer.message}")
        return answer.message

    # ------------------------------------------------------------------ the teacher
    def wait_for_phase_readers(self, timeout_s: float, recognizers: tuple[str, ...] = ("object_recognizer",)) -> None:
        """Until the object recognizer (nodes `recognizers` of this namespace: the cell's, or a user's that
        fills the role) subscribes to demo/phase and this publisher has matched at least the cell's
        readers of it (recognizer, recorders): a phase published before is lost (volatile), and the
        recognizer's services are up before its subscriptions (it loads its model in between)."""
        node, topic, client = self.client.node, self.name("demo/phase"), self.client

        def matched() -> bool:
            cells = [r for r in node.get_subscriptions_info_by_topic(topic)
                     if any(client.ours(r, name) for name in recognizers + RECORDER_NODES)]
            return any(r.node_name in recognizers for r in cells) and \
                self._phase.get_subscription_count() >= len(cells)

        self.client.spin_until(matched, timeout_s, f"{', '.join(recognizers)}'s subscription to {topic}")

    def show_scene(self, phase: str, timeout_s: float = REQUEST_S):
        """Announce that the scene has reached `phase` (DemoPhase.BEFORE or AFTER) now; returns the
        recognizer's next ObjectDetectionArray (BEFORE) or DemonstrationEvent (AFTER)."""
        key = "detections" if phase == DemoPhase.BEFORE else "event"
        since = len(self.inbox[key])
        msg = DemoPhase(phase=phase)
        msg.header.stamp = self.client.node.get_clock().now().to_msg()
        self._phase.publish(msg)
        return self.client.wait_new(self.inbox[key], since, timeout_s, f"scene {phase}: node 'object_recognizer'")

    def demonstrate(self, grasp_type: str, object_name: str, from_pose: TablePose, to_pose: TablePose,
                    demonstrator: int = 0, seed: int = 0, margin_s: float = REQUEST_S,
                    started=lambda answer: None) -> HumanGrasp:
        """Run one glove demonstration (the teacher moves `object_name` with `grasp_type`) and return
        the classifier's HumanGrasp; started(answer) is called once the glove accepted it (answer:
        StartDemonstration.Response, its duration [s]). Refused with the glove's reason."""
        request = StartDemonstration.Request(grasp_type=grasp_type, object_name=object_name,
                                             from_pose=table_pose_msg(from_pose), to_pose=table_pose_msg(to_pose),
                                             demonstrator=int(demonstrator), seed=int(seed))
        since = len(self.inbox["human"])
        answer = self.call(StartDemonstration, START_DEMONSTRATION, request, margin_s)
        if not answer.accepted:
            raise Refused(f"glove refused the demonstration: {answer.message}")
        started(answer)
        return self.client.wait_new(self.inbox["human"], since, answer.duration + margin_s,
                                    "grasp recognition: node 'grasp_classifier'")

    def wait_plan(self, after_stamp_ns: int, timeout_s: float = REQUEST_S) -> GraspPlan:
        """The mapper's next GraspPlan on grasp/plan stamped at or after after_stamp_ns [ns]."""
        return self.client.wait_new(self.inbox["plan"], 0, timeout_s, "grasp plan: node 'grasp_mapper'",
                                    lambda p: stamp_ns(p.header.stamp) >= after_stamp_ns)

    def plan(self, human: HumanGrasp, object_name: str, object_pose: TablePose,
             timeout_s: float = REQUEST_S) -> GraspPlan:
        """The mapper's GraspPlan for a recognized human grasp on an object at its believed pose."""
        request = PlanGrasp.Request(grasp=human, object_name=object_name, object_pose=table_pose_msg(object_pose))
        answer = self.call(PlanGrasp, PLAN_GRASP, request, timeout_s)
        if not answer.success:
            raise Refused(f"grasp_mapper refused to plan: {answer.message}")
        return answer.plan

    @staticmethod
    def best_approach(object_name: str, barrett_grasp: str, db_path=None, **ranking) -> dict | None:
        """The best learned approach of the experience database (pbd_grasp.planning.experience.best_approach:
        theta, phi, psi [rad], standoff [m], quality, ...; None when none was learned)."""
        return experience.best_approach(db_path or experience.default_db_path(), object_name, barrett_grasp,
                                        **ranking)

    @staticmethod
    def plan_grasp(object_name: str, barrett_grasp: str, pose: TablePose = TablePose(0.0, 0.0, 0.0),
                   variant: str = "primitive", plan_id: str = "", approach: Approach | None = None) -> GraspPlan:
        """A GraspPlan without the teacher side: the Barrett grasp's scheme of config/grasp_mapping.yaml
        with `approach` (default: the mapping's default for the object), for the object believed at `pose`."""
        mapping = GraspMapping.load()
        chosen = approach or mapping.defaults[(object_name, barrett_grasp)]
        planned = PlannedGrasp(mapping.barrett_scheme(barrett_grasp), object_name, chosen, pose,
                               approach_source=APPROACH_COMMAND_LINE if approach else APPROACH_DEFAULT)
        return plan_message(planned, plan_id or f"{object_name}_{barrett_grasp}_{time.time_ns()}", variant)

    # ------------------------------------------------------------------ the robot
    def start_grasp(self, plan: GraspPlan, timeout_s: float = REQUEST_S) -> GraspTask:
        """Send `plan` as an ExecuteGrasp goal; returns its GraspTask once hand_sim accepted it.
        Refused with hand_sim's reason when it rejected the goal (bad plan, another grasp running)."""
        since = len(self._log)
        feedbacks: list = []
        future = self._grasp.send_goal_async(ExecuteGrasp.Goal(plan=plan),
                                             feedback_callback=lambda m: feedbacks.append(m.feedback))
        self.client.spin_until(future.done, timeout_s, f"answer of {self.name(EXECUTE_GRASP)} to a goal")
        handle = future.result()
        if not handle.accepted:
            raise Refused(f"hand_sim rejected the grasp '{plan.plan_id}': {self._rejection(since)}")
        return GraspTask(self, plan, handle, feedbacks)

    def _rejection(self, since: int) -> str:
        """hand_sim's reason for a rejected goal: its log line (rosout) after index `since`."""
        def line():
            return next((m.msg for m in self._log[since:] if m.name == self._hand_sim and "refused" in m.msg), None)

        deadline = time.monotonic() + REASON_S
        while line() is None and time.monotonic() < deadline:
            self.client.executor.spin_once(timeout_sec=0.05)
        return line() or "no reason in its log"

    def grasp(self, plan: GraspPlan, timeout_s: float = 300.0) -> ExecuteGrasp.Result:
        """Execute `plan` and wait for its result (blocking start_grasp + result)."""
        return self.start_grasp(plan).result(timeout_s)
