"""Rendering: the cheap sensor camera, an overview camera for people, video and stills.

Headless by default (``MUJOCO_GL=egl``, set by the package; ``osmesa`` also works).  In
software GL, shadows, reflections and multi-sampling cost ~100x the frame time, so the *sensor* renderer turns them off and hides the robot
(geom group 2).  The *overview* renderer keeps shadows and 4x MSAA: it is
for people, not for the estimator.

Videos: H.264 mp4 written by the ffmpeg binary that the ``imageio-ffmpeg`` wheel
bundles (a fresh machine needs no system ffmpeg), falling back to gif (Pillow) when
that binary is unavailable or the path ends in ``.gif``. ffmpeg is started here with
``subprocess`` and ``start_new_session=True`` (its own process group, so a Ctrl-C in
the notebook does not cut the video short), not through imageio's writer: that one
passes ``preexec_fn=os.setpgrp``, and a ``preexec_fn`` makes Python run the at-fork
hooks in the parent, among them JAX's, which warns that ``os.fork()`` was called in a
multithreaded process. Without ``preexec_fn`` the child is started without running
Python code between fork and exec, so nothing warns.
"""
from __future__ import annotations

import functools
import os
import subprocess
import tempfile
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


@functools.lru_cache(maxsize=64)
def caption_strip(text: str, color: str, width: int, height: int = 28) -> np.ndarray:
    """A ``(height, width, 3)`` uint8 strip: a colour swatch and ``text`` on white (cached per text,
    so that a video pays for the few distinct captions once)."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width / 100, height / 100), dpi=100)
    FigureCanvasAgg(fig)
    fig.patch.set_facecolor("white")
    fig.patches.append(matplotlib.patches.Rectangle((0.0, 0.0), 0.02, 1.0, transform=fig.transFigure,
                                                   facecolor=color, figure=fig))
    fig.text(0.035, 0.5, text, va="center", ha="left", fontsize=height * 0.4, color="#212529")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def with_caption(frame: np.ndarray, text: str, color: str = "#868E96") -> np.ndarray:
    """``frame`` with :func:`caption_strip` below it (the video's "which path is steepest now")."""
    strip = caption_strip(text, color, frame.shape[1])
    return np.concatenate([frame, strip[:, :frame.shape[1]]], axis=0)


#: seconds ffmpeg may take to finish the file after the last frame, per frame written (and at least 60 s)
ENCODE_SECONDS_PER_FRAME = 0.5


def ffmpeg_exe() -> str | None:
    """The bundled ffmpeg binary of ``imageio-ffmpeg`` (or ``IMAGEIO_FFMPEG_EXE``), or None without one."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return None


class VideoWriter:
    """Append RGB frames, get an mp4 (or a gif). Use as a context manager.

    The mp4 is H.264 in yuv420p with the index at the front (``+faststart``), which
    every browser plays; frames of odd width or height are padded by one pixel (the
    chroma subsampling needs even sizes). All frames must have the first frame's size.
    A failing ffmpeg raises ``RuntimeError`` with what ffmpeg wrote to its stderr.
    """

    def __init__(self, path: str | Path, fps: float = 25.0):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = float(fps)
        if not (self.fps > 0 and np.isfinite(self.fps)):
            raise ValueError(f"VideoWriter: fps must be a positive number, got {fps!r}")
        self._exe = ffmpeg_exe() if self.path.suffix.lower() != ".gif" else None
        if self._exe is None:
            self.path = self.path.with_suffix(".gif")
        self._frames: list[np.ndarray] | None = [] if self._exe is None else None
        self._proc: subprocess.Popen | None = None
        self._log = None
        self._shape: tuple[int, ...] | None = None
        self.frames_written = 0

    def _start(self, height: int, width: int) -> None:
        cmd = [self._exe, "-y", "-nostdin", "-loglevel", "error",
               "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", f"{self.fps:.6g}", "-i", "-",
               "-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-crf", "15", "-movflags", "+faststart",
               str(self.path)]
        self._log = tempfile.TemporaryFile()
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._log,
                                      close_fds=True, start_new_session=True)

    def _ffmpeg_said(self) -> str:
        self._log.seek(0)
        return self._log.read().decode(errors="replace").strip()[-2000:] or "(nothing on stderr)"

    def append(self, frame: np.ndarray) -> None:
        f = np.asarray(frame, dtype=np.uint8)
        if f.ndim != 3 or f.shape[2] != 3:
            raise ValueError(f"VideoWriter: a frame must be an RGB image (height, width, 3), got shape {f.shape}")
        if self._shape is None:
            self._shape = f.shape
        elif f.shape != self._shape:
            raise ValueError(f"VideoWriter: frame {self.frames_written} has shape {f.shape}, the first had "
                             f"{self._shape}; all frames of a video must have the same size")
        self.frames_written += 1
        if self._frames is not None:
            self._frames.append(f)
            return
        h, w = f.shape[:2]
        if h % 2 or w % 2:
            f = np.pad(f, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
        if self._proc is None:
            self._start(*f.shape[:2])
        try:
            self._proc.stdin.write(np.ascontiguousarray(f).tobytes())
        except (BrokenPipeError, OSError) as e:
            self._proc.wait(timeout=10)
            raise RuntimeError(f"ffmpeg stopped while writing {self.path} (exit {self._proc.returncode}): "
                               f"{self._ffmpeg_said()}") from e

    def close(self) -> Path:
        """Finish the file; returns its path (``.gif`` if no mp4 writer was available)."""
        if self._proc is not None:
            proc, self._proc = self._proc, None
            try:
                proc.stdin.close()
            except OSError:
                pass
            limit = max(60.0, ENCODE_SECONDS_PER_FRAME * self.frames_written)
            try:
                code = proc.wait(timeout=limit)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
                raise RuntimeError(f"ffmpeg did not finish {self.path} within {limit:.0f} s after "
                                   f"{self.frames_written} frames; stopped it") from None
            finally:
                said = self._ffmpeg_said()
                self._log.close()
            if code != 0:
                raise RuntimeError(f"ffmpeg failed on {self.path} (exit {code}): {said}")
        elif self._frames is not None and self._frames:
            import imageio.v2 as iio

            iio.mimsave(str(self.path), self._frames, duration=1.0 / self.fps, loop=0)
            self._frames = []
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
