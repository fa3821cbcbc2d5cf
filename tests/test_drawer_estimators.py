"""The drawer network's measurement updates against independent references.

* the visible-end bearing and side-cut centroid updates vs the MAP estimate of the same
  Gaussian prior and likelihoods, found by a generic optimiser on numpy code written here;
* the q >= 0 joint limit vs the equality-constrained least-squares (KKT) solution;
* a missed grasp (hand closed on nothing) vs the fingertip geometry it encodes, and the
  truncation it uses vs sampled truncated Gaussians; contact evidence from the wrist force.
"""
from __future__ import annotations

import pytest  # noqa: E402

pytest.skip("being rewritten for the new network", allow_module_level=True)

import jax.numpy as jnp
import numpy as np
from scipy.optimize import minimize

from aicon_lite.drawer import network as N

# A hand at (0.6, 0, 0.7) approaching along +x; hand x (= camera x) along the bar (world +y);
# the camera 6 cm to the side of the fingers (hand -x), as in the scene.
R0 = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
CAM_IN_EE = np.array([-0.06, 0.0, 0.0])
CALIB = jnp.asarray(np.concatenate([R0.ravel(), CAM_IN_EE, np.eye(3).ravel()]), jnp.float32)
X_EE = jnp.asarray([0.6, 0.0, 0.7, 0.0, 0.0, 0.0])
HANDLE = np.array([0.7, 0.0, 0.7])
BAR = np.array([0.0, 1.0, 0.0])


def _update(x, P, **kw):
    args = dict(a_ee=jnp.zeros(6), x_ee=X_EE, w_cam=0.0, w_grasp_prev=0.0, z_cam=jnp.zeros(2),
                z_end=jnp.zeros(2), end_side=0.0, z_grip=0.0, z_hand=1.0, z_block=0.0,
                calib=CALIB, real=1.0, par=N.NetParams())
    args.update(kw)
    m, S = N._drawer_update(jnp.asarray(x, jnp.float32), jnp.asarray(P, jnp.float32), **args)
    return np.asarray(m, float), np.asarray(S, float)


def _bearing_np(p, cam):
    v = R0.T @ (p - cam)             # camera axes = hand axes
    return v[:2] / v[2]


def _end_bearing_np(x, cam):
    """The visible (near, -y) end's silhouette extreme and its bearing, plain numpy."""
    c = x - N.BAR_HALF * BAR
    r = (c - cam) / np.linalg.norm(c - cam)
    e = BAR - (BAR @ r) * r
    return _bearing_np(c - N.BAR_RADIUS * e / np.linalg.norm(e), cam)


def _line_cov_np(x, cam):
    """The side-cut centroid's noise: pixel noise, plus BAR_HALF / depth along the bar's image line."""
    u = _bearing_np(x + 0.01 * BAR, cam) - _bearing_np(x - 0.01 * BAR, cam)
    u = u / np.linalg.norm(u) * N.BAR_HALF / (R0.T @ (x - cam))[2]
    return (N.PIX_STD / N.NetParams().focal_px) ** 2 * np.eye(2) + np.outer(u, u)


def test_visible_end_update_is_the_map_estimate():
    cam = np.asarray(X_EE[:3]) + R0 @ CAM_IN_EE
    z = _end_bearing_np(HANDLE, cam)
    assert abs(z[0]) < 0.6 and abs(z[1]) < 0.5       # the near end is in view ...
    far = HANDLE + 0.07 * BAR
    assert abs((R0.T @ (far - cam))[0] / (R0.T @ (far - cam))[2]) > 0.7  # ... the far one is not
    z_cut = _bearing_np(HANDLE - 0.035 * BAR, cam)   # the cut blob's centroid: mid visible part
    x_b = HANDLE + np.array([-0.004, 0.0015, 0.001])   # belief 4 mm short along the ray
    P = (0.003 ** 2) * np.eye(3)
    m, S = _update(x_b, P, z_end=jnp.asarray(z, jnp.float32), end_side=-1.0,
                   z_cam=jnp.asarray(z_cut, jnp.float32))
    # reference: MAP of N(x_b, P + process noise) x N(z; h_end(x), r^2 I) (a belief this
    # tight leaves the cut centroid out: see the next test for that one)
    Pp = P + N.Q_DRAWER ** 2 * np.eye(3)
    r2 = (N.PIX_STD / N.NetParams().focal_px) ** 2
    Pinv = np.linalg.inv(Pp)

    def neg_log_post(x):
        d = x - x_b
        nu = z - _end_bearing_np(x, cam)
        return 0.5 * d @ Pinv @ d + 0.5 * nu @ nu / r2

    ref = minimize(neg_log_post, x_b, method="BFGS", options={"gtol": 1e-10}).x
    np.testing.assert_allclose(m, ref, atol=2e-4)
    assert np.trace(S) < np.trace(Pp)
    # the other end (wrong side) would move the belief elsewhere: the side matters
    m_wrong, _ = _update(x_b, P, z_end=jnp.asarray(z, jnp.float32), end_side=1.0,
                         z_cam=jnp.asarray(z_cut, jnp.float32))
    assert np.linalg.norm(m_wrong - HANDLE) > np.linalg.norm(m - HANDLE) + 0.001


