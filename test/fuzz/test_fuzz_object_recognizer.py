"""Message fuzzer, object_recognizer: /camera/image_raw (each mutant then recognized over the service),
/object_recognizer/recognize, /demo/phase (each followed by an image tagged with its index: only an
accepted phase makes the node recognize that image), /camera/camera_info and /grasp/human. Afterwards a
valid before/after still gives the DemonstrationEvent of the moved object."""
from __future__ import annotations

import time

import numpy as np
from fuzz_harness import (
    ANY,
    BAD,
    OK,
    Deadline,
    Tally,
    call,
    fuzz_seed,
    pause,
    poll_until,
    stamp_ok,
    wait_matched,
    warm_up,
)
from fuzz_values import Mutator, relative_stamp
from pbd_grasp_msgs.msg import DemonstrationEvent, DemoPhase, HumanGrasp, ObjectDetectionArray
from pbd_grasp_msgs.srv import RecognizeObjects
from rclpy.duration import Duration
from sensor_msgs.msg import CameraInfo, Image

from pbd_grasp.glove.hand_model import GRASP_TYPES
from pbd_grasp.graph.client import GraphTimeout
from pbd_grasp.ros.qos import CAMERA, EVENTS, LATCHED
from pbd_grasp.vocabulary import ObjectPlacement, TablePose, set_stamp

SEED = fuzz_seed(16)
COUNTS = {"image": 80, "recognize": 30, "phase": 30, "camera_info": 230, "human": 230}
SCENE = [ObjectPlacement("zip_disc_box", TablePose(0.18, 0.15, 0.3)),
         ObjectPlacement("orange", TablePose(-0.22, -0.14, 0.0))]
MOVED = [SCENE[0], ObjectPlacement("orange", TablePose(-0.05, 0.1, 0.0))]
MAX_PHASE_AHEAD_S = 5.0  # config/object_recognizer.yaml
SERVICE = "/object_recognizer/recognize"


def _image(array: np.ndarray, frame_id: str = "table_cam_optical", stamp_ns: int | None = None) -> Image:
    msg = Image(height=array.shape[0], width=array.shape[1], encoding="rgb8", step=array.shape[1] * 3,
                data=array.tobytes())
    msg.header.frame_id = frame_id
    set_stamp(msg.header.stamp, time.time_ns() if stamp_ns is None else stamp_ns)
    return msg


class Stalled(RuntimeError):
    """A message was not acknowledged by the node's reader in time (the transport stalled)."""


def image_expect(msg) -> str:
    """The recognizer takes an rgb8 image of the trained camera's size (640 x 480), rows of `step` bytes."""
    if msg.encoding != "rgb8" or (msg.width, msg.height) != (640, 480):
        return BAD
    return OK if msg.step >= 3 * msg.width and len(msg.data) == msg.step * msg.height else BAD


def phase_expect(msg, now_ns: int) -> str:
    if msg.phase not in (DemoPhase.BEFORE, DemoPhase.AFTER) or not stamp_ok(msg.header.stamp):
        return BAD
    ahead_s = (msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec - now_ns) * 1e-9
    if ahead_s > MAX_PHASE_AHEAD_S + 1.0:
        return BAD
    return OK if ahead_s < MAX_PHASE_AHEAD_S - 1.0 else ANY


