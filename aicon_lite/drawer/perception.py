"""Camera model and handle detector (paper §V-A: handle bearings from the in-hand camera).

An estimator of the handle needs, from each image, a *bearing*: the unit ray in
the camera frame towards the handle, plus whether the handle was seen at all.
A single camera gives no depth; depth comes from moving (triangulation).

Detection follows the authors' real-robot approach: threshold the saturated
orange of the handle, take the mask's centroid, back-project it through the
pinhole intrinsics.  When fewer than ``min_area`` pixels match, the result says
``detected=False`` and carries *no* pixel or ray (``None``), so nothing stale or
invented can be used by mistake.

Two modes (the scenario's ``perception`` field):

* ``"bearing"`` -- what the paper's robot gets from a 2-D detection: the centroid's
  bearing and whether the mask touches the image border (``truncated``), nothing more;
* ``"segment"`` (the default) -- also the bar's visible end when the bar is cut by one
  side of the image (close range): the bearing of its extreme pixel and on which side it
  lies (:class:`Detection`'s ``end_ray`` / ``end_side``). From close up a bar cut by the
  image side says more than its biased centroid: its visible end is a point of the
  known object.

Camera frame convention (OpenCV): x right, y down, z forward along the optical
axis; pixel (u, v) = (column, row) with (0, 0) the top-left corner of the
top-left pixel, so pixel centres sit at half-integers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: MuJoCo cameras look along their -z with y up; OpenCV looks along +z with y down.
MJ_TO_CV = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics and the fixed EE(TCP)->camera transform.

    A robot knows these from calibration; the camera pose in the world follows
    from the EE pose by :meth:`pose_from_ee`.
    """

    width: int
    height: int
    fovy_deg: float
    ee_to_cam_pos: tuple[float, float, float]       #: camera origin in the EE frame
    ee_to_cam_rot: tuple[tuple[float, ...], ...]    #: columns = camera (OpenCV) axes in EE frame

    @property
    def fy(self) -> float:
        return 0.5 * self.height / math.tan(math.radians(self.fovy_deg) / 2)

    @property
    def fx(self) -> float:
        return self.fy      # square pixels

    @property
    def cx(self) -> float:
        return 0.5 * self.width

    @property
    def cy(self) -> float:
        return 0.5 * self.height

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    @property
    def half_fov(self) -> tuple[float, float]:
        """Half field of view (horizontal, vertical) in rad."""
        return (math.atan(self.cx / self.fx), math.atan(self.cy / self.fy))

    def pose_from_ee(self, ee_pos, ee_rot) -> tuple[np.ndarray, np.ndarray]:
        """World camera pose (position, rotation with OpenCV axes as columns)."""
        R = np.asarray(ee_rot, float)
        return (np.asarray(ee_pos, float) + R @ np.asarray(self.ee_to_cam_pos),
                R @ np.asarray(self.ee_to_cam_rot))

    def pixel_to_ray(self, u: float, v: float) -> np.ndarray:
        """Unit bearing in the camera frame through pixel coordinates (u, v)."""
        r = np.array([(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0])
        return r / np.linalg.norm(r)

    def project(self, p_cam) -> np.ndarray | None:
        """Pixel (u, v) of a camera-frame point, or None if it is behind the camera."""
        p = np.asarray(p_cam, float)
        if p[2] <= 1e-6:
            return None
        return np.array([self.fx * p[0] / p[2] + self.cx, self.fy * p[1] / p[2] + self.cy])

    def world_to_cam(self, p_world, cam_pos, cam_rot) -> np.ndarray:
        return np.asarray(cam_rot).T @ (np.asarray(p_world, float) - np.asarray(cam_pos))

    def in_image(self, uv, margin: float = 0.0) -> bool:
        return uv is not None and (margin <= uv[0] <= self.width - margin
                                   and margin <= uv[1] <= self.height - margin)


@dataclass(frozen=True)
class Detection:
    """Result of :func:`detect_handle` on one image.

    ``pixel`` and ``ray`` are ``None`` exactly when ``detected`` is False.
    ``truncated`` says the blob touches the image border, so its centroid is
    biased towards the image centre (the estimator may down-weight it).
    ``end_ray`` / ``end_side``: when the blob is cut by exactly one side border (left
    or right, not top or bottom), the bar's other end is still in view: the bearing of
    its extreme pixel, and on which side of the blob it lies (+1: larger ``u``, -1:
    smaller ``u``; 0 and ``None``: no visible end). A bar seen from close range in the
    in-hand camera is cut at one side long before the grasp; its visible end is an
    unbiased point of the known object.
    """

    detected: bool
    pixel: tuple[float, float] | None
    ray: tuple[float, float, float] | None
    area: int
    truncated: bool = False
    end_ray: tuple[float, float, float] | None = None
    end_side: int = 0


NOT_DETECTED = Detection(False, None, None, 0, False)


def handle_mask(image: np.ndarray) -> np.ndarray:
    """Boolean mask of saturated-orange pixels (the handle's colour, hue ~25 deg).

    Integer arithmetic only: red clearly dominant, green between a fifth and
    four fifths of red, blue low.  Grey, blue and brown-grey surfaces fail it.
    """
    img = np.asarray(image)
    r = img[..., 0].astype(np.int16)
    g = img[..., 1].astype(np.int16)
    b = img[..., 2].astype(np.int16)
    return (r >= 90) & (r - b >= 70) & (5 * g >= r) & (5 * g <= 4 * r) & (b * 3 <= r)


def detect_handle(image: np.ndarray, camera: CameraModel, *, min_area: int = 3,
                  pixel_noise_std: float = 0.0, rng: np.random.Generator | None = None,
                  mode: str = "segment") -> Detection:
    """Segment the handle, return centroid pixel, unit bearing ray, area (and, in mode
    ``"segment"``, the visible end of a bar cut by one side of the image; in mode
    ``"bearing"`` never an end).

    ``pixel_noise_std`` (px) adds Gaussian noise to the centroid and the visible end (the
    scenario's ``noise.pixel_std``); it needs ``rng`` for reproducibility.
    """
    if mode not in ("segment", "bearing"):
        raise ValueError(f"mode: must be 'segment' or 'bearing' (got {mode!r})")
    mask = handle_mask(image)
    area = int(mask.sum())
    if area < min_area:
        return Detection(False, None, None, area, False)
    rows, cols = np.nonzero(mask)
    if pixel_noise_std > 0 and rng is None:
        raise ValueError("pixel_noise_std > 0 needs an rng")

    def noisy(u, v):
        if pixel_noise_std <= 0:
            return u, v
        return tuple(float(x) for x in np.array([u, v]) + rng.normal(0.0, pixel_noise_std, 2))

    u, v = noisy(float(cols.mean()) + 0.5, float(rows.mean()) + 0.5)
    top, bottom = rows.min() == 0, rows.max() == mask.shape[0] - 1
    left, right = cols.min() == 0, cols.max() == mask.shape[1] - 1
    truncated = bool(top or bottom or left or right)
    ray = camera.pixel_to_ray(u, v)
    end_ray, side = None, 0
    if mode == "segment" and left != right and not (top or bottom):
        # the silhouette's extreme lies in the outermost pixel column (a pixel is orange when
        # its centre is covered): expected at that column's outer edge; its row: the mean row there
        side = 1 if left else -1
        c = cols.max() if left else cols.min()
        ue, ve = noisy(float(c) + (1.0 if left else 0.0), float(rows[cols == c].mean()) + 0.5)
        end_ray = tuple(float(x) for x in camera.pixel_to_ray(ue, ve))
    return Detection(True, (u, v), tuple(float(x) for x in ray), area, truncated, end_ray, side)


def angle_between(a, b) -> float:
    """Angle (rad) between two vectors."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    c = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(math.acos(max(-1.0, min(1.0, c))))
