"""Hybrid force/position grasp control (paper section 3): parameters and the control law.
Plain Python; may import robot/ and the vocabulary."""
from pbd_grasp.control.hybrid import HybridController, Setpoints
from pbd_grasp.control.params import PAPER_T, ControllerParams

__all__ = ["PAPER_T", "ControllerParams", "HybridController", "Setpoints"]
