"""MuJoCo simulation of the grasping cell: scene building (scene), the simulator (simulator.HandSimulator)
and its parts, one job each: hand placement (placement), stepping with breakaway and tactile readings
(stepping), contacts and grasp quality (evaluation), the kinematic auto-grasp (auto_grasp), images and
camera models (rendering). Offscreen rendering uses EGL unless MUJOCO_GL says otherwise."""
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pbd_grasp.sim.simulator import HandSimulator, SimParams  # noqa: E402

__all__ = ["HandSimulator", "SimParams"]
