"""Rendering: the cheap sensor camera, an overview camera for people, video and stills.

Headless by default (``MUJOCO_GL=egl``, set by the package; ``osmesa`` also works).  In
software GL, shadows, reflections and multi-sampling cost ~100x the frame time, so the *sensor* renderer turns them off and hides the robot
(geom group 2).  The *overview* renderer keeps shadows and 4x MSAA: it is
for people, not for the estimator.

Videos: mp4 through ``imageio-ffmpeg`` (a pip wheel that bundles ffmpeg, so a
fresh machine needs no system ffmpeg), falling back to gif (Pillow) when the
mp4 writer is unavailable or the path ends in ``.gif``.
"""
from __future__ import annotations

import os
import warnings
from pathlib import Path

import mujoco
import numpy as np

from .scene import GROUP_COLLISION, GROUP_ROBOT


def _headless_fallback() -> None:
    """Use EGL if mujoco was imported (choosing GLFW) before this package set MUJOCO_GL.

    ``mujoco`` picks its GL backend once, at import.  A notebook that did
    ``import mujoco`` first on a machine without a display would otherwise get
    GLFW and fail; switching the backend class before a ``Renderer`` is made
    fixes that.
    """
    from mujoco.rendering.classic import gl_context

    cls = getattr(gl_context, "GLContext", None)
    if cls is None or cls.__module__ != "mujoco.glfw" or os.environ.get("DISPLAY"):
        return
    try:
        from mujoco.egl import GLContext
    except Exception as e:  # pragma: no cover - depends on the machine
        raise RuntimeError("no display and no EGL: set MUJOCO_GL=egl (or osmesa) before "
                           "importing mujoco") from e
    gl_context.GLContext = GLContext


class CameraRenderer:
    """A ``mujoco.Renderer`` bound to one camera, with quality settings fixed at creation."""

    def __init__(self, model: mujoco.MjModel, camera: int | str, width: int, height: int,
                 *, fast: bool = True, show_robot: bool = False):
        _headless_fallback()
        old = model.vis.quality.offsamples
        if fast:
            model.vis.quality.offsamples = 0       # MSAA is fixed when the GL context is made
        try:
            self._r = mujoco.Renderer(model, height=height, width=width)
        finally:
            model.vis.quality.offsamples = old
        self.camera = camera
        self.opt = mujoco.MjvOption()
        self.opt.geomgroup[GROUP_COLLISION] = 0
        self.opt.sitegroup[:] = 0
        if not show_robot:
            self.opt.geomgroup[GROUP_ROBOT] = 0
        if fast:
            for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                         mujoco.mjtRndFlag.mjRND_SKYBOX, mujoco.mjtRndFlag.mjRND_FOG,
                         mujoco.mjtRndFlag.mjRND_HAZE):
                self._r.scene.flags[flag] = 0

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """RGB uint8 image (height, width, 3), row 0 at the top."""
        self._r.update_scene(data, camera=self.camera, scene_option=self.opt)
        return self._r.render()

    def close(self) -> None:
        if self._r is not None:
            self._r.close()
            self._r = None


class OverviewRenderer(CameraRenderer):
    """The people's view: fixed overview camera, robot visible.

    ``quality=True`` turns shadows and MSAA on (about 0.3-0.5 s per 640x480
    frame in software GL: fine for a still, too slow for video); the default
    renders in ~40 ms.
    """

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480,
                 camera: int | str = "overview", quality: bool = False):
        super().__init__(model, camera, width, height, fast=not quality, show_robot=True)


def side_by_side(overview: np.ndarray, sensor: np.ndarray) -> np.ndarray:
    """Overview frame with the (upscaled) sensor image inset in the top-right corner."""
    out = np.array(overview, copy=True)
    H, W = out.shape[:2]
    h, w = sensor.shape[:2]
    k = max(1, min(H // (2 * h), W // (3 * w)))
    big = np.repeat(np.repeat(sensor, k, axis=0), k, axis=1)
    bh, bw = big.shape[:2]
    out[2:2 + bh, W - bw - 2:W - 2] = big
    out[0:2, W - bw - 4:W] = 255
    out[2 + bh:4 + bh, W - bw - 4:W] = 255
    return out


class VideoWriter:
    """Append frames, get an mp4 (or gif).  Use as a context manager."""

    def __init__(self, path: str | Path, fps: float = 25.0):
        import imageio.v2 as iio

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = float(fps)
        self._frames: list[np.ndarray] | None = None
        self._w = None
        if self.path.suffix.lower() != ".gif":
            try:
                self._w = iio.get_writer(str(self.path), fps=self.fps, codec="libx264",
                                         quality=7, macro_block_size=8, format="FFMPEG")
            except Exception:       # no ffmpeg backend: fall back to a gif next to it
                self.path = self.path.with_suffix(".gif")
        if self._w is None:
            self._frames = []

    def append(self, frame: np.ndarray) -> None:
        f = np.asarray(frame, dtype=np.uint8)
        if self._w is not None:
            with warnings.catch_warnings():
                # the first frame starts ffmpeg; the child process only execs it, so JAX's
                # warning about forking a multithreaded process does not apply
                warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called", category=RuntimeWarning)
                self._w.append_data(f)
        else:
            self._frames.append(f)

    def close(self) -> Path:
        if self._w is not None:
            self._w.close()
            self._w = None
        elif self._frames is not None:
            import imageio.v2 as iio

            iio.mimsave(str(self.path), self._frames, duration=1.0 / self.fps, loop=0)
            self._frames = None
        return self.path

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def still(env, width: int = 640, height: int = 480, *, quality: bool = True,
          inset: bool = True) -> np.ndarray:
    """A nice overview frame of ``env`` now (shadows on), with the camera image inset."""
    frame = env.render_overview(width, height, quality=quality)
    img = env.last_image
    return side_by_side(frame, img) if inset and img is not None else frame


def show(frame: np.ndarray):
    """Display a frame inline in a notebook (falls back to returning a PIL image)."""
    from PIL import Image

    img = Image.fromarray(np.asarray(frame, dtype=np.uint8))
    try:
        from IPython.display import display

        display(img)
    except ImportError:
        pass
    return img
