"""Geometry of the drawer network in JAX: poses, the drawer axis, and what the in-hand camera sees.

All functions are pure and differentiable (they are parts of the network's components and
connections, eqs. 1-2). Frames: world (robot base, z up); camera frame OpenCV-style
(x right, y down, z along the optical axis); image points in *normalised* coordinates
``(x/z, y/z)``.

``calib`` (shape (24,)) is the robot's calibration, fixed per episode and passed as a
sensed input so that no scenario recompiles the network:
``R0`` (9: the EE orientation at reset, ``R = exp(r) R0``), the camera position (3) and
rotation (9) in the TCP frame, and the image's half extents ``tx = cx/fx``, ``ty = cy/fy``
and the focal length ``f`` (px) (3).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

Array = jax.Array
CALIB_SIZE = 24
UP = jnp.array([0.0, 0.0, 1.0])


def rot_exp(r: Array) -> Array:
    """Rotation matrix (3, 3) of the rotation vector ``r`` (3,): Rodrigues, smooth at 0."""
    th2 = r @ r + 1e-12
    th = jnp.sqrt(th2)
    K = jnp.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    a = jnp.where(th2 < 1e-8, 1.0 - th2 / 6.0, jnp.sin(th) / th)
    b = jnp.where(th2 < 1e-8, 0.5 - th2 / 24.0, (1.0 - jnp.cos(th)) / th2)
    return jnp.eye(3) + a * K + b * K @ K


def ee_pose(x_ee: Array, calib: Array) -> tuple[Array, Array]:
    """TCP position (3,) and rotation (3, 3) of ``x_ee = (p, r)`` (6,): ``R = exp(r) R0``."""
    return x_ee[:3], rot_exp(x_ee[3:]) @ calib[:9].reshape(3, 3)


def camera_pose(x_ee: Array, calib: Array) -> tuple[Array, Array]:
    """Camera position (3,) and rotation (3, 3; OpenCV axes as columns) in the world."""
    p, R = ee_pose(x_ee, calib)
    return p + R @ calib[9:12], R @ calib[12:21].reshape(3, 3)


def image_bounds(calib: Array) -> tuple[Array, Array, Array]:
    """Half extents of the image in normalised coordinates (``tx``, ``ty``) and the focal length (px)."""
    return calib[21], calib[22], calib[23]


def axis_of(phi: Array, theta: Array) -> Array:
    """Unit drawer axis (3,) from azimuth ``phi`` and elevation ``theta`` (the joint's spherical coordinates)."""
    return jnp.stack([jnp.cos(theta) * jnp.cos(phi), jnp.cos(theta) * jnp.sin(phi), jnp.sin(theta)])


def bar_direction(axis: Array) -> Array:
    """Unit direction (3,) of the handle bar: horizontal, across the drawer axis (sign arbitrary)."""
    b = jnp.cross(UP, axis)
    return b / jnp.sqrt(b @ b + 1e-12)


def to_cam(x: Array, x_ee: Array, calib: Array) -> Array:
    """World point ``x`` (3,) in the camera frame (3,)."""
    pc, Rc = camera_pose(x_ee, calib)
    return Rc.T @ (x - pc)


def project(v: Array, z_min: float = 0.02) -> Array:
    """Normalised image coordinates (2,) of a camera-frame point, depth clamped to ``z_min``."""
    return v[:2] / jnp.maximum(v[2], z_min)


def _safe(d: Array, eps: float = 1e-9) -> Array:
    return jnp.where(jnp.abs(d) < eps, jnp.where(d < 0, -eps, eps), d)


def segment_view(x: Array, axis: Array, x_ee: Array, calib: Array, half: float, radius: float,
                 z_min: float = 0.02):
    """The bar (centre ``x``, half length ``half``, radius ``radius``, across ``axis``) as the in-hand camera sees it.

    The bar's end points are taken to the camera frame, the part behind ``z_min`` is cut
    off, both ends are projected, and the image segment is clipped at the image's left and
    right borders (the Liang-Barsky parameters ``s0 <= s <= s1`` of ``p(s) = a + s (b - a)``).
    The detector's mask centroid is the centroid of the visible part weighted by the bar's
    image width, which goes as the inverse depth; along a projected line the inverse depth
    is affine in ``s`` (a property of the perspective projection), so the centroid has a
    closed form. Across the bar (image ``v``; the bar lies about horizontally in the image)
    the mask is a band of the bar's apparent radius ``r / z``, clipped at the top and bottom
    borders: its centroid is the middle of the visible band. A bar wholly in view gives
    (nearly) its centre's bearing; a bar cut by a border gives the centre of its visible
    part, which still moves with the bar.

    Returns ``(centroid (2,), visible share in [0, 1], end a (2,), end b (2,))`` in
    normalised coordinates.
    """
    bar = bar_direction(axis)
    A, B = to_cam(x - half * bar, x_ee, calib), to_cam(x + half * bar, x_ee, calib)
    # the part in front of the camera (z >= z_min)
    dz = _safe(B[2] - A[2])
    t_in = (z_min - A[2]) / dz
    lo3 = jnp.where(A[2] < z_min, jnp.where(dz > 0, t_in, 1.0), 0.0)
    hi3 = jnp.where(B[2] < z_min, jnp.where(dz < 0, t_in, 0.0), 1.0)
    A2, B2 = A + jnp.clip(lo3, 0.0, 1.0) * (B - A), A + jnp.clip(hi3, 0.0, 1.0) * (B - A)
    a, b = project(A2, z_min), project(B2, z_min)
    wa, wb = 1.0 / jnp.maximum(A2[2], z_min), 1.0 / jnp.maximum(B2[2], z_min)
    tx, ty, _ = image_bounds(calib)
    d = b - a
    du = _safe(d[0])
    t1, t2 = (tx - a[0]) / du, (-tx - a[0]) / du
    lo, hi = jnp.maximum(0.0, jnp.minimum(t1, t2)), jnp.minimum(1.0, jnp.maximum(t1, t2))
    share_u = jnp.clip(hi - lo, 0.0, 1.0) * (hi3 > lo3)
    s0, s1 = lo, jnp.maximum(hi, lo + 1e-6)
    al, be = wa, wb - wa
    num = al * (s1 ** 2 - s0 ** 2) / 2.0 + be * (s1 ** 3 - s0 ** 3) / 3.0
    den = (s1 - s0) * (al + be * (s0 + s1) / 2.0)
    sc = num / jnp.maximum(den, 1e-9)
    c = a + sc * d
    w = radius * (al + be * sc)                   # apparent radius at the centroid
    v_lo, v_hi = jnp.maximum(c[1] - w, -ty), jnp.minimum(c[1] + w, ty)
    share_v = jnp.clip((v_hi - v_lo) / (2.0 * w), 0.0, 1.0)
    return jnp.stack([c[0], 0.5 * (v_lo + v_hi)]), share_u * share_v, a, b


def centre_angles(x: Array, x_ee: Array, calib: Array) -> tuple[Array, Array, Array]:
    """Angles (rad) of the camera ray to ``x`` from the optical axis (horizontal, vertical), and the depth (m)."""
    v = to_cam(x, x_ee, calib)
    z = jnp.maximum(v[2], 1e-3)
    return jnp.arctan2(v[0], z), jnp.arctan2(v[1], z), v[2]


def grasp_frame(axis: Array) -> tuple[Array, Array]:
    """(bar direction, 'up' across the bar) for a grasp along ``-axis`` with the fingers above and below the bar."""
    bar = bar_direction(axis)
    return bar, jnp.cross(bar, axis)
