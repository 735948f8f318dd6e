"""The simulated teacher's hand as an 18-sensor CyberGlove sees it, and the ten grasp postures.

Sensor set: the usual 18-sensor CyberGlove (docs/facts.md section 1): thumb rotation, MCP and IP flexion,
thumb-index abduction; MCP and PIP flexion of index, middle, ring and little finger; the three
remaining finger abductions; palm arch; wrist pitch and yaw. All angles in degrees in this module
(postures are easier to read and check that way); the generator converts to radians.

The ten grasp types are Cutkosky's leaf grasps chosen in docs/facts.md section 1. Postures are joint
angles of a reference hand (hand length ~19 cm) holding a reference object (grasp width 70 mm);
they are our estimates of the taxonomy's drawings, not measurements.
"""
from __future__ import annotations

import numpy as np

SENSOR_NAMES = (
    "thumb_rotation", "thumb_mcp", "thumb_ip", "thumb_index_abduction",
    "index_mcp", "index_pip", "middle_mcp", "middle_pip",
    "ring_mcp", "ring_pip", "little_mcp", "little_pip",
    "index_middle_abduction", "middle_ring_abduction", "ring_little_abduction",
    "palm_arch", "wrist_pitch", "wrist_yaw",
)
N_SENSORS = len(SENSOR_NAMES)
# Sensors of the hand proper (everything but the two wrist angles): segmentation and features.
HAND_SENSORS = np.arange(16)
# Flexion sensors whose angle grows when the fingers close around a smaller object / with a larger hand.
FLEXION_SENSORS = np.array([1, 2, 4, 5, 6, 7, 8, 9, 10, 11])

# Cutkosky number of each of the ten grasp types, in the class order used everywhere.
GRASP_TYPES = {
    "large_diameter": 1,
    "small_diameter": 2,
    "medium_wrap": 3,
    "adducted_thumb": 4,
    "thumb_4_finger": 6,
    "thumb_index_finger": 9,
    "power_sphere": 11,
    "precision_disk": 12,
    "precision_sphere": 13,
    "tripod": 14,
}
GRASP_NAMES = tuple(GRASP_TYPES)

# Relaxed open hand resting on the table [deg], SENSOR_NAMES order.
REST_POSTURE_DEG = np.array(
    [10, 10, 10, 30, 15, 20, 15, 20, 15, 20, 15, 20, 10, 8, 10, 5, 0, 0], dtype=float)

# Grasp postures [deg] (10, 18): thumb rot/mcp/ip/abd, i/m/r/l mcp+pip, 3 abductions, arch, wrist.
GRASP_POSTURES_DEG = {
    "large_diameter":     [55, 20, 20, 50, 38, 32, 38, 32, 38, 32, 38, 32, 4, 4, 4, 14, 10, 0],
    "small_diameter":     [45, 35, 40, 28, 72, 78, 74, 80, 74, 80, 72, 78, 2, 2, 2, 22, 10, 0],
    "medium_wrap":        [50, 28, 30, 38, 55, 55, 56, 57, 56, 57, 55, 55, 3, 3, 3, 18, 10, 0],
    "adducted_thumb":     [12, 12, 10, 6, 60, 62, 62, 64, 62, 64, 60, 62, 2, 2, 2, 12, 15, 5],
    "thumb_4_finger":     [62, 22, 18, 55, 42, 22, 42, 22, 40, 22, 38, 22, 8, 6, 8, 20, 5, 0],
    "thumb_index_finger": [50, 22, 18, 38, 42, 42, 60, 68, 64, 72, 66, 74, 12, 6, 4, 10, 5, -5],
    "power_sphere":       [62, 28, 28, 52, 46, 46, 46, 46, 46, 46, 46, 46, 20, 18, 20, 32, -10, 0],
    "precision_disk":     [58, 20, 14, 62, 30, 18, 30, 18, 30, 18, 30, 18, 26, 22, 26, 16, -15, 0],
    "precision_sphere":   [56, 24, 20, 50, 36, 36, 36, 36, 36, 36, 36, 36, 16, 12, 16, 22, -15, 0],
    "tripod":             [55, 24, 20, 42, 42, 36, 44, 38, 62, 62, 66, 66, 6, 5, 9, 14, -5, 0],
}

# Wrist tilt of the grasp (angle between palm normal and straight down) [deg]: side grasps ~90,
# grasps from above ~0. The demonstrator's style varies it (see Variability.approach_tilt_std_deg).
APPROACH_TILT_DEG = {
    "large_diameter": 85, "small_diameter": 85, "medium_wrap": 85, "adducted_thumb": 80,
    "thumb_4_finger": 45, "thumb_index_finger": 55, "power_sphere": 30, "precision_disk": 10,
    "precision_sphere": 20, "tripod": 40,
}

# Characteristic grasp width of each object [m] (approximate sizes of the paper's five objects).
OBJECT_GRASP_WIDTH_M = {
    "rice_box": 0.065, "zip_disc_box": 0.090, "mug": 0.080, "bottle": 0.070, "orange": 0.075,
}
# Height of the grasp point above the table [m].
OBJECT_GRASP_HEIGHT_M = {
    "rice_box": 0.09, "zip_disc_box": 0.05, "mug": 0.05, "bottle": 0.11, "orange": 0.04,
}
REFERENCE_WIDTH_M = 0.070


def grasp_posture_deg(grasp_type: str) -> np.ndarray:
    """(18,) reference posture of `grasp_type` [deg]. Raises ValueError naming the known types."""
    if grasp_type not in GRASP_POSTURES_DEG:
        raise ValueError(f"unknown grasp type {grasp_type!r}; expected one of {GRASP_NAMES}")
    return np.asarray(GRASP_POSTURES_DEG[grasp_type], dtype=float)
