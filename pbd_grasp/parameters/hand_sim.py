"""Parameters of node `hand_sim` (pbd_grasp.nodes.hand_sim; config/hand_sim.yaml), and what they
configure: the lockstep protocol's times (`pacer_settings`), the scene at start (`initial_objects`) and the
simulator (`sim_params`)."""
import os

from pbd_grasp.lane.lockstep import SPIN_S, PacerSettings
from pbd_grasp.parameters import Parameter, Schema
from pbd_grasp.parameters.lane import REALTIME
from pbd_grasp.robot import limits
from pbd_grasp.robot.sim_settings import SimParams
from pbd_grasp.vocabulary import OBJECTS, VARIANTS, ObjectPlacement, TablePose

NEXT_EPISODE = " (takes effect at the next episode)"
PACER = ("start_timeout_s", "tick_timeout_s", "resend_s", "realtime", "controller_lost_s")  # PacerSettings' fields


def pacer_settings(values: dict) -> PacerSettings:
    """The lockstep protocol's times of the parameters `values`."""
    return PacerSettings(*(values[name] for name in PACER))


def initial_objects(values: dict) -> list[ObjectPlacement]:
    """The objects of parameters object_names and object_poses (x, y, phi per name)."""
    poses = values["object_poses"]
    return [ObjectPlacement(n, TablePose(*map(float, poses[3 * i:3 * i + 3])))
            for i, n in enumerate(values["object_names"])]


def sim_params(values: dict) -> SimParams:
    """The simulator's settings of the parameters `values` (the arm, its reach, the breakaway)."""
    return SimParams(arm_base_m=tuple(values["arm_base_m"]), reach_m=values["reach_m"],
                     wrist_offset_m=values["wrist_offset_m"], breakaway=values["breakaway"],
                     breakaway_force_n=values["breakaway_force_n"])


def snapshot_dir_problem(folder: str) -> str:
    """'' when `folder` ('' = no snapshots) is an existing folder hand_sim can write PNGs into, else why
    not. Checked in the set answer (a run-time value that failed later ended the node with a traceback),
    and nothing is created: a remote `ros2 param set` must not make folders on hand_sim's host."""
    if not folder:
        return ""
    if "\0" in folder or len(folder) > limits.MAX_PATH_CHARS:
        return f"parameter 'snapshot_dir' is not a path (NUL or > {limits.MAX_PATH_CHARS} characters)"
    if not os.path.isdir(folder):
        return f"parameter 'snapshot_dir' {folder!r} is not an existing folder (create it first)"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"parameter 'snapshot_dir' {folder!r} is not writable"
    return ""


def _check(values: dict) -> None:
    pacer_settings(values)
    problem = snapshot_dir_problem(values["snapshot_dir"])
    if problem:
        raise ValueError(problem)
    names, poses = values["object_names"], values["object_poses"]
    if len(poses) != 3 * len(names):
        raise ValueError(f"parameter 'object_poses' needs x, y, phi for each of the {len(names)} object_names, "
                         f"got {len(poses)} values")
    if len(set(names)) != len(names):
        raise ValueError(f"parameter 'object_names' repeats a name: {names}")
    for i, name in enumerate(names):
        limits.table_pose(f"parameter 'object_poses' of {name}", TablePose(*poses[3 * i:3 * i + 3]))


SCHEMA = Schema("hand_sim", [
    Parameter("realtime", False, "pace the 1 kHz steps to the wall clock instead of lockstep" + NEXT_EPISODE,
              dynamic=True),
    Parameter("start_timeout_s", 10.0, "no effort command for tick 0 this long after execute_grasp -> failed",
              "s", 0.0, limits.MAX_WAIT_S, open_low=True, dynamic=True),
    Parameter("tick_timeout_s", 0.05, "no command for the current tick this long -> step on the last one, "
              "counted", "s", 0.0, 10.0, open_low=True, dynamic=True),
    Parameter("resend_s", 0.02, "re-send the current state this often while its command is missing "
              "(< tick_timeout_s)", "s", 0.0, 10.0, open_low=True, dynamic=True),
    Parameter("controller_lost_s", 1.0, "no effort command at all this long (wall time) during an episode -> "
              "the episode ends as controller_lost (> tick_timeout_s)", "s", 0.0, limits.MAX_WAIT_S, open_low=True,
              dynamic=True),
    *REALTIME,
    Parameter("spin_s", SPIN_S, "busy-poll this long for a command before blocking (0: block at once)",
              "s", 0.0, 0.01, dynamic=True),
    Parameter("camera_rate_hz", 1.0, "rate of /camera/image_raw while no episode runs (0 = off)", "Hz",
              0.0, 60.0, dynamic=True),
    Parameter("markers_rate_hz", 30.0, "rate of /scene/markers during an episode, in simulated time (also "
              "on every scene and controller phase change; 0 = no markers)", "Hz", 0.0, 1000.0, dynamic=True),
    Parameter("camera_width", 640, "camera image width", "px", 16, 4096, dynamic=True),
    Parameter("camera_height", 480, "camera image height", "px", 16, 4096, dynamic=True),
    Parameter("snapshot_dir", "", "existing writable folder for a PNG of every final grasp, <plan_id>.png "
              "('' = none)",
              dynamic=True),
    Parameter("variant", "primitive", "object models of the initial scene", choices=VARIANTS),
    Parameter("object_names", list(OBJECTS), "objects of the initial scene", choices=OBJECTS),
    Parameter("object_poses", [-0.25, 0.12, 0.3, 0.05, 0.22, -0.4, 0.28, 0.15, 1.2, -0.28, -0.15, 0.0,
                               0.30, -0.12, 0.0],
              "x, y [m], phi [rad] per object of object_names, table frame"),
    Parameter("arm_base_m", list(limits.ARM_BASE_M), "shoulder of the virtual arm in the world", "m",
              -5.0, 5.0, length=3),
    Parameter("reach_m", limits.REACH_M, "the arm reaches this far from its shoulder (measured wrist_offset_m "
              "behind the palm); a start beyond it -> discarded_reach", "m", 0.0, limits.MAX_REACH_M, open_low=True),
    Parameter("wrist_offset_m", 0.0, "where the reach is measured: this far behind the palm along the approach",
              "m", 0.0, limits.MAX_REACH_M),
    Parameter("breakaway", False, "the TorqueSwitch of the dynamic step (false, the paper's model: each "
              "finger's distal joint keeps 1/3 of its proximal angle at any force)"),
    Parameter("breakaway_force_n", 3.0, "proximal-link contact force that releases the distal link", "N",
              0.0, limits.MAX_BREAKAWAY_FORCE_N, open_low=True),
], _check)
