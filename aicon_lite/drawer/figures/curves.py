"""The drawer network's two likelihoods as curves, and what the in-hand camera gives (paper §V-A/B).

* :func:`p_visible_curve`: the network's own ``p_visible``
  (:func:`aicon_lite.drawer.aicon.components.p_visible`) for a handle at a given depth and
  angle from the optical axis, and its gradient, which pulls the camera back towards a
  handle that is leaving (or has left) the view;
* :func:`p_grasped_curve`: the expected grasp quality a decision predicts
  (:func:`aicon_lite.drawer.aicon.components.p_grasped` in its decision phase) with the EE
  moved away from the grasp pose, for a handle belief ``N(handle, sigma^2 I)``;
* :func:`draw_camera_view`: an in-hand image with the detector's centroid, and the ray it
  back-projects to: a bearing, no depth.

Ground truth (the handle's true place) enters only to place a curve or to draw it for
comparison.
"""
from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

from ..aicon import adapters as A
from ..aicon import components as C
from ..aicon import geometry as G
from ..aicon.params import DEFAULT, DrawerParams
from ..perception import CameraModel
from ..scenario import Scenario

_SC = Scenario()
#: the scenarios' in-hand camera (image size and field of view; extrinsics are the robot's, see ``GraspSetup``)
CAMERA = CameraModel(_SC.camera_width, _SC.camera_height, _SC.camera_fovy_deg, (0.0, 0.0, 0.0),
                     tuple(map(tuple, np.eye(3))))


# ------------------------------------------------------------------ p_visible
def camera_calib(camera: CameraModel = CAMERA) -> np.ndarray:
    """``calib`` with the EE at the camera (OpenCV axes, start orientation the identity): world = camera frame."""
    cam = dataclasses.replace(camera, ee_to_cam_pos=(0.0, 0.0, 0.0), ee_to_cam_rot=tuple(map(tuple, np.eye(3))))
    return A.calib_vector(np.eye(3), cam)


def p_visible_curve(angles, depth: float = 0.4, axis: str = "x", par: DrawerParams = DEFAULT,
                    camera: CameraModel = CAMERA, grad: bool = False):
    """The network's ``p_visible`` for a handle at ``depth`` (m) and ``angles`` (rad) from the optical axis.

    ``axis="x"``: horizontally (image u), ``"y"``: vertically. ``grad``: also
    ``d p_visible / d angle``. Returns ``p`` (N,) or ``(p, dp)``.
    """
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    if not depth > 0:
        raise ValueError(f"depth must be > 0 m, got {depth}")
    calib = jnp.asarray(camera_calib(camera))
    x_ee = jnp.zeros(6)

    def pv(a):
        s, c = jnp.sin(a), jnp.cos(a)
        x = depth * (jnp.stack([s, 0.0, c]) if axis == "x" else jnp.stack([0.0, s, c]))
        return C.p_visible(x, x_ee, calib, par)

    a = jnp.asarray(np.atleast_1d(np.asarray(angles, np.float32)))
    p = np.asarray(jax.vmap(pv)(a))
    if grad:
        return p, np.asarray(jax.vmap(jax.grad(pv))(a))
    return p


def visible_window(par: DrawerParams = DEFAULT, camera: CameraModel = CAMERA) -> tuple[float, float]:
    """Half widths (rad, horizontal and vertical) of ``p_visible``'s window: ``vis_margin`` of the half field of view."""
    hx, hy = camera.half_fov
    return par.vis_margin * hx, par.vis_margin * hy


# ------------------------------------------------------------------ p_grasped
class GraspSetup(NamedTuple):
    """A grasp pose of one world: EE start rotation, the robot's calibration, handle and axis (truth, for figures)."""

    R0: np.ndarray       #: (3, 3) EE orientation at reset: the orientation of the curves
    calib: np.ndarray    #: (24,) the network's calibration input
    handle: np.ndarray   #: (3,) handle centre (m)
    phi: float           #: drawer axis azimuth (rad)
    theta: float         #: drawer axis elevation (rad)

    @property
    def axis(self) -> np.ndarray:
        return np.asarray(G.axis_of(jnp.float32(self.phi), jnp.float32(self.theta)), float)

    @property
    def directions(self) -> dict[str, np.ndarray]:
        """Unit offsets from the grasp pose: along the drawer axis, along the bar, across it (vertical)."""
        bar, up = (np.asarray(v, float) for v in G.grasp_frame(jnp.asarray(self.axis, jnp.float32)))
        return {"along the axis": self.axis, "along the bar": bar, "vertical": up}

    def grasp_pose(self, par: DrawerParams = DEFAULT) -> np.ndarray:
        """The TCP position of the best grasp: ``grasp_offset`` past the bar centre along ``-axis``."""
        return self.handle - par.grasp_offset * self.axis


