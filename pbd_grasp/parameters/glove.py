"""Parameters of node `glove` (pbd_grasp.nodes.glove; config/glove.yaml; sources: docs/glove.md)."""
from pbd_grasp.parameters import Parameter, Schema

NEXT = " (takes effect at the next demonstration)"


def _spread(name, default, description, unit=""):
    return Parameter(f"variability.{name}", default, description + NEXT, unit, 0.0, 10.0 if unit != "deg"
                     else 90.0, dynamic=True)


SCHEMA = Schema("glove", [
    Parameter("rate_hz", 100.0, "rate of the glove and tracker streams", "Hz", 10.0, 1000.0),
    Parameter("frame_id", "table", "frame of the tracker poses (table frame: origin table centre, z up)",
              dynamic=True),
    Parameter("demonstrator", 0, "who wears the glove when a StartDemonstration request leaves it at 0",
              "", 0, 1_000_000, dynamic=True),
    Parameter("idle_publish", True, "stream the resting hand between demonstrations", dynamic=True),
    Parameter("settle_s", 1.0, "a new demonstrator rests this long before their demonstration starts", "s",
              0.0, 60.0, dynamic=True),
    _spread("scale", 1.0, "multiplies every spread below"),
    _spread("hand_scale_std", 0.06, "SD of the hand length relative to the reference hand"),
    _spread("gain_std", 0.08, "per-sensor calibration gain error (log-normal SD)"),
    _spread("offset_std_deg", 5.0, "per-sensor calibration offset", "deg"),
    _spread("noise_std_deg", 0.5, "white sensor noise per sample", "deg"),
    _spread("rest_std_deg", 3.0, "personal relaxed-hand posture", "deg"),
    _spread("style_std_deg", 5.0, "personal way of forming each grasp type, per sensor", "deg"),
    _spread("trial_std_deg", 3.0, "re-grasp repeatability, per sensor", "deg"),
    _spread("speed_log_std", 0.20, "personal speed factor (log-normal SD)"),
    _spread("phase_log_std", 0.15, "duration jitter of each phase of one demonstration (log-normal SD)"),
    _spread("tilt_std_deg", 12.0, "wrist tilt at the grasp, personal and per trial", "deg"),
    _spread("tracker_pos_std_m", 0.0018, "magnetic tracker position noise", "m"),
    _spread("tracker_rot_std_deg", 0.5, "magnetic tracker rotation noise", "deg"),
])
