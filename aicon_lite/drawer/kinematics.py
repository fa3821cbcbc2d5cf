"""Pure kinematics helpers: rotations and damped-least-squares differential IK.

The paper's action ``a_ee`` (§V-A) is an end-effector twist; a real Panda
turns it into joint motion with a Cartesian controller.  Here that is a
damped-least-squares (DLS) step [Wampler 1986; Nakamura & Hanafusa 1986]:

    qdot = J^T (J J^T + lambda^2 I)^-1 v  +  (I - J^+ J) k_null (q_rest - q)

with lambda = 0.01 (small: along each singular direction the step is the pseudo-inverse's
scaled by sigma^2 / (sigma^2 + lambda^2), so it departs from it only where a singular
value sigma comes near lambda), raised near singularities
(singularity-robust damping, see :func:`dls_velocity`), a null-space pull towards the start
posture, a joint-speed cap, and clamping so that the integrated target never
leaves the joint limits (minus a margin).
"""
from __future__ import annotations

import math

import numpy as np


def quat_to_mat(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def mat_to_quat(R) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix."""
    R = np.asarray(R, float)
    t = np.trace(R)
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k]) * 2
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def rot_exp(w) -> np.ndarray:
    """Rotation matrix of the rotation vector ``w`` (Rodrigues)."""
    w = np.asarray(w, float)
    th = float(np.linalg.norm(w))
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if th < 1e-9:
        return np.eye(3) + K
    return np.eye(3) + math.sin(th) / th * K + (1 - math.cos(th)) / th ** 2 * K @ K


def rot_log(R) -> np.ndarray:
    """Rotation vector of ``R`` (inverse of :func:`rot_exp`)."""
    R = np.asarray(R, float)
    c = float(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))
    th = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-6:
        return 0.5 * v
    if th > math.pi - 1e-4:      # near pi: axis from the symmetric part
        A = (R + np.eye(3)) / 2
        ax = A[:, int(np.argmax(np.diag(A)))]
        ax = ax / np.linalg.norm(ax)
        if ax @ v < 0:
            ax = -ax
        return th * ax
    return th / (2 * math.sin(th)) * v


def pose_error(p_target, R_target, p, R) -> np.ndarray:
    """6-D error (position, rotation vector) from (p, R) to the target, world frame."""
    return np.concatenate([np.asarray(p_target) - p, rot_log(np.asarray(R_target) @ np.asarray(R).T)])


def dls_velocity(J: np.ndarray, v: np.ndarray, damping: float = 0.01,
                 q=None, q_rest=None, k_null: float = 0.0,
                 sigma_eps: float = 0.0, damping_max: float = 0.0) -> np.ndarray:
    """Joint velocities realising twist ``v`` (6,) with Jacobian ``J`` (6, n).

    ``sigma_eps > 0``: singularity-robust damping [Nakamura & Hanafusa 1986; Chiaverini
    1997]. When the smallest singular value ``s`` of ``J`` drops below ``sigma_eps``,
    ``lambda^2 = damping^2 + damping_max^2 (1 - (s / sigma_eps)^2)``. A fixed small
    lambda amplifies the near-singular direction up to ``1 / (2 lambda)``: at the
    Panda's shoulder singularity (joint 2 near 0, joints 1 and 3 aligned) a yawing
    reach then spins joints 1 and 3 in opposite directions into their limits.
    """
    lam2 = damping ** 2
    if sigma_eps > 0:
        s_min = float(np.linalg.svd(J, compute_uv=False)[-1])
        if s_min < sigma_eps:
            lam2 += damping_max ** 2 * (1.0 - (s_min / sigma_eps) ** 2)
    JJt = J @ J.T + lam2 * np.eye(J.shape[0])
    Jpinv = J.T @ np.linalg.solve(JJt, np.eye(J.shape[0]))
    qdot = Jpinv @ v
    if k_null > 0 and q is not None and q_rest is not None:
        N = np.eye(J.shape[1]) - Jpinv @ J
        qdot = qdot + N @ (k_null * (np.asarray(q_rest) - np.asarray(q)))
    return qdot


def limit_step(q, qdot, dt, lo, hi, margin: float = 0.03, qdot_max: float = 2.0,
               damper: float = 10.0, q_actual=None) -> np.ndarray:
    """Next joint target: speed-capped step that slows down near, and never crosses, the limits.

    Velocity damper: towards a limit a joint may move at most ``damper`` x its
    remaining distance per second, so it decelerates smoothly instead of
    slamming into the clamp (which made the servos overshoot).  The distance is
    taken from whichever of target ``q`` and ``q_actual`` is closer to the limit,
    so a lagging joint is not sent into its stop at full speed.
    """
    q = np.asarray(q, float)
    qdot = np.asarray(qdot, float)
    peak = float(np.max(np.abs(qdot)))
    if peak > qdot_max:
        qdot = qdot * (qdot_max / peak)
    lo_m, hi_m = np.asarray(lo) + margin, np.asarray(hi) - margin
    qa = q if q_actual is None else np.asarray(q_actual, float)
    qdot = np.clip(qdot, np.minimum(0.0, damper * (lo_m - np.minimum(q, qa))),
                   np.maximum(0.0, damper * (hi_m - np.maximum(q, qa))))
    return np.clip(q + qdot * dt, lo_m, hi_m)


def clip_twist(a_ee, v_max: float, w_max: float) -> np.ndarray:
    """Scale the linear and angular parts of a twist down to their caps."""
    a = np.asarray(a_ee, float).reshape(6).copy()
    for sl, cap in ((slice(0, 3), v_max), (slice(3, 6), w_max)):
        n = float(np.linalg.norm(a[sl]))
        if n > cap:
            a[sl] *= cap / n
    return a
