"""MuJoCo simulation of the grasping cell: scene building (scene), hand placement (placement) and the
simulator (simulator.HandSimulator). Offscreen rendering uses EGL unless MUJOCO_GL says otherwise."""
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pbd_grasp.sim.simulator import HandSimulator, SimParams  # noqa: E402

__all__ = ["HandSimulator", "SimParams"]
