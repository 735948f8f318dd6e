"""The physical bounds of the cell, stated once, and the checks that enforce them at every edge.

Messages, services, node parameters, the command line and the plain-Python APIs (HandSimulator,
execution, sweeps) refuse a value outside these bounds with a ValueError that names the value and the
bound, so that no NaN, infinity or absurd number gets into a simulation, a plan or a database.
Units: [m], [rad], [N], [N m], [s].
"""
from __future__ import annotations

import math
import re

from pbd_grasp.vocabulary import NS_PER_S, Approach, TablePose

# The table top (models/scene/cell.xml): half size in x and y of the table frame [m].
TABLE_HALF_EXTENT_M = (0.6, 0.4)
# The virtual arm that carries the hand: its shoulder in the world [m] and its reach [m].
ARM_BASE_M = (0.0, 0.55, 0.75)
REACH_M = 1.0
# Largest arm reach (and wrist offset) a SimParams or a hand_sim parameter may give [m].
MAX_REACH_M = 5.0
# Any angle given to the cell (approach angles, object rotations) lies within +-MAX_ANGLE_RAD.
MAX_ANGLE_RAD = 4 * math.pi
# The start of an approach: palm distance from the object's centre of mass (0, MAX_STANDOFF_M] [m]
# (one beyond the arm's reach is a legal approach that the simulator discards).
MAX_STANDOFF_M = 5.0
# BarrettHand BH8-280 joint ranges (models/barrett_hand/README.md): spread, proximal links [rad].
SPREAD_RANGE_RAD = (0.0, math.pi)
PROXIMAL_RANGE_RAD = (0.0, math.radians(140.0))
# A measured joint angle may lie this far outside its joint's range (soft limits, contact) [rad];
# farther is not a state of this hand (a bad sample).
STATE_MARGIN_RAD = 0.2
# A fingertip pad's measured normal force lies in [0, MAX_PAD_FORCE_N] [N] (50x its sensing range;
# more, or a negative force, is not a measurement).
MAX_PAD_FORCE_N = 1000.0
# Actuator torque limits (spread, f1, f2, f3) [N m]: the motors' ctrlrange in bh280.xml.
TORQUE_LIMIT_NM = (1.0, 1.5, 1.5, 1.5)
# A grasp episode: at most this much simulated time [s] (600 000 ticks; the paper's episodes last 5 s).
MAX_EPISODE_S = 600.0
# Grasp force set-point [N]: the fingertip sensing range of the BH8-280 (about 20 N at 5 cm).
MAX_FORCE_SETPOINT_N = 20.0
# Largest proximal-link force at which the TorqueSwitch may be set to break away [N].
MAX_BREAKAWAY_FORCE_N = 100.0
# Diagonal of the controller's D: each gain within [0, MAX_GAIN].
MAX_GAIN = 100.0
# Precision strategy: retractions (a uint8 in GraspPlan) and the total distance [m].
MAX_RETRACTIONS = 255
MAX_RETRACTION_M = 0.2
# Anything the graph waits for on the wall clock (timeouts, deadlines) [s].
MAX_WAIT_S = 3600.0


