"""HandSimulator's rendering: offscreen RGB images of a named camera or of the grasp from the side, and
the cameras' pinhole models (one mujoco.Renderer per image size, kept)."""
from __future__ import annotations

import mujoco
import numpy as np

from pbd_grasp.infra import safefile


class Rendering:
    """Images and camera models of HandSimulator's current state."""

    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        if key not in self._renderers:
            self._renderers[key] = mujoco.Renderer(self.model, height=height, width=width)
        return self._renderers[key]

    def render(self, camera: str = "table_cam", width: int = 640, height: int = 480) -> np.ndarray:
        """(height, width, 3) uint8 RGB image of a named camera."""
        self._camera_id(camera)
        renderer = self._renderer(width, height)
        renderer.update_scene(self.data, camera=camera)
        return renderer.render()

    def _camera_id(self, camera: str) -> int:
        cam = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam < 0:
            raise ValueError(f"unknown camera {camera!r}")
        return cam

    def camera_info(self, camera: str = "table_cam", width: int = 640, height: int = 480) -> dict:
        """Pinhole model of a camera: K (3, 3) [px], width, height, world_from_camera (4, 4) with the
        camera in the optical convention (x right, y down, z forward)."""
        cam = self._camera_id(camera)
        fy = 0.5 * height / np.tan(np.deg2rad(self.model.cam_fovy[cam]) / 2)
        k = np.array([[fy, 0.0, width / 2], [0.0, fy, height / 2], [0.0, 0.0, 1.0]])
        pose = np.eye(4)
        pose[:3, :3] = self.data.cam_xmat[cam].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
        pose[:3, 3] = self.data.cam_xpos[cam]
        return {"K": k, "width": width, "height": height, "world_from_camera": pose}

    def snapshot(self, width: int = 640, height: int = 480) -> np.ndarray:
        """(height, width, 3) uint8 RGB image of the hand and target from the side (like the paper's
        Fig. 6)."""
        cam = mujoco.MjvCamera()
        cam.lookat[:] = self.data.xpos[self._target_body]
        cam.distance, cam.azimuth, cam.elevation = 0.55, -60.0, -25.0
        renderer = self._renderer(width, height)
        renderer.update_scene(self.data, camera=cam)
        return renderer.render()

    def snapshot_png(self, path, width: int = 640, height: int = 480) -> None:
        """Write `snapshot` as a PNG file."""
        import cv2

        ok, png = cv2.imencode(".png", cv2.cvtColor(self.snapshot(width, height), cv2.COLOR_RGB2BGR))
        if not ok:
            raise OSError(f"could not encode the snapshot for {path}")
        safefile.write(path, png.tobytes())  # never through a link planted at the name
