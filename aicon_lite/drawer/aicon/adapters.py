"""Between the world and the network: the sensed inputs of one :class:`Observation`, and the start state.

Only the :class:`~aicon_lite.drawer.observation.Observation` is read (proprioception, the
hand, the wrist force, the camera's detection) plus the robot's calibration; ground truth
(``Info``) never enters. Host-side numpy, a few dozen operations per tick.
"""
from __future__ import annotations

import math

import numpy as np

from ..kinematics import rot_log
from .geometry import CALIB_SIZE
from .params import DEFAULT, DrawerParams

HAND_BAR = (0.014, 0.025)   #: m, finger opening that says "closed on the bar" (diameter 22 mm; pinched near the
                            #: fingertips ~14 mm; wider: the bar is caught off the pads)
STOP_MARGIN = (0.010, 0.002)  #: m: fingers held this far wider than commanded grip firmly (the servo's force
                              #: grows with the margin: ~40 N at 10 mm), and the softness of that switch
CONTACT_N = (30.0, 3.0)     #: N: wrist force change (vs. at rest) that says "blocked", and its softness


def _sig(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, x))))


def calib_vector(R0: np.ndarray, camera) -> np.ndarray:
    """``calib`` (24,): start orientation, camera extrinsics in the TCP frame, image bounds (``tx``, ``ty``, ``f``)."""
    tx, ty = camera.cx / camera.fx, camera.cy / camera.fy
    v = np.concatenate([np.asarray(R0, float).ravel(), np.asarray(camera.ee_to_cam_pos, float),
                        np.asarray(camera.ee_to_cam_rot, float).ravel(), [tx, ty, camera.fx]])
    assert v.shape == (CALIB_SIZE,)
    return v.astype(np.float32)


def grasp_evidence(obs, par: DrawerParams = DEFAULT) -> float:
    """Hand evidence of a firm grasp: the fingers are held open by something of the bar's width.

    The measured opening is well above the commanded one (the fingers were stopped; a hand
    closed on nothing reads about 0) by enough for a firm grip (the gripper is a position
    servo: its squeeze grows with that margin; a light squeeze lets a stiff drawer slide
    the bar out along the pads), and about the bar's diameter.
    """
    o = obs.gripper_opening
    m, soft = STOP_MARGIN
    stopped = _sig((o - obs.hand_command * par.max_opening - m) / soft)
    lo, hi = HAND_BAR
    return float(stopped * _sig((o - lo) / 0.001) * _sig((hi - o) / 0.001))


def contact_evidence(obs, f_rest) -> float:
    """Contact evidence of the wrist F/T: the world-frame force departs from the one at rest (the
    hand's weight, read at reset) by well over what pulling the drawer needs."""
    if f_rest is None:
        return 0.0
    df = float(np.linalg.norm(obs.ft_world()[:3] - np.asarray(f_rest, float)))
    return _sig((df - CONTACT_N[0]) / CONTACT_N[1])


def _image_coords(ray) -> np.ndarray:
    r = np.asarray(ray, float)
    return r[:2] / max(r[2], 1e-3)


def sensed_from_obs(obs, R0: np.ndarray, calib: np.ndarray, target: float, f_rest=None) -> dict:
    """The network's sensed inputs (float32 numpy) from one observation."""
    r = rot_log(np.asarray(obs.ee_rot) @ np.asarray(R0).T)
    det = obs.detection
    z_cam, w, z_end, side = np.zeros(2), 0.0, np.zeros(2), 0.0
    if det is not None and det.detected:
        z_cam, w = _image_coords(det.ray), 1.0
        if det.end_ray is not None:
            z_end, side = _image_coords(det.end_ray), float(det.end_side)
    f32 = np.float32
    return {"z_ee": np.concatenate([obs.ee_pos, r]).astype(f32), "z_hand": np.array([obs.hand_command], f32),
            "z_open": f32(obs.gripper_opening),
            "z_grip": f32(grasp_evidence(obs)), "z_block": f32(contact_evidence(obs, f_rest)),
            "z_cam": z_cam.astype(f32), "w_det": f32(w), "z_end": z_end.astype(f32), "end_side": f32(side),
            "calib": calib, "target": f32(target)}


def spherical(axis) -> tuple[float, float]:
    """(azimuth, elevation) of a direction."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return math.atan2(a[1], a[0]), math.asin(float(np.clip(a[2], -1, 1)))


def initial_state(obs, handle_mean, handle_cov, axis_phi_theta, axis_cov, q0: float = 0.0,
                  q_std: float = 0.001) -> dict:
    """Network state at reset from the robot's own pose and the scenario's *prior* (not the truth).

    The drawer starts at the opening ``q0`` it is said to have (0: closed) with std ``q_std``:
    a handle found elsewhere before the first grasp is then explained by the closed position
    ``p = handle - q0 axis``, not by ``q``.
    """
    f32 = np.float32
    phi, th = axis_phi_theta
    Sk = np.zeros((6, 6))
    Sk[:2, :2] = np.asarray(axis_cov, float)
    Sk[2, 2] = q_std ** 2
    Sk[3:, 3:] = np.asarray(handle_cov, float)
    ax = np.array([math.cos(th) * math.cos(phi), math.cos(th) * math.sin(phi), math.sin(th)])
    p = np.asarray(handle_mean, float) - q0 * ax
    return {"x_ee": np.concatenate([obs.ee_pos, np.zeros(3)]).astype(f32),
            "x_hand": np.array([obs.hand_command], f32),
            "x_drawer": np.asarray(handle_mean, f32), "Sigma_drawer": np.asarray(handle_cov, f32),
            "x_kin": np.array([phi, th, q0, *p], f32), "Sigma_kin": Sk.astype(f32),
            "w_grasp": f32(0.0)}