def bounded(name: str, value, low: float, high: float) -> float:
    """`value` as a float if finite and within [low, high], else ValueError naming `name`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if not low <= v <= high:
        raise ValueError(f"{name} must be within [{low:g}, {high:g}], got {v:g}")
    return v


def positive(name: str, value, high: float) -> float:
    """`value` as a float if finite, > 0 and <= high, else ValueError naming `name`."""
    v = bounded(name, value, 0.0, high)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {v:g}")
    return v


def angle(name: str, value) -> float:
    """A finite angle within +-MAX_ANGLE_RAD [rad]."""
    return bounded(name, value, -MAX_ANGLE_RAD, MAX_ANGLE_RAD)


def stamp(stamp) -> str:
    """'' for a well-formed builtin_interfaces/Time (0 <= nanosec < 1e9), else why it is not (such a
    stamp would convert to seconds other than it says)."""
    return stamp_parts(stamp.sec, stamp.nanosec)


def stamp_parts(sec: int, nanosec: int) -> str:
    """`stamp` of a time stamp given as its two fields [s], [ns]."""
    if not 0 <= nanosec < NS_PER_S:
        return f"time stamp {sec} s {nanosec} ns is malformed (nanosec must be < 1e9)"
    return ""


# Strings of messages, requests and parameters: a 1 MB id carried on every 1 kHz message turned a force
# closure into a failure and cost ~600 MB per node. Ids (plan ids, names of objects, grasps, joints,
# topics) fit in MAX_ID_CHARS, a path in MAX_PATH_CHARS (PATH_MAX).
MAX_ID_CHARS = 256
MAX_PATH_CHARS = 4096


def text(name: str, value: str, max_chars: int = MAX_ID_CHARS) -> str:
    """`value` if it is a str of at most `max_chars` characters without NUL, else ValueError naming `name`."""
    if not isinstance(value, str):
        raise ValueError(f"{name} must be a string, got {type(value).__name__}")
    if len(value) > max_chars:
        raise ValueError(f"{name} has {len(value)} characters, more than the {max_chars} allowed")
    if "\0" in value:
        raise ValueError(f"{name} contains a NUL character")
    return value


_NOT_FILE_SAFE = re.compile(r"[^A-Za-z0-9._-]")
MAX_FILE_STEM = 120  # characters of a file name made from an id (a file system allows 255 bytes)


def file_stem(name: str, default: str) -> str:
    """`name` (a plan id, ...) as one file name inside a folder: characters other than letters, digits,
    '.', '_' and '-' become '_', leading dots are dropped, at most MAX_FILE_STEM characters; `default`
    when nothing is left. Ids made of those characters stay as they are."""
    stem = _NOT_FILE_SAFE.sub("_", name).lstrip(".")[:MAX_FILE_STEM]
    return stem or default


def table_pose(name: str, pose: TablePose) -> TablePose:
    """`pose` if its x, y lie on the table top and phi is a bounded finite angle; else ValueError."""
    for axis, value in (("x", pose.x), ("y", pose.y), ("phi", pose.phi)):
        try:
            finite = math.isfinite(float(value))
        except (TypeError, ValueError):
            finite = False
        if not finite:
            raise ValueError(f"{name}: {axis} must be finite, got {value!r}")
    hx, hy = TABLE_HALF_EXTENT_M
    if abs(pose.x) > hx or abs(pose.y) > hy:
        raise ValueError(f"{name} ({pose.x:.3f}, {pose.y:.3f}) m is off the table (|x| <= {hx}, |y| <= {hy})")
    angle(f"{name}: phi", pose.phi)
    return pose


def approach(a: Approach) -> Approach:
    """`a` if its angles are finite and bounded and its standoff within (0, MAX_STANDOFF_M]."""
    for field in ("theta", "phi", "psi"):
        angle(f"approach {field}", getattr(a, field))
    positive("approach standoff [m]", a.standoff, MAX_STANDOFF_M)
    return a


def preshape(name: str, values: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """(spread, f1, f2, f3) [rad] if each lies in the joint's range, else ValueError naming `name`."""
    ranges = (SPREAD_RANGE_RAD,) + (PROXIMAL_RANGE_RAD,) * 3
    return tuple(bounded(f"{name}[{i}]", v, lo, hi) for i, (v, (lo, hi)) in enumerate(zip(values, ranges)))


def gains(name: str, values: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """Four gains each within [0, MAX_GAIN], else ValueError naming `name`."""
    return tuple(bounded(f"{name}[{i}]", v, 0.0, MAX_GAIN) for i, v in enumerate(values))


def hand_state(q, tactile) -> str:
    """'' if q (spread, f1, f2, f3) [rad] lie within their joints' ranges +- STATE_MARGIN_RAD and the
    3 pad forces [N] within [0, MAX_PAD_FORCE_N], else the reason they do not (a state sample)."""
    ranges = (SPREAD_RANGE_RAD,) + (PROXIMAL_RANGE_RAD,) * 3
    for i, (v, (lo, hi)) in enumerate(zip(q, ranges)):
        if not lo - STATE_MARGIN_RAD <= v <= hi + STATE_MARGIN_RAD:
            return f"joint {i} at {v:g} rad is outside its range [{lo:g}, {hi:g}] rad (+- {STATE_MARGIN_RAD})"
    for i, f in enumerate(tactile):
        if not 0.0 <= f <= MAX_PAD_FORCE_N:
            return f"pad force {i} = {f:g} N is outside [0, {MAX_PAD_FORCE_N:g}] N"
    return ""


_L0, _L1, _L2, _L3 = TORQUE_LIMIT_NM


def efforts(values) -> str:
    """'' if `values` are 4 finite torques within TORQUE_LIMIT_NM, else the reason they are not
    (checked on every 1 kHz command: the common case costs four comparisons)."""
    if len(values) != 4:
        return f"need 4 torques (spread, f1, f2, f3) [N m], got {len(values)}"
    a, b, c, d = values
    if abs(a) <= _L0 and abs(b) <= _L1 and abs(c) <= _L2 and abs(d) <= _L3:  # False for NaN
        return ""
    for i, (v, limit) in enumerate(zip(values, TORQUE_LIMIT_NM)):
        if not math.isfinite(v):
            return f"torque {i} is not finite ({v!r})"
        if abs(v) > limit:
            return f"torque {i} = {v:g} N m exceeds the actuator limit {limit} N m"
    return ""  # unreachable: one of the four failed the fast check
