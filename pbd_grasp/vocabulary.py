"""The cell's shared vocabulary: every name, code and unit convention used on both sides of a message.

Each fact is defined here once and imported everywhere (the nodes, the simulator, the sweeps, the
database, the CLI): the 1 ms tick, the hand's joint and pad names, the outcome names of a grasp
attempt, the controller's phases, the objects, model variants and Barrett grasps, and the
conversions of ROS time stamps. Plain Python (no rclpy): nodes convert messages at their edge.

Units everywhere: angles [rad], lengths [m], forces [N], torques [N m], time [s] (or integer [ns]
where it says so).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# ----------------------------------------------------------------------------- time
TICK_S = 0.001  # one step of the simulator and of the 1 kHz control loop [s]
TICK_NS = 1_000_000  # the same in nanoseconds
NS_PER_S = 1_000_000_000
S_PER_NS = 1e-9  # seconds [s] of one nanosecond: `ns * S_PER_NS` is a duration in seconds


def stamp_ns(stamp) -> int:
    """Nanoseconds of a builtin_interfaces/Time (any object with `sec` and `nanosec`)."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def stamp_s(stamp) -> float:
    """Seconds [s] of a builtin_interfaces/Time (any object with `sec` and `nanosec`)."""
    return stamp.sec + stamp.nanosec * S_PER_NS


def set_stamp(stamp, ns: int) -> None:
    """Write `ns` [ns] into a builtin_interfaces/Time in place (sec, nanosec)."""
    stamp.sec, stamp.nanosec = divmod(int(ns), NS_PER_S)


def ns_of_s(seconds: float) -> int:
    """The nearest whole nanosecond [ns] of `seconds` [s]."""
    return int(round(seconds * NS_PER_S))


def tick_of_ns(ns: int) -> int:
    """The tick [-] whose simulated time is `ns` [ns] (states are stamped tick x TICK_NS)."""
    return ns // TICK_NS


# ----------------------------------------------------------------------------- the hand
# Actuated hand coordinates q, in this order, everywhere (controller, sim, HandCommand.joint_names).
HAND_DOF_NAMES = ("spread", "f1", "f2", "f3")
# Every joint of the BarrettHand model, the order of /hand/joint_states.
JOINT_NAMES = ("spread", "f1_proximal", "f1_distal", "f2_proximal", "f2_distal", "f3_proximal",
               "f3_distal")
# The joints of /hand/joint_states that are q (HAND_DOF_NAMES, in that order).
ACTUATED_JOINTS = ("spread", "f1_proximal", "f2_proximal", "f3_proximal")
# Tactile pads on the distal links, the order of /hand/tactile.
PAD_NAMES = ("f1_pad", "f2_pad", "f3_pad")

# ----------------------------------------------------------------------------- outcomes
# Outcomes of one grasp attempt, as the paper counts them (section 5.1).
FORCE_CLOSURE = "force_closure"
FAILED = "failed"
SIMULATION_ERROR = "simulation_error"
DISCARDED_TABLE = "discarded_table"
DISCARDED_REACH = "discarded_reach"
OUTCOMES = (FORCE_CLOSURE, FAILED, SIMULATION_ERROR, DISCARDED_TABLE, DISCARDED_REACH)
# An episode of the node graph whose controller stopped answering (hand_sim's GraspResult only: a sweep
# steps its controller in process and never stores it).
CONTROLLER_LOST = "controller_lost"
DISCARDS = (DISCARDED_TABLE, DISCARDED_REACH)
# An episode on the graph can also end because a client canceled its goal (never in a sweep, so never
# in the experience database, whose outcome column keeps OUTCOMES).
CANCELED = "canceled"
EPISODE_OUTCOMES = OUTCOMES + (CANCELED,)
# What placing the hand on an approach returns when it is not discarded.
PLACED = "placed"

