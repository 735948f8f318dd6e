"""QoS profiles of the cell's topics, for the nodes and the graph client.

Every profile is keep-last and, but for MARKERS and VIEWER, reliable; they differ in depth and durability.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def reliable(depth: int, transient_local: bool = False) -> QoSProfile:
    """Reliable keep-last `depth` [messages]; transient-local: late joiners get the history."""
    durability = DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      durability=durability)


def best_effort(depth: int) -> QoSProfile:
    """Best-effort volatile keep-last `depth` [messages]: no repairs, a writer never waits for a reader."""
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST,
                      durability=DurabilityPolicy.VOLATILE)


# The 1 kHz lockstep loop needs every message: reliable, and a writer history deep enough (1 s) that
# nothing is overwritten before a slow reader (the recorder, stalled by an image) has acknowledged it.
LOCKSTEP = reliable(1000)
# Events and plans.
EVENTS = reliable(10)
# Latest detections / plan / episode: late joiners get the last one.
LATCHED = reliable(1, transient_local=True)
# Streams that run from a node's start (glove, camera, controller status) are transient-local with a
# history covering the start-up of a graph: a late-joining recorder still gets every message.
STREAM = reliable(1000, transient_local=True)  # glove: 10 s of the 100 Hz stream
CAMERA = reliable(10, transient_local=True)  # images (0.9 MB each): 10 s at the idle rate of 1 Hz
STATUS = reliable(100, transient_local=True)  # controller status and diagnostics: 10 s at 10 Hz
# /scene/markers (~10-20 kB each, 30 Hz of simulated time, ~90/s of wall time in lockstep) is published
# as serialized bytes (pbd_grasp.viz.cdr); with rmw_fastrtps (Jazzy) a reliable reader of such samples
# breaks when they reach it as a repair: a transient-local writer's history never arrives and the
# reader's participant stops answering service calls (reproduced); a volatile reliable one stalled a
# demo under load. Best effort: no repairs; a recorder or viewer may miss a frame, never the cell.
# hand_sim re-sends the scene every second while idle (a viewer that joins sees it).
MARKERS = best_effort(100)

# The viewers' mirrors of the 1 kHz lane (pbd_grasp.lane.lockstep.viewer_topic): the newest one only, and
# the lane's writers never wait for a viewer.
VIEWER = best_effort(1)


def reader(profile: QoSProfile) -> QoSProfile:
    """The subscription side of a stream profile: volatile, so that it matches volatile publishers
    (a test, a player) as well as the transient-local ones of the cell."""
    return reliable(profile.depth)
