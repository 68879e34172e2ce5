"""Offscreen rendering of the drawing scene with MuJoCo's own renderer (no window).

The OpenGL context comes from ``MUJOCO_GL`` (default ``egl``: headless, hardware or Mesa's
software rasteriser; ``osmesa`` also works headless; ``glfw`` needs a display), created here
directly through MuJoCo's ``mujoco.egl`` / ``mujoco.osmesa`` / ``mujoco.glfw`` context classes,
so the choice works even after ``mujoco`` was imported. Where none can be created,
:class:`~kdtransfer.exceptions.RenderError` says what was tried and how to get one.

A frame is ``mjv_updateScene`` (free camera looking at the mat), extra geoms appended to the
scene by the caller (ink trail, mat cells), ``mjr_render`` into the offscreen buffer, text
drawn with ``mjr_overlay`` and ``mjr_readPixels`` (flipped to top-down rows). Shadows,
reflections and the skybox are off: with them a 640 × 480 frame costs several times more in
software rendering (the measured costs are in ``benchmarks/results``).
"""

from __future__ import annotations

import os
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from kdtransfer.exceptions import ParameterError, RenderError

GL_BACKENDS = ("egl", "osmesa", "glfw")
INSTALL_HINT = (
    "install an OpenGL backend for offscreen rendering: EGL (Debian: apt-get install libegl1 "
    "libgl1-mesa-dri) and MUJOCO_GL=egl, or OSMesa (apt-get install libosmesa6) and "
    "MUJOCO_GL=osmesa"
)
MAX_GEOM = 4000
_CONTEXTS: dict[tuple[str, int, int], Any] = {}  # one GL context per backend and size, per process


def gl_backend() -> str:
    """The backend ``MUJOCO_GL`` asks for (``egl`` when unset)."""
    name = os.environ.get("MUJOCO_GL", "").strip().lower() or "egl"
    if name == "glx":
        name = "glfw"
    if name not in GL_BACKENDS:
        raise RenderError(f"MUJOCO_GL={name!r} cannot render offscreen; use one of {GL_BACKENDS}")
    return name


def gl_context(width: int, height: int) -> Any:
    """A current OpenGL context of the :func:`gl_backend` (``RenderError`` if impossible);
    created once per process and size, then reused (creating one is slow in software GL)."""
    name = gl_backend()
    ctx = _CONTEXTS.get((name, width, height))
    if ctx is not None:
        ctx.make_current()
        return ctx
    try:
        if name == "egl":
            from mujoco.egl import GLContext
        elif name == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco.glfw import GLContext
        ctx = GLContext(width, height)
        ctx.make_current()
    except Exception as exc:  # ImportError, RuntimeError, OpenGL errors ...
        raise RenderError(
            f"no OpenGL context for offscreen rendering with MUJOCO_GL={name!r} "
            f"({type(exc).__name__}: {' '.join(str(exc).split())}); {INSTALL_HINT}"
        ) from None
    _CONTEXTS[name, width, height] = ctx
    return ctx


class OffscreenRenderer:
    """Renders frames (height, width, 3) uint8 of a model from a free camera.

    Args:
        model: the scene's model (its offscreen buffer must hold width × height).
        width, height: frame size, pixels.
        lookat: camera target (world, m); distance, azimuth, elevation: camera pose (m, deg).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int,
        height: int,
        lookat: tuple[float, float, float],
        distance: float = 0.85,
        azimuth: float = 150.0,
        elevation: float = -35.0,
    ) -> None:
        buf = model.vis.global_
        if not (16 <= width <= buf.offwidth and 16 <= height <= buf.offheight):
            raise ParameterError(
                f"video size must be within 16 × 16 … {buf.offwidth} × {buf.offheight} "
                f"pixels (the model's offscreen buffer), got {width} × {height}"
            )
        self.width, self.height = int(width), int(height)
        self.model = model
        self._ctx = gl_context(self.width, self.height)
        self.context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        self.scene = mujoco.MjvScene(model, maxgeom=MAX_GEOM)
        for flag in (
            mujoco.mjtRndFlag.mjRND_SHADOW,
            mujoco.mjtRndFlag.mjRND_REFLECTION,
            mujoco.mjtRndFlag.mjRND_SKYBOX,
        ):
            self.scene.flags[flag] = 0
        self.option = mujoco.MjvOption()
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = lookat
        self.camera.distance, self.camera.azimuth, self.camera.elevation = (
            distance,
            azimuth,
            elevation,
        )
        self.viewport = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)

    def update(self, d: mujoco.MjData) -> mujoco.MjvScene:
        """The scene of state ``d``; append extra geoms to it before :meth:`render`."""
        mujoco.mjv_updateScene(
            self.model,
            d,
            self.option,
            None,
            self.camera,
            mujoco.mjtCatBit.mjCAT_ALL,
            self.scene,
        )
        return self.scene

    def add_geom(
        self,
        kind: int,
        size: NDArray[np.float64],
        pos: NDArray[np.float64],
        mat: NDArray[np.float64],
        rgba: NDArray[np.float32],
    ) -> bool:
        """Append one decorative geom (False when the scene is full)."""
        scn = self.scene
        if scn.ngeom >= scn.maxgeom:
            return False
        mujoco.mjv_initGeom(scn.geoms[scn.ngeom], kind, size, pos, mat, rgba)
        scn.ngeom += 1
        return True

    def add_segment(
        self, a: NDArray[np.float64], b: NDArray[np.float64], width: float, rgba
    ) -> bool:
        """Append a capsule from a to b (world, m) of radius ``width``."""
        scn = self.scene
        if scn.ngeom >= scn.maxgeom:
            return False
        g = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(
            g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba
        )
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, width, a, b)
        scn.ngeom += 1
        return True

    def render(self, text: tuple[str, str] | None = None) -> NDArray[np.uint8]:
        """Draw the scene (and ``text`` = (labels, values) at the top left); the RGB frame."""
        self._ctx.make_current()
        mujoco.mjr_render(self.viewport, self.scene, self.context)
        if text is not None:
            mujoco.mjr_overlay(
                mujoco.mjtFont.mjFONT_NORMAL,
                mujoco.mjtGridPos.mjGRID_TOPLEFT,
                self.viewport,
                text[0],
                text[1],
                self.context,
            )
        mujoco.mjr_readPixels(self._rgb, None, self.viewport, self.context)
        return self._rgb[::-1]

    def close(self) -> None:
        """Free this renderer's GL resources (the process keeps the GL context for the next)."""
        if self._ctx is not None:
            self._ctx.make_current()
            self.context.free()
            self._ctx = None