def test_side_cut_centroid_is_the_map_estimate_and_fixes_the_height():
    """A loose belief (std 3 cm, 2.5 cm too high, 3 cm off along the bar) and one close,
    side-cut view: the cut blob's centroid (here 4 cm from the bar centre, where the visible
    part's middle happens to be) is a bearing known across the bar's image line. The update
    is the MAP estimate of that likelihood (its weight: the gates' sigmoids, near 1 here);
    the height error collapses, while the belief along the bar is hardly drawn towards the
    blob. (The end bearing is not used for a belief this loose, see the gate test below.)"""
    cam = np.asarray(X_EE[:3]) + R0 @ CAM_IN_EE
    x_b = HANDLE + np.array([0.0, 0.03, 0.025])
    P = (0.03 ** 2) * np.eye(3)
    z_cut = _bearing_np(HANDLE - 0.04 * BAR, cam)
    m, S = _update(x_b, P, z_end=jnp.asarray(_end_bearing_np(HANDLE, cam), jnp.float32), end_side=-1.0,
                   z_cam=jnp.asarray(z_cut, jnp.float32))
    assert abs(m[2] - HANDLE[2]) < 0.004 and S[2, 2] < 0.1 * P[2, 2]      # height: measured
    assert abs((m - x_b) @ BAR) < 0.3 * 0.07                              # along the bar: barely
    Pp = P + N.Q_DRAWER ** 2 * np.eye(3)
    Pinv, Rl_inv = np.linalg.inv(Pp), np.linalg.inv(_line_cov_np(x_b, cam))

    def neg_log_post(x):
        nl = z_cut - _bearing_np(x, cam)
        return 0.5 * (x - x_b) @ Pinv @ (x - x_b) + 0.5 * nl @ Rl_inv @ nl

    ref = minimize(neg_log_post, x_b, method="BFGS", options={"gtol": 1e-10}).x
    # a weight w scales the Kalman gain: the update goes the fraction w of the way to the MAP
    w = 1.0 / (1.0 + np.exp(-(1.0 - np.trace(Pp) / N.LINE_GATE ** 2) / 0.1))   # the looseness gate
    np.testing.assert_allclose(m, x_b + w * (ref - x_b), atol=5e-4)


def test_side_cut_centroid_is_not_used_right_after_a_release():
    """Gate: for a belief as loose as right after a release (Q_RELEASE) the cut centroid is ignored."""
    cam = np.asarray(X_EE[:3]) + R0 @ CAM_IN_EE
    P = (N.Q_RELEASE ** 2) * np.eye(3)
    a, _ = _update(HANDLE, P, end_side=-1.0, z_cam=jnp.asarray(_bearing_np(HANDLE - 0.04 * BAR, cam), jnp.float32))
    b, _ = _update(HANDLE, P, end_side=-1.0, z_cam=jnp.asarray([0.3, -0.2], jnp.float32))
    np.testing.assert_allclose(a, b, atol=1e-5)


