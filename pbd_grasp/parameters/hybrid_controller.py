"""Parameters of node `hybrid_controller` (pbd_grasp.nodes.hybrid_controller; config/hybrid_controller.yaml).

The law's parameters are those of pbd_grasp.control.ControllerParams (same names and defaults); the
check across them builds one, so a singular T is refused like a negative gain.
"""
from pbd_grasp.control.params import PAPER_FORCE_N, WATCHDOG_ACTIONS, ControllerParams
from pbd_grasp.lane.lockstep import SPIN_S
from pbd_grasp.parameters import Parameter, Schema
from pbd_grasp.parameters.lane import REALTIME
from pbd_grasp.robot import limits

_D = ControllerParams()
NEXT_EPISODE = " (takes effect at the next episode)"


def _law(name, description, unit="", low=None, high=None, open_low=False, length=None, choices=()):
    default = getattr(_D, name)
    default = default.reshape(-1).tolist() if hasattr(default, "reshape") else default
    return Parameter(name, default, description + NEXT_EPISODE, unit, low, high, open_low, choices, length,
                     dynamic=True)


def _check(values: dict) -> None:
    ControllerParams.from_dict(values)


SCHEMA = Schema("hybrid_controller", [
    _law("transform", "T of paper eq. (1), 16 values row-major: x = T q (spread, closure, centering, "
         "stability); invertible", low=-100.0, high=100.0, length=16),
    _law("gains", "diagonal of D: spread [N m/rad], closure force [N m/N], centering, stability [N m/rad]",
         low=0.0, high=limits.MAX_GAIN, length=4),
    _law("close_force_n", "closure-force set-point before contact (closing torque D[1] x this)", "N",
         0.0, limits.MAX_FORCE_SETPOINT_N),
    _law("contact_threshold_n", "filtered closure force that counts as first contact", "N",
         0.0, limits.MAX_FORCE_SETPOINT_N),
    _law("ramp_s", "ramp of the force set-point from the contact force to the grasp force", "s",
         0.0, limits.MAX_EPISODE_S),
    _law("filter_cutoff_hz", "cut-off of the first-order low-pass on the tactile pads", "Hz", 0.0, 500.0,
         open_low=True),
    _law("dt_s", "nominal tick, used when the state time does not advance", "s", 0.0, 0.1, open_low=True),
    _law("torque_limit_nm", "saturation of each actuator torque (spread, f1, f2, f3)", "N m", 0.0, 10.0,
         length=4),
    _law("settle_tolerance", "|force - set-point| / set-point that counts as on target", "", 0.0, 1.0,
         open_low=True),
    _law("settle_hold_s", "on target this long in the hold phase -> settled", "s", 0.0, limits.MAX_EPISODE_S),
    _law("close_timeout_s", "no contact this long after the start -> failed", "s", 0.0, limits.MAX_EPISODE_S,
         open_low=True),
    _law("lost_contact_s", "force below the contact threshold this long after contact -> failed", "s",
         0.0, limits.MAX_EPISODE_S),
    _law("watchdog_s", "no fresh state this long (wall clock) -> safe command", "s", 0.0, 10.0, open_low=True),
    _law("watchdog_action", "safe command: hold the last one or open the fingers", choices=WATCHDOG_ACTIONS),
    _law("open_torque_nm", "finger torque of the 'open' safe command", "N m", 0.0, 10.0),
    Parameter("default_force_setpoint_n", PAPER_FORCE_N, "grasp force of a plan whose force_setpoint is 0 "
              "(paper: 5 N)" + NEXT_EPISODE, "N", 0.0, limits.MAX_FORCE_SETPOINT_N, open_low=True, dynamic=True),
    Parameter("status_rate_hz", 10.0, "rate of /controller/status and /diagnostics", "Hz", 0.0, 100.0,
              open_low=True, dynamic=True),
    *REALTIME,
    Parameter("spin_s", SPIN_S, "busy-poll this long for the next state before blocking (0: block at once)",
              "s", 0.0, 0.01, dynamic=True),
    Parameter("episode_log_dir", "", "folder for a per-tick log of every episode, <plan_id>.npz ('' = none)",
              dynamic=True),
    Parameter("episode_log_max_s", 60.0, "longest episode log kept", "s", 0.0, limits.MAX_EPISODE_S,
              open_low=True, dynamic=True),
], _check)