def test_fuzz_object_recognizer(launch_node, launcher, graph, tmp_path):
    from pbd_grasp.vision.scenes import SceneRenderer

    process = launch_node("object_recognizer", services=[SERVICE])
    tally = Tally("object_recognizer", tmp_path, SEED)
    renderer = SceneRenderer()
    before_rgb, after_rgb = renderer.render(SCENE), renderer.render(MOVED)
    images = graph.node.create_publisher(Image, "/camera/image_raw", CAMERA)
    infos = graph.node.create_publisher(CameraInfo, "/camera/camera_info", CAMERA)
    phases = graph.node.create_publisher(DemoPhase, "/demo/phase", EVENTS)
    humans = graph.node.create_publisher(HumanGrasp, "/grasp/human", LATCHED)
    detections = graph.collect(ObjectDetectionArray, "/objects/detections", LATCHED)
    events = graph.collect(DemonstrationEvent, "/demo/event", EVENTS)
    wait_matched(graph, images, infos, phases, humans)
    ack = Duration(seconds=2.0)

    def deliver(publisher, msg) -> None:
        """Publish and wait until the node's reader has it (so it is taken before what follows)."""
        publisher.publish(msg)
        if not publisher.wait_for_all_acked(ack):
            raise Stalled(f"{publisher.topic_name}: not acknowledged within 2 s; node log:\n{process.tail(3)}")

    answer = warm_up(graph, RecognizeObjects, SERVICE, RecognizeObjects.Request(snapshot=""))
    assert not answer.success and "no camera image" in answer.message
    deadline = Deadline()

    try:
        # ---- camera_info and grasp/human: stored (the first camera_info is compared with the model's
        # camera, the latest human grasp rides on the next event); nothing to refuse, the node must live on.
        for target, publisher, base, count in (
                ("camera_info", infos, CameraInfo(height=480, width=640, k=[500.0, 0, 320, 0, 500, 240, 0, 0, 1]),
                 COUNTS["camera_info"]),
                ("human", humans, HumanGrasp(demonstration_id="d", grasp_type="tripod", cutkosky_number=14,
                                             class_names=list(GRASP_TYPES)), COUNTS["human"])):
            for mutant in Mutator(base, SEED + len(target)).mutants(count):
                if not mutant.sendable:
                    tally.unsendable(target)
                    continue
                publisher.publish(mutant.msg)
                tally.record(target, True, ANY, mutant)
                graph.executor.spin_once(timeout_sec=0.001)
        pause(graph, 0.3)
        assert process.alive, process.tail()

        # ---- images: each mutant, then a recognition of the latest image over the service.
        # (pixel values are not mutated: any byte is a pixel; the image's shape, encoding and size are)
        for mutant in Mutator(_image(before_rgb), SEED, skip=("data[",)).mutants(COUNTS["image"]):
            if deadline.over:
                break
            if not mutant.sendable:
                tally.unsendable("image")
                continue
            deliver(images, mutant.msg)
            answer = call(graph, tally, RecognizeObjects, SERVICE, RecognizeObjects.Request(snapshot=""))
            if answer is None:
                break
            if not answer.success and not answer.message:
                tally.fail("image", "refused without a reason", mutant)
            tally.record("image", answer.success, image_expect(mutant.msg), mutant, answer.message[:200])

        # ---- the service's one field.
        deliver(images, _image(before_rgb))
        base = RecognizeObjects.Request(snapshot=DemoPhase.BEFORE)
        for mutant in Mutator(base, SEED + 1).mutants(COUNTS["recognize"]):
            if deadline.over:
                break
            answer = call(graph, tally, RecognizeObjects, SERVICE, mutant.msg)
            if answer is None:
                break
            expected = OK if mutant.msg.snapshot in (DemoPhase.BEFORE, DemoPhase.AFTER, "") else BAD
            if not answer.success and not answer.message:
                tally.fail("recognize", "refused without a reason", mutant)
            tally.record("recognize", answer.success, expected, mutant, answer.message[:200])

        def recognized_by(image, tag: str, wait_s: float, resends: int) -> bool:
            """Wait for detections tagged `tag`; an image that came before the busy node took its phase
            is not recognized for it: send it again (up to `resends` times)."""
            for attempt in range(resends + 1):
                try:
                    poll_until(graph, lambda: any(d.header.frame_id == tag for d in detections), wait_s, tag)
                    return True
                except GraphTimeout:
                    if attempt < resends:
                        deliver(images, image)
            return False

        # ---- phases: each one, then an image tagged phase-<i> stamped after any phase the node may take;
        # the image is recognized (detections tagged phase-<i>) only if the phase was taken.
        verdicts = {}
        for i, mutant in enumerate(Mutator(DemoPhase(phase=DemoPhase.BEFORE), SEED + 2).mutants(COUNTS["phase"])):
            if deadline.over:
                break
            if not mutant.sendable:
                tally.unsendable("phase")
                continue
            now = time.time_ns()
            relative_stamp(mutant, "header.stamp", divmod(now, 10 ** 9))
            tag = f"phase-{i}"
            verdicts[tag] = (phase_expect(mutant.msg, now), mutant)
            deliver(phases, mutant.msg)
            pause(graph, 0.02)  # the idle node takes the phase
            image = _image(before_rgb, tag, now + int((MAX_PHASE_AHEAD_S + 2.0) * 1e9))
            deliver(images, image)
            if verdicts[tag][0] != BAD:  # it may be taken: make sure it is consumed by its own image
                recognized_by(image, tag, 1.0, resends=1)
        # a last valid phase and image: everything before it has been handled
        deliver(phases, DemoPhase(phase=DemoPhase.BEFORE))
        pause(graph, 0.02)
        sentinel = _image(before_rgb, "phase-sentinel")
        deliver(images, sentinel)
        if not recognized_by(sentinel, "phase-sentinel", 2.0, resends=3):
            tally.fail("phase", "a valid phase was not taken (its image never recognized)")
        recognized = {d.header.frame_id for d in detections}
        for tag, (verdict, mutant) in verdicts.items():
            tally.record("phase", tag in recognized, verdict, mutant)
    except Stalled as exc:  # the transport, not a node's answer: stop the bursts, say so
        tally.fail("transport", "stalled", detail=str(exc))

    # ---- a valid before/after still gives the event (test_object_recognizer_node's scene).
    deliver(images, _image(before_rgb))
    before = call(graph, tally, RecognizeObjects, SERVICE, RecognizeObjects.Request(snapshot=DemoPhase.BEFORE))
    deliver(images, _image(after_rgb))
    n = len(events)
    after = call(graph, tally, RecognizeObjects, SERVICE, RecognizeObjects.Request(snapshot=DemoPhase.AFTER))
    try:
        poll_until(graph, lambda: len(events) > n, 10.0, "the demonstration event")
        event = events[-1]
        ok = (before.success and after.success and event.object_name == "orange"
              and abs(event.to_pose.x + 0.05) < 0.02 and abs(event.to_pose.y - 0.1) < 0.02)
    except GraphTimeout:
        ok, event = False, None
    if not ok:
        tally.fail("recognize", "a valid before/after gave no or a wrong event",
                   detail=f"{before and before.message} / {after and after.message} / {event}")
    if not process.alive:
        tally.fail("object_recognizer", "crash", detail=process.tail())
    tally.report()
    tally.check()