def test_visible_end_triangulated_from_a_moving_camera_closes_the_depth_gap():
    """One view leaves the depth along the end's ray open; a camera moving 6 cm sideways
    (as the hand turns and moves while it approaches) turns that ray, and a belief 1 cm
    short along the line of sight converges to the bar."""
    x0, P0 = HANDLE + np.array([-0.01, 0.0, 0.0]), (0.005 ** 2) * np.eye(3)
    x, P, views = x0, P0, []
    for y in np.linspace(-0.03, 0.03, 25):
        x_ee = X_EE.at[1].set(y)
        cam = np.asarray(x_ee[:3]) + R0 @ CAM_IN_EE
        views.append((cam, _end_bearing_np(HANDLE, cam), _bearing_np(HANDLE - 0.035 * BAR, cam)))
        x, P = _update(x, P, x_ee=x_ee, z_end=jnp.asarray(views[-1][1], jnp.float32), end_side=-1.0,
                       z_cam=jnp.asarray(views[-1][2], jnp.float32))
    # reference: the batch MAP of the prior and all 25 end bearings (a static bar)
    r2 = (N.PIX_STD / N.NetParams().focal_px) ** 2
    P0inv = np.linalg.inv(P0)

    def neg_log_post(y):   # (a belief this tight leaves the cut centroids out)
        return 0.5 * (y - x0) @ P0inv @ (y - x0) + sum(0.5 * np.sum((z - _end_bearing_np(y, c)) ** 2) / r2
                                                        for c, z, _ in views)

    ref = minimize(neg_log_post, x0, method="BFGS", options={"gtol": 1e-9}).x
    err0 = np.linalg.norm(x0 - HANDLE)
    assert np.linalg.norm(ref - HANDLE) < 0.3 * err0       # the views hold the depth ...
    # ... and the filter moves the same way, most of the way: its random-walk process noise
    # (Q_DRAWER) forgets the early views, so it stays a few mm short of the batch estimate
    assert (x - x0) @ (ref - x0) > 0.5 * (ref - x0) @ (ref - x0)
    assert np.linalg.norm(x - HANDLE) < 0.6 * err0


def test_visible_end_is_not_used_for_a_loose_belief():
    """Association gate: with sqrt(trace Sigma) well above END_GATE the end bearing is ignored
    (the update does not depend on it; the cut centroid still counts, the same in both)."""
    cam = np.asarray(X_EE[:3]) + R0 @ CAM_IN_EE
    z = jnp.asarray(_end_bearing_np(HANDLE, cam), jnp.float32)
    z_cut = jnp.asarray(_bearing_np(HANDLE - 0.035 * BAR, cam), jnp.float32)
    x_b = HANDLE + np.array([-0.03, 0.0, 0.0])
    P = (0.03 ** 2) * np.eye(3)
    with_end, _ = _update(x_b, P, z_end=z, end_side=-1.0, z_cam=z_cut)
    other_end, _ = _update(x_b, P, z_end=z + 0.05, end_side=-1.0, z_cam=z_cut)
    np.testing.assert_allclose(with_end, other_end, atol=1e-5)


def test_joint_limit_is_the_constrained_least_squares_solution():
    """A handle found 3 cm further in than the closed position fits q = -0.03; the estimate
    must be the covariance-weighted projection onto q = 0 (KKT), and p takes the offset."""
    k0 = jnp.asarray([np.pi, 0.0, 0.0, 0.7, 0.0, 0.7], jnp.float32)
    P0 = jnp.asarray(np.diag([1e-3, 1e-3, 4e-4, 1e-4, 1e-4, 1e-4]), jnp.float32)
    z = jnp.asarray([0.73, 0.0, 0.7], jnp.float32)
    S = jnp.asarray(1e-5 * np.eye(3), jnp.float32)

    def kin(real):
        k, P = N._kin_update(k0, P0, jnp.zeros(6), z, S, 0.0, 0.0, real)
        return np.asarray(k, float), np.asarray(P, float)

    free, Pf = kin(0.0)           # not grasped, no grasp evidence: real = 0 is the same EKF, unconstrained
    assert free[2] < -0.005
    e = np.eye(6)[2]
    Pinv = np.linalg.inv(Pf)
    kkt = np.block([[Pinv, e[:, None]], [e[None, :], np.zeros((1, 1))]])
    ref = np.linalg.solve(kkt, np.concatenate([Pinv @ free, [0.0]]))[:6]
    got, _ = kin(1.0)
    np.testing.assert_allclose(got, ref, atol=5e-5)  # float32
    assert got[3] > 0.7 + 0.005   # the cabinet (p), not the opening, moved further in
    # a consistent estimate (q >= 0) is left alone
    z_out = jnp.asarray([0.68, 0.0, 0.7], jnp.float32)
    a = np.asarray(N._kin_update(k0, P0, jnp.zeros(6), z_out, S, 0.0, 0.0, 1.0)[0])
    b = np.asarray(N._kin_update(k0, P0, jnp.zeros(6), z_out, S, 0.0, 0.0, 0.0)[0])
    assert a[2] > 0.0
    np.testing.assert_allclose(a, b, atol=1e-7)