def grasp_setup(obs, info) -> GraspSetup:
    """The :class:`GraspSetup` of a world's reset (``obs``, ``info`` from :meth:`DrawerEnv.reset`)."""
    R0 = np.asarray(obs.ee_rot, float)
    phi, th = A.spherical(info.drawer_axis)
    return GraspSetup(R0, A.calib_vector(R0, obs.camera), np.asarray(info.handle_pos, float), phi, th)


def p_grasped_curve(setup: GraspSetup, offsets, direction: str = "vertical", sigma: float = 0.0, hand=1.0,
                    opening: float | None = None, par: DrawerParams = DEFAULT) -> np.ndarray:
    """The ``p_grasped`` a decision predicts with the EE at the grasp pose + ``offsets`` (m) along ``direction``.

    The EE keeps the start orientation; the handle belief is ``N(handle, sigma^2 I)``; the
    candidate hand state is ``hand`` (0 closed .. 1 open); ``opening`` (m, default: open)
    is the measured finger opening, which says whether the fingers can still close around
    the bar. ``offsets`` and ``hand`` broadcast against each other.
    """
    if direction not in setup.directions:
        raise ValueError(f"direction must be one of {sorted(setup.directions)}, got {direction!r}")
    if sigma < 0:
        raise ValueError(f"sigma must be >= 0 m, got {sigma}")
    d = jnp.asarray(setup.directions[direction], jnp.float32)
    grasp = jnp.asarray(setup.grasp_pose(par), jnp.float32)
    S = jnp.asarray(sigma ** 2 * np.eye(3), jnp.float32)
    x_kin = jnp.asarray([setup.phi, setup.theta, 0.0, *setup.handle], jnp.float32)
    calib, xd = jnp.asarray(setup.calib), jnp.asarray(setup.handle, jnp.float32)
    z_open = jnp.float32(par.max_opening if opening is None else opening)

    def pg(o, h):
        x_ee = jnp.concatenate([grasp + o * d, jnp.zeros(3)])
        return C.p_grasped(x_ee, h, xd, S, x_kin, jnp.float32(0.0), z_open, calib, False, par)

    o, h = np.broadcast_arrays(np.asarray(offsets, np.float32), np.asarray(hand, np.float32))
    out = jax.vmap(pg)(jnp.asarray(o.ravel()), jnp.asarray(h.ravel()))
    return np.asarray(out).reshape(o.shape)


# ------------------------------------------------------------------ the camera
def draw_camera_view(obs, info=None, prior=None, axes=None, reach: float = 1.0):
    """Left: the in-hand image with the detector's centroid (and the true projection, if ``info``).

    Right: top view (world x, y) of the camera, the back-projected ray, the prior mean with
    its 2-sigma ellipse (``prior = (mean, cov)``) and the true handle. Returns the figure.
    """
    if obs.image is None:
        raise ValueError("draw_camera_view needs an observation with an image (rendering is off)")
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [1, 1.3]})
    fig = axes[0].figure
    ax = axes[0]
    ax.imshow(obs.image, extent=(0, obs.image.shape[1], obs.image.shape[0], 0))
    det = obs.detection
    if det is not None and det.detected:
        ax.plot(*det.pixel, "c+", ms=14, mew=2, label=f"detector centroid ({det.pixel[0]:.1f}, {det.pixel[1]:.1f})")
    if info is not None and info.handle_pixel is not None:
        ax.plot(*info.handle_pixel, "wx", ms=8, label="true projection (truth)")
    ax.set_title(f"in-hand camera {obs.image.shape[1]}x{obs.image.shape[0]}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.08), frameon=False)
    ax = axes[1]
    pc, Rc = obs.camera_pose()
    ax.plot(pc[0], pc[1], "ks", label="camera")
    ax.arrow(pc[0], pc[1], 0.08 * Rc[0, 2], 0.08 * Rc[1, 2], width=0.003, color="k")
    if det is not None and det.detected:
        r = Rc @ np.asarray(det.ray, float)
        ax.plot([pc[0], pc[0] + reach * r[0]], [pc[1], pc[1] + reach * r[1]], "c-", lw=2,
                label="bearing ray (depth unknown)")
    if prior is not None:
        m, S = np.asarray(prior[0], float), np.asarray(prior[1], float)
        w, V = np.linalg.eigh(S[:2, :2])
        t = np.linspace(0, 2 * np.pi, 100)
        e = m[:2, None] + V @ (2 * np.sqrt(np.maximum(w, 0))[:, None] * np.stack([np.cos(t), np.sin(t)]))
        ax.plot(*e, color="#AE3EC9", lw=1.5, label="prior 2σ (x, y)")
        ax.plot(m[0], m[1], "*", color="#AE3EC9", ms=12, label="prior mean")
    if info is not None:
        ax.plot(info.handle_pos[0], info.handle_pos[1], "rx", ms=10, mew=2, label="true handle (truth)")
    ax.set_xlabel("world x (m)")
    ax.set_ylabel("world y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("top view: one bearing = one ray", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    fig.tight_layout()
    return fig
