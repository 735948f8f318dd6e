"""`pbd-grasp replay <bag>`: play a recorded demonstration into the recognition part of the graph.

The player publishes the teacher's side of the bag (glove, tracker, camera, /demo/phase) into fresh
object_recognizer, grasp_classifier and grasp_mapper processes; what they recognize (object, move,
grasp, Barrett plan) is compared with what the live run recorded in the same bag (/demo/event).
`namespace`: the recognition nodes run under it, and the bag's topics (recorded at the root or under the
recording cell's namespace, read from its /demo/event) are played into it by `-r` remaps of the player.
The bag is validated up front with the player's own check (:func:`pbd_grasp.bag.open_checked`), so a
damaged bag is refused at once, naming file and byte offset, before any node starts; every wait is
bounded (the bag's validated duration / rate + :data:`MARGIN_S`, at most ``limits.MAX_WAIT_S``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from pbd_grasp_msgs.msg import DemonstrationEvent, GraspPlan

from pbd_grasp.bag import open_checked
from pbd_grasp.graph.client import START_S, GraphClient
from pbd_grasp.graph.processes import Launcher, ProcessWatch
from pbd_grasp.robot import limits
from pbd_grasp.ros.qos import EVENTS, LATCHED
from pbd_grasp.viz.demo_outputs import open_bag
from pbd_grasp.vocabulary import S_PER_NS

REPLAYED_TOPICS = ("/glove/joint_states", "/glove/tracker/wrist", "/camera/image_raw", "/camera/camera_info",
                   "/demo/phase")  # under the recording cell's namespace
EVENT_TOPIC = "/demo/event"
RECOGNITION_NODES = ("object_recognizer", "grasp_classifier", "grasp_mapper")
POSE_TOLERANCE_M = 0.005
ANGLE_TOLERANCE_RAD = math.radians(2.0)
MARGIN_S = 60.0  # beyond the bag's duration / rate: subscribers matched, the last recognition [s]
AFTER_PLAYER_S = 15.0  # once the player has finished, the recognitions come within this [s]


@dataclass
class Recognition:
    """What the cell recognized in one demonstration."""

    object_name: str
    from_pose: tuple[float, float, float]
    to_pose: tuple[float, float, float]
    phi_defined: bool
    grasp_type: str

    def matches(self, other: Recognition) -> list[str]:
        """Differences from `other` beyond the tolerances ([] when they agree)."""
        problems = []
        if self.object_name != other.object_name:
            problems.append(f"object {self.object_name} != {other.object_name}")
        if self.grasp_type != other.grasp_type:
            problems.append(f"grasp {self.grasp_type} != {other.grasp_type}")
        for label, mine, theirs in (("from", self.from_pose, other.from_pose), ("to", self.to_pose, other.to_pose)):
            if math.dist(mine[:2], theirs[:2]) > POSE_TOLERANCE_M:
                problems.append(f"{label} position {mine[:2]} != {theirs[:2]}")
            turn = abs((mine[2] - theirs[2] + math.pi) % (2 * math.pi) - math.pi)
            if self.phi_defined and turn > ANGLE_TOLERANCE_RAD:
                problems.append(f"{label} phi {mine[2]:.3f} != {theirs[2]:.3f} rad")
        return problems


def _recognition(event) -> Recognition:
    pose = lambda p: (float(p.x), float(p.y), float(p.phi))  # noqa: E731
    return Recognition(event.object_name, pose(event.from_pose), pose(event.to_pose), bool(event.phi_defined),
                       event.grasp.grasp_type)


def under(namespace: str, topic: str) -> str:
    """Absolute `topic` (/demo/phase) under `namespace` (/cell2/demo/phase; "/" leaves it as it is)."""
    return topic if namespace == "/" else namespace + topic


def recorded_recognition(bag: Path) -> tuple[Recognition, str]:
    """The last /demo/event of the live run recorded in `bag` (read with rosbags) and the namespace of
    the cell that recorded it ("/" for /demo/event, "/cell2" for /cell2/demo/event).

    Raises:
        ValueError: no /demo/event in the bag (under any namespace), or rosbags cannot read it.
    """
    from rosbags.highlevel import AnyReaderError
    from rosbags.serde import SerdeError

    try:
        with open_bag(bag) as reader:
            connections = [c for c in reader.connections if c.topic.endswith(EVENT_TOPIC)]
            events = [(c.topic, reader.deserialize(raw, c.msgtype))
                      for c, _, raw in reader.messages(connections=connections)]
    except (AnyReaderError, SerdeError) as exc:
        raise ValueError(f"{bag}: rosbags cannot read it: {exc}") from None
    if not events:
        raise ValueError(f"{bag}: no /demo/event recorded, so there is nothing to compare a replay with")
    topic, event = events[-1]
    return _recognition(event), topic[:-len(EVENT_TOPIC)] or "/"


@dataclass
class ReplayReport:
    bag: str
    live: Recognition
    replayed: Recognition | None = None
    barrett_grasp: str = ""
    differences: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def success(self) -> bool:
        return self.replayed is not None and not self.differences


def replay(bag: Path, out_dir: Path, rate: float = 1.0, timeout_s: float | None = None,
           progress=print, namespace: str = "/") -> ReplayReport:
    """Play `bag` into fresh recognition nodes (in `namespace`) and compare what they recognize with the
    live run.

    Raises:
        BagError, MetadataError: the bag is damaged (before any node is started).
        ValueError: nothing to compare with; NodeDied: a node (the player too) failed.
    """
    bag = Path(bag)
    checked = open_checked(bag)
    live, recorded_ns = recorded_recognition(bag)
    report = ReplayReport(str(bag), live)
    remaps = [arg for t in REPLAYED_TOPICS for arg in ("-r", f"{under(recorded_ns, t)}:={under(namespace, t)}")]
    limits.bounded("rate", rate, 1e-3, 1e3)
    deadline_s = min(timeout_s or checked.metadata.duration_ns * S_PER_NS / rate + MARGIN_S, limits.MAX_WAIT_S)
    started = time.monotonic()
    with Launcher(Path(out_dir) / "logs", root=Path(out_dir), namespace=namespace) as launcher:
        with GraphClient("pbd_replay", watch=ProcessWatch(launcher, may_finish=("player",)),
                         namespace=namespace) as client:
            events = client.collect(DemonstrationEvent, "demo/event", EVENTS)
            plans = client.collect(GraspPlan, "grasp/plan", LATCHED)
            client.refuse_other_cell(RECOGNITION_NODES + ("player",))
            for name in RECOGNITION_NODES:
                launcher.start(name)
            client.wait_for_topics([under(namespace, t) for t in (EVENT_TOPIC, "/grasp/human", "/grasp/plan")],
                                   START_S)
            client.refuse_twins(RECOGNITION_NODES)
            progress(f"replay: recognition nodes up in namespace {namespace}; playing {bag} at {rate}x")
            player = launcher.start("player", {"bag": str(bag.resolve()), "rate": rate,
                                               "topics": [under(recorded_ns, t) for t in REPLAYED_TOPICS],
                                               "wait_for_subscribers_s": 10.0},
                                    extra_args=["--ros-args", *remaps] if recorded_ns != namespace else ())
            finished: list[float] = []

            def done() -> bool:
                if player.popen.poll() is not None and not finished:
                    finished.append(time.monotonic())
                return bool(events and plans) or bool(finished) and time.monotonic() - finished[0] > AFTER_PLAYER_S

            try:
                client.spin_until(done, deadline_s, "replay")
            except TimeoutError:
                pass
    report.wall_time_s = round(time.monotonic() - started, 2)
    if not events:
        report.differences = [f"no /demo/event within {deadline_s:.0f} s of replay"]
        return report
    report.replayed = _recognition(events[-1])
    report.barrett_grasp = plans[-1].barrett_grasp if plans else ""
    report.differences = report.replayed.matches(report.live)
    return report