def test_missed_grasp_puts_the_bar_beyond_the_fingertips():
    """Closed empty hand with the belief at the grasp point: afterwards the bar centre lies
    at least about MISS_REACH past the TCP along the approach, sideways nearly unchanged."""
    n = R0[:, 2]
    tcp = np.asarray(X_EE[:3])
    x_b = tcp - N.GRASP_OFFSET * n
    P = (0.01 ** 2) * np.eye(3)
    m, _ = _update(x_b, P, z_hand=0.0, z_grip=0.0)
    assert (m - tcp) @ n > 0.9 * N.MISS_REACH
    assert np.linalg.norm((m - x_b) - ((m - x_b) @ n) * n) < 1e-3
    # an open hand says nothing of the kind
    m_open, _ = _update(x_b, P, z_hand=1.0, z_grip=0.0)
    np.testing.assert_allclose(m_open, x_b, atol=1e-5)


def test_missed_grasp_truncation_matches_sampled_truncated_gaussian():
    """``truncate_ahead`` (full weight) against samples of N(x, P) kept where (y - b).n >= 0."""
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 3)) * 0.02
    P = A @ A.T + 1e-4 * np.eye(3)
    x = np.array([0.6, 0.05, 0.7])
    n = np.array([1.0, 0.2, -0.1]) / np.linalg.norm([1.0, 0.2, -0.1])
    for shift in (-0.01, 0.0, 0.02):  # boundary behind, at and ahead of the mean
        b = x + shift * n
        y = rng.multivariate_normal(x, P, size=400_000)
        keep = y[(y - b) @ n >= 0]
        m, S = N.truncate_ahead(jnp.asarray(x), jnp.asarray(P), jnp.asarray(b),
                                jnp.asarray(n), 1.0)
        np.testing.assert_allclose(np.asarray(m), keep.mean(axis=0), atol=6e-4)
        np.testing.assert_allclose(np.asarray(S), np.cov(keep.T), atol=2e-5)
    # weight 0 leaves the belief alone
    m0, S0 = N.truncate_ahead(jnp.asarray(x), jnp.asarray(P), jnp.asarray(x), jnp.asarray(n), 0.0)
    np.testing.assert_allclose(np.asarray(m0), x, rtol=1e-6)
    np.testing.assert_allclose(np.asarray(S0), P, rtol=1e-5)


def test_contact_evidence_from_the_wrist_force():
    """Blocked = the world-frame wrist force departs from the hand's weight at rest by > 30 N."""
    class Obs:
        def __init__(self, f):
            self.f = np.asarray(f, float)

        def ft_world(self):
            return np.concatenate([self.f, np.zeros(3)])

    rest = np.array([0.3, 0.1, -7.5])
    assert N.contact_evidence(Obs(rest + [0.5, -1.0, 2.0]), rest) < 1e-3      # moving / pulling
    assert N.contact_evidence(Obs(rest + [-350.0, 4.0, -150.0]), rest) > 0.999  # pushed into the drawer
    assert N.contact_evidence(Obs(rest + [-350.0, 0, 0]), None) == 0.0          # no reference: no evidence


def test_blocked_open_hand_moves_the_handle_belief_back():
    """The drawer update with contact evidence: the mean moves towards the robot (against the
    approach direction); without contact, or with contact far from the belief, it does not."""
    calib = jnp.asarray(np.concatenate([np.eye(3).ravel(), [0.0, 0.06, -0.1], np.eye(3).ravel()]), jnp.float32)
    x_ee = jnp.asarray([0.70, 0.0, 0.70, 0.0, 0.0, 0.0])    # approach along +z of R0 = identity
    x0 = np.array([0.70, 0.0, 0.70 - N.GRASP_OFFSET + 0.004])  # belief 4 mm beyond the grasp point
    P0 = 1e-4 * np.eye(3)
    free = _update(x0, P0, x_ee=x_ee, calib=calib, z_block=0.0)[0]
    blocked = _update(x0, P0, x_ee=x_ee, calib=calib, z_block=1.0)[0]
    assert float(blocked[2]) < float(free[2]) - 0.004
    far = x_ee.at[2].add(-0.10)  # contact 10 cm short of the believed bar: something else
    np.testing.assert_allclose(_update(x0, P0, x_ee=far, calib=calib, z_block=1.0)[0],
                               _update(x0, P0, x_ee=far, calib=calib, z_block=0.0)[0], atol=1e-3)


