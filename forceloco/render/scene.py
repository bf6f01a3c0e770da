"""Offscreen Go1 renderer (CPU: MUJOCO_GL=egl or osmesa) with the external force as an arrow."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from forceloco.render import RenderError
from forceloco.robot.model import render_model

ARROW_M_PER_N = 0.01  # arrow length per newton of force
ARROW_LIFT = np.array([0.0, 0.0, 0.15])  # arrows start above the trunk so the body never hides them
ARROW_RGBA = np.array([0.95, 0.25, 0.1, 1.0], dtype=np.float32)
ESTIMATE_RGBA = np.array([0.1, 0.6, 0.95, 1.0], dtype=np.float32)
TETHER_RGBA = np.array([0.85, 0.85, 0.8, 1.0], dtype=np.float32)


class Go1Renderer:
    """Renders one simulation's state with the mesh model; use as a context manager."""

    def __init__(self, width: int = 480, height: int = 360):
        self.model = render_model()
        self.data = mujoco.MjData(self.model)
        try:
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        except Exception as err:  # the GL backends raise several unrelated types
            raise RenderError(
                f"offscreen rendering failed ({err}); set MUJOCO_GL=egl or MUJOCO_GL=osmesa and "
                "install the system libraries: apt-get install -y libegl1 libgl1-mesa-dri libosmesa6"
            ) from err
        flags = self._renderer.scene.flags
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            flags[flag] = 0
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = self.model.body("trunk").id
        self.camera.distance = 1.3
        self.camera.elevation = -20.0
        self.camera.azimuth = 135.0

    def frame(
        self,
        qpos: np.ndarray,
        force_world: np.ndarray | None = None,
        estimate_world: np.ndarray | None = None,
        tether: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """RGB image (H, W, 3) uint8 of state `qpos`; forces (3,) N, world frame, as arrows
        from just above the trunk (applied: orange; estimated: blue); `tether` (start, end)
        world points, m, as a thin grey line (the leash)."""
        self.data.qpos[:] = qpos
        mujoco.mj_forward(self.model, self.data)
        self._renderer.update_scene(self.data, camera=self.camera)
        scene = self._renderer.scene
        start = self.data.xpos[self.model.body("trunk").id] + ARROW_LIFT
        for force, rgba in ((force_world, ARROW_RGBA), (estimate_world, ESTIMATE_RGBA)):
            if force is not None:
                add_force_arrow(scene, start, force, rgba)
        if tether is not None:
            add_connector(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.004, *tether, TETHER_RGBA)
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> Go1Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def add_connector(
    scene: mujoco.MjvScene, kind, width: float, start: np.ndarray, end: np.ndarray, rgba: np.ndarray
) -> None:
    """Append a connector geom (`kind`: arrow, capsule) from `start` to `end` (world, m) to
    `scene`, if it has room."""
    if scene.ngeom >= scene.maxgeom:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
    mujoco.mjv_connector(geom, kind, width, np.asarray(start, float), np.asarray(end, float))
    scene.ngeom += 1


def add_force_arrow(scene: mujoco.MjvScene, start: np.ndarray, force: np.ndarray, rgba: np.ndarray) -> None:
    """A force (3,) N, world frame, as an arrow of ARROW_M_PER_N m per N from `start` (skipped
    below 1 mN)."""
    force = np.asarray(force, dtype=float)
    if np.linalg.norm(force) > 1e-3:
        add_connector(scene, mujoco.mjtGeom.mjGEOM_ARROW, 0.012, start, start + ARROW_M_PER_N * force, rgba)


def write_video(path: Path, frames: list[np.ndarray], fps: float) -> None:
    """Write RGB frames as an H.264 MP4 (imageio-ffmpeg's bundled ffmpeg)."""
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    with imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=8) as writer:
        for frame in frames:
            writer.append_data(frame)


def write_png(path: Path, frame: np.ndarray) -> None:
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(path, frame)