# ----------------------------------------------------------------------------- controller phases
# Phases of the hybrid controller in one grasp (paper Fig. 7): closing under force control until the
# first contact, ramping the force set-point, holding it; settled once on target, failed when it
# cannot succeed; watchdog while states stop arriving.
IDLE = "idle"
CLOSING = "closing"
RAMPING = "ramping"
HOLDING = "holding"
SETTLED = "settled"
WATCHDOG = "watchdog"
CONTROLLER_PHASES = (IDLE, CLOSING, RAMPING, HOLDING, SETTLED, FAILED, WATCHDOG)

# ----------------------------------------------------------------------------- the cell
# The five objects of the cell and the two model variants of each (paper Fig. 4).
OBJECTS = ("rice_box", "zip_disc_box", "mug", "bottle", "orange")
VARIANTS = ("primitive", "detailed")
# Objects whose rotation about the table normal is not observable (phi undefined).
SYMMETRIC_OBJECTS = ("bottle", "orange")

# The three BarrettHand grasps (paper Fig. 1) and their execution strategies (paper section 4).
BARRETT_GRASPS = ("wrap", "two_finger_thumb", "precision_disc")
POWER = "power"
PRECISION = "precision"
STRATEGIES = (POWER, PRECISION)
# How a grasp is simulated: fingers closed kinematically to contact, or 1 kHz dynamics + controller.
KINEMATIC = "kinematic"
DYNAMIC = "dynamic"
MODES = (KINEMATIC, DYNAMIC)


def require(value, allowed: tuple, what: str):
    """`value` if it is one of `allowed`; ValueError naming `what` and the allowed values otherwise."""
    if value not in allowed:
        raise ValueError(f"unknown {what} {value!r}; expected one of {allowed}")
    return value


# ----------------------------------------------------------------------------- shared data types
@dataclass(frozen=True)
class TablePose:
    """Pose of an object resting on the table: x, y [m] in the table frame, phi [rad] about +z."""

    x: float
    y: float
    phi: float = 0.0


@dataclass(frozen=True)
class ObjectPlacement:
    """One object of a scene: its name (one of OBJECTS) and where it rests."""

    name: str
    pose: TablePose


@dataclass(frozen=True)
class Approach:
    """Approach vector in the target object's frame (paper section 4).

    theta [rad]: polar angle of the hand position from the object's +z axis (0 = from above);
    phi [rad]: azimuth about the object's +z axis; psi [rad]: hand roll about the approach axis;
    standoff [m]: start distance of the palm from the object's centre of mass along the approach.
    """

    theta: float
    phi: float
    psi: float
    standoff: float = 0.25


@dataclass
class HandState:
    """What the hand's sensors give after one step.

    q_rad: (4,) actuated coordinates (HAND_DOF_NAMES) [rad]; qd_rad_s: (4,) their velocities [rad/s];
    joint_positions_rad: (7,) every hand joint in JOINT_NAMES order (distal links included) [rad];
    tactile_n: (3,) normal force on the distal pads PAD_NAMES [N];
    time_s: simulated time [s]; tick: step index since reset.
    """

    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    joint_positions_rad: np.ndarray
    tactile_n: np.ndarray
    time_s: float
    tick: int


@dataclass
class Contacts:
    """Contacts on the target object, in the world frame.

    positions_m: (N, 3); normals: (N, 3) unit, pointing into the object; mu: (N,) friction;
    bodies: N hand body names touching; normal_force_n: (N,).
    """

    positions_m: np.ndarray
    normals: np.ndarray
    mu: np.ndarray
    bodies: tuple[str, ...] = ()
    normal_force_n: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass
class GraspOutcome:
    """Result of one grasp attempt (one row of the grasp-experience database).

    grasp_force_n: sum of the normal forces of the hand-object contacts [N] (the simulator's
    measurement, not the controller's filtered pad force).
    """

    outcome: str
    epsilon_l1: float = 0.0
    volume_l1: float = 0.0
    grasp_force_n: float = 0.0
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    final_q_rad: np.ndarray = field(default_factory=lambda: np.zeros(4))
    contacts: Contacts | None = None
    message: str = ""