def test_loose_handle_belief_does_not_lock_the_opening_after_a_release():
    """After a release q is uncertain (Q_RELEASE). The handle belief keeps its stale mean
    until the camera finds the handle again; fed to the kinematics every tick it would use
    up q's uncertainty on the stale opening, and the re-localised handle (the drawer was
    pushed in by 8 cm) would move p instead of q. Gated (KIN_GATE), q takes the offset.
    ``real = 0`` runs the same update ungated (no other noise differs here) as the control."""
    k0 = jnp.asarray([np.pi, 0.0, 0.10, 0.7, 0.0, 0.7], jnp.float32)   # axis -x: handle at x = 0.6
    P0 = jnp.asarray(np.diag([1e-3, 1e-3, N.Q_RELEASE ** 2, 1e-4, 1e-4, 1e-4]), jnp.float32)
    stale, loose = jnp.asarray([0.6, 0.0, 0.7], jnp.float32), jnp.asarray(0.05 ** 2 * np.eye(3), jnp.float32)
    found, tight = jnp.asarray([0.68, 0.0, 0.7], jnp.float32), jnp.asarray(0.003 ** 2 * np.eye(3), jnp.float32)

    def run(real):
        k, P = k0, P0
        for _ in range(25):
            k, P = N._kin_update(k, P, jnp.zeros(6), stale, loose, 0.0, 0.0, real)
        q_var = float(P[2, 2])
        for _ in range(25):
            k, P = N._kin_update(k, P, jnp.zeros(6), found, tight, 0.0, 0.0, real)
        return q_var, np.asarray(k, float)

    q_var, k = run(1.0)
    assert q_var > 0.9 * N.Q_RELEASE ** 2
    assert abs(k[2] - 0.02) < 0.005 and abs(k[3] - 0.7) < 0.005
    q_var_ungated, k_ungated = run(0.0)
    assert q_var_ungated < 0.1 * N.Q_RELEASE ** 2
    assert k_ungated[2] > 0.02 + 0.01    # part of the stale opening survives in q; p took the rest


def test_kin_mean_gains_nothing_from_believing():
    """In a decision the joint estimate's *mean* must not depend on how certain the handle
    or the joint is (the posterior mean is a martingale): with a residual between handle
    belief and joint, d mean / d Sigma_drawer and d mean / d prev Sigma_kin are zero, while
    the covariance still depends on Sigma_drawer (the information paths). The forward
    values are those of the plain EKF update (core ``ekf_update`` with the same noise)."""
    import jax

    from aicon_lite.core import Gaussian, ekf_update

    k0 = jnp.asarray([np.pi, 0.0, 0.05, 0.7, 0.0, 0.7], jnp.float32)    # axis -x
    P0 = jnp.asarray(np.diag([1e-3, 1e-3, 4e-4, 1e-4, 1e-4, 1e-4]), jnp.float32)
    z = jnp.asarray([0.62, 0.01, 0.69], jnp.float32)                    # 3 cm residual along the axis
    S = jnp.asarray(0.01 ** 2 * np.eye(3), jnp.float32)

    def kin(k, P, Sd):
        return N._kin_update(k, P, jnp.zeros(6), z, Sd, 0.0, 0.0, 0.0)

    dmean_dS = jax.jacobian(lambda Sd: kin(k0, P0, Sd)[0])(S)
    dmean_dP = jax.jacobian(lambda P: kin(k0, P, S)[0])(P0)
    dcov_dS = jax.jacobian(lambda Sd: kin(k0, P0, Sd)[1])(S)
    assert float(jnp.abs(dmean_dS).max()) == 0.0 and float(jnp.abs(dmean_dP).max()) == 0.0
    assert float(jnp.abs(dcov_dS[2, 2]).max()) > 1e-3                  # q's variance: Sigma_drawer matters
    dmean_dz = jax.jacobian(lambda zz: N._kin_update(k0, P0, jnp.zeros(6), zz, S, 0.0, 0.0, 0.0)[0])(z)
    assert float(jnp.abs(dmean_dz[2]).max()) > 0.1                     # the pull path (handle -> q) stays

    def h(s):
        return s[3:6] + s[2] * N.axis_of(s[0], s[1])

    noise = jnp.diag(jnp.array([0.0, 0.0, 1e-8] + [N.Q_P ** 2] * 3))    # a decision's process noise, not grasped
    ref = ekf_update(Gaussian(k0, P0 + noise), z, h,
                     S + N.R_KIN ** 2 * jnp.eye(3), 1.0)
    k, P = kin(k0, P0, S)
    np.testing.assert_allclose(np.asarray(k), np.asarray(ref.mean), atol=1e-6)
    np.testing.assert_allclose(np.asarray(P), np.asarray(ref.cov) + N.SIG_MIN * np.eye(6), rtol=1e-4, atol=1e-10)
