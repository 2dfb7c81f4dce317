"""Offscreen camera rendering, tuned for speed at policy resolution.

At 84x84 on a software rasteriser, shadows and multisampling cost far more than they show,
so :class:`CameraRenderer` turns both off unless asked for ``pretty`` frames (videos).
Multisampling is fixed when the GL framebuffer is created, hence ``offsamples`` is set on
the model just for the renderer's construction.
"""

from __future__ import annotations

import mujoco
import numpy as np

from optimus_envs.errors import InvalidInputError
from optimus_envs.robot.panda import VISUAL_GROUP
from optimus_envs.scene.builder import SCENE_GROUP


class CameraRenderer:
    """Renders named cameras of one model at one resolution."""

    def __init__(
        self,
        model: mujoco.MjModel,
        height: int,
        width: int,
        pretty: bool = False,
    ) -> None:
        if height > model.vis.global_.offheight or width > model.vis.global_.offwidth:
            raise InvalidInputError(
                f"Render size {height}x{width} exceeds the model's offscreen buffer "
                f"{model.vis.global_.offheight}x{model.vis.global_.offwidth}."
            )
        saved_samples = model.vis.quality.offsamples
        model.vis.quality.offsamples = 4 if pretty else 0
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        finally:
            model.vis.quality.offsamples = saved_samples
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = pretty
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = pretty
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        self._option.geomgroup[SCENE_GROUP] = 1
        self._option.geomgroup[VISUAL_GROUP] = 1
        self._model = model

    def render(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """An ``(H, W, 3)`` uint8 image from ``camera``."""
        self._renderer.update_scene(data, camera=camera, scene_option=self._option)
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()
