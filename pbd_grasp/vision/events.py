"""Which object the teacher moved: compare the detections before and after a demonstration."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pbd_grasp.vision.recognizer import Detection
from pbd_grasp.vocabulary import TablePose


@dataclass(frozen=True)
class MoveEvent:
    """The moved object, its poses before and after, and whether phi is meaningful."""

    object_name: str
    from_pose: TablePose
    to_pose: TablePose
    phi_defined: bool


def turn_rad(a: float, b: float, period_rad: float) -> float:
    """|b - a| [rad] of two rotations of an object that looks the same after period_rad, in
    [0, period / 2]."""
    return float(abs(np.mod(b - a + period_rad / 2, period_rad) - period_rad / 2))


def which_moved(before: list[Detection], after: list[Detection], min_move_m: float = 0.02,
                min_turn_rad: float = np.radians(15.0)) -> MoveEvent | None:
    """The object seen in both snapshots whose pose changed most, in units of the thresholds.

    An object counts as moved when its position changed by >= min_move_m [m] or (phi defined)
    its rotation by >= min_turn_rad [rad]. Returns None when nothing moved that much.
    """
    then = {d.name: d for d in before}
    best, best_change = None, 1.0
    for now in after:
        old = then.get(now.name)
        if old is None:
            continue
        change = np.hypot(now.pose.x - old.pose.x, now.pose.y - old.pose.y) / min_move_m
        if now.phi_defined:
            change = max(change, turn_rad(old.pose.phi, now.pose.phi, now.phi_period_rad) / min_turn_rad)
        if change >= best_change:
            best, best_change = MoveEvent(now.name, old.pose, now.pose, now.phi_defined), change
    return best
