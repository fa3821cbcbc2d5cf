"""The drawer network's estimators and measurement models against references written here.

* :func:`~aicon_lite.drawer.aicon.estimators.iekf_update`: on a linear model the Kalman
  filter (numpy), with a weight the exact error covariance of the scaled gain; on the
  camera's bearing model the MAP estimate of prior x likelihood (scipy) and its Laplace
  covariance;
* :func:`~aicon_lite.drawer.aicon.estimators.robust_update` and ``contradiction``: a
  consistent measurement is the plain update, a contradicting one follows the two-component
  mixture rule of the docstring (numpy), and a confident wrong belief loses its confidence;
* :func:`~aicon_lite.drawer.aicon.estimators.condition` (negative evidence by Gauss-Hermite)
  against Monte Carlo samples of the same weighted mixture;
* ``information_increment`` / ``fuse_increment``: increments fused tick by tick equal the
  batch information-form update; the split keeps the positive part only; ``hold_mean``
  freezes the mean's gain under differentiation;
* ``floor_eig`` / ``floor_diag``; the camera model :func:`~aicon_lite.drawer.aicon.geometry.segment_view`
  against a pinhole projection and a sampled centroid of the bar; the calibration vector
  against the world's camera model; the hand and wrist evidence; ``p_visible`` and
  ``p_grasped`` at their documented limits.

Everything runs in JAX's default float32; tolerances say so.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from aicon_lite.core import Gaussian
from aicon_lite.drawer.aicon import adapters as A
from aicon_lite.drawer.aicon import components as C
from aicon_lite.drawer.aicon import estimators as E
from aicon_lite.drawer.aicon import geometry as G
from aicon_lite.drawer.aicon.params import DEFAULT
from aicon_lite.drawer.perception import CameraModel

PAR = DEFAULT

# A hand at (0.45, 0, 0.7) approaching along world +x, its x axis along the bar (world +y),
# its y axis up; the camera 6 cm beside the fingers, tilted 10 deg about the hand's x axis.
R0 = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
CAM = CameraModel(128, 96, 55.0, (-0.06, 0.01, 0.0),
                  tuple(map(tuple, Rotation.from_rotvec([math.radians(10.0), 0.0, 0.0]).as_matrix())))
CALIB = jnp.asarray(A.calib_vector(R0, CAM))
X_EE = np.array([0.45, 0.0, 0.70, 0.0, 0.0, 0.0])
AXIS = np.array([-1.0, 0.0, 0.0])          # the drawer opens towards the robot (phi = pi, theta = 0)
BAR = np.array([0.0, -1.0, 0.0])           # bar_direction(AXIS) = UP x AXIS


def _np(g):
    return np.asarray(g[0], float), np.asarray(g[1], float)


def _cam_np(x_ee=X_EE):
    """Camera position and rotation (OpenCV columns) in the world, in numpy (scipy's rotation vector)."""
    R = Rotation.from_rotvec(x_ee[3:]).as_matrix() @ R0
    return x_ee[:3] + R @ np.asarray(CAM.ee_to_cam_pos), R @ np.asarray(CAM.ee_to_cam_rot)


def _pinhole(X, x_ee=X_EE):
    """Normalised image coordinates and depth of world points X (..., 3): ``(x/z, y/z), z``."""
    pc, Rc = _cam_np(x_ee)
    v = (np.asarray(X, float) - pc) @ Rc
    return v[..., :2] / v[..., 2:3], v[..., 2]


def _random_spd(rng, n, scale):
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    return Q @ np.diag(scale * rng.uniform(0.3, 1.5, n)) @ Q.T


# ------------------------------------------------------------------ iekf_update
def test_iekf_on_a_linear_model_is_the_kalman_filter():
    rng = np.random.default_rng(1)
    n, m = 4, 2
    x, P = rng.normal(size=n), _random_spd(rng, n, 0.5)
    H, R = rng.normal(size=(m, n)), _random_spd(rng, m, 0.2)
    z = H @ x + rng.normal(size=m)
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    g = Gaussian(jnp.asarray(x, jnp.float32), jnp.asarray(P, jnp.float32))
    h = lambda y: jnp.asarray(H, jnp.float32) @ y  # noqa: E731
    Rj = jnp.asarray(R, jnp.float32)

    mean, cov = _np(E.iekf_update(g, jnp.asarray(z, jnp.float32), h, Rj, 1.0))
    np.testing.assert_allclose(mean, x + K @ (z - H @ x), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(cov, P - K @ S @ K.T, rtol=1e-4, atol=1e-5)
    # weight w scales the gain: the mean goes the fraction w of the way, the covariance is the
    # error covariance of the estimator x + wK(z - Hx): [I - wKH, wK] applied to blockdiag(P, R)
    w = 0.4
    M = np.hstack([np.eye(n) - w * K @ H, w * K])
    ref_cov = M @ np.block([[P, np.zeros((n, m))], [np.zeros((m, n)), R]]) @ M.T
    mean, cov = _np(E.iekf_update(g, jnp.asarray(z, jnp.float32), h, Rj, w))
    np.testing.assert_allclose(mean, x + w * K @ (z - H @ x), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(cov, ref_cov, rtol=1e-4, atol=1e-5)
    # weight 0: nothing measured
    mean, cov = _np(E.iekf_update(g, jnp.asarray(z, jnp.float32), h, Rj, 0.0))
    np.testing.assert_allclose(mean, x, rtol=1e-6)
    np.testing.assert_allclose(cov, P, rtol=1e-5, atol=1e-7)
    # a decision (estimating=False): the mean stays, the covariance shrinks as the update would
    mean, cov = _np(E.iekf_update(g, jnp.asarray(z, jnp.float32), h, Rj, 1.0, estimating=False))
    np.testing.assert_allclose(mean, x, rtol=1e-6)
    np.testing.assert_allclose(cov, P - K @ S @ K.T, rtol=1e-4, atol=1e-5)


def _bearing_jax(y):
    return G.project(G.to_cam(y, jnp.asarray(X_EE, jnp.float32), CALIB))


def test_iekf_on_the_camera_bearing_is_the_map_estimate():
    """The bearing of a handle 30 cm ahead, a prior 1.5 cm off with std 2 cm: the iterated
    update converges to the minimiser of ``|x - m|^2_P + |z - h(x)|^2_R`` (scipy on the numpy
    pinhole), its covariance to the Laplace one ``(P^-1 + H' R^-1 H)^-1`` at that point; two
    iterations (the network's) already land within a millimetre of it."""
    true = np.array([0.76, 0.02, 0.72])
    prior = true + np.array([0.010, -0.008, 0.008])
    P = 0.02 ** 2 * np.eye(3)
    r = PAR.pix_std / CAM.fx
    R = r ** 2 * np.eye(2)
    z, depth = _pinhole(true)
    assert 0.25 < depth < 0.4 and np.all(np.abs(z) < 0.3)       # well in view
    Pinv = np.linalg.inv(P)

    def nlp(x):
        nu = z - _pinhole(x)[0]
        return 0.5 * (x - prior) @ Pinv @ (x - prior) + 0.5 * nu @ nu / r ** 2

    ref = minimize(nlp, prior, method="BFGS", options={"gtol": 1e-12}).x
    g = Gaussian(jnp.asarray(prior, jnp.float32), jnp.asarray(P, jnp.float32))
    zj, Rj = jnp.asarray(z, jnp.float32), jnp.asarray(R, jnp.float32)
    mean, cov = _np(E.iekf_update(g, zj, _bearing_jax, Rj, 1.0, iters=10))
    np.testing.assert_allclose(mean, ref, atol=2e-4)
    eps = 1e-6
    H = np.column_stack([(_pinhole(ref + eps * e)[0] - _pinhole(ref - eps * e)[0]) / (2 * eps) for e in np.eye(3)])
    laplace = np.linalg.inv(Pinv + H.T @ H / r ** 2)
    np.testing.assert_allclose(cov, laplace, rtol=0.02, atol=1e-3 * np.abs(laplace).max())
    assert np.trace(cov) < 0.5 * np.trace(P)                     # two directions measured
    two, _ = _np(E.iekf_update(g, zj, _bearing_jax, Rj, 1.0, iters=PAR.iekf_iters))
    one, _ = _np(E.iekf_update(g, zj, _bearing_jax, Rj, 1.0, iters=1))
    assert np.linalg.norm(two - ref) < 1e-3
    assert np.linalg.norm(two - ref) <= np.linalg.norm(one - ref) + 1e-6


# ------------------------------------------------------------------ robust updates
def _contradiction_np(log_bf, d):
    bf = math.exp(log_bf)
    p_out = d * bf / (d * bf + 1.0 - d)
    return max(0.0, p_out - d) / (1.0 - d)


def test_contradiction_is_the_excess_posterior_of_the_outlier():
    d = PAR.outlier_prior
    assert float(E.contradiction(jnp.float32(0.0), d)) == 0.0          # neutral evidence widens nothing
    assert float(E.contradiction(jnp.float32(-5.0), d)) == 0.0         # evidence for the belief
    vals = [float(E.contradiction(jnp.float32(b), d)) for b in (0.5, 2.0, 4.0, 8.0, 20.0)]
    assert all(a < b for a, b in zip(vals, vals[1:])) and vals[-1] > 0.999
    for b, v in zip((0.5, 2.0, 4.0, 8.0, 20.0), vals):
        assert v == pytest.approx(_contradiction_np(b, d), abs=1e-6)


def _kf_np(x, P, z, H, R, w=1.0):
    """Kalman update with the gain scaled by ``w``: mean, and the error covariance of that estimator."""
    S = H @ P @ H.T + R
    K = w * P @ H.T @ np.linalg.inv(S)
    IKH = np.eye(len(x)) - K @ H
    return x + K @ (z - H @ x), (P - K @ S @ K.T) if w == 1.0 else IKH @ P @ IKH.T + K @ R @ K.T


def _log_normal_np(nu, S):
    return -0.5 * nu @ np.linalg.solve(S, nu) - 0.5 * math.log(np.linalg.det(S)) - 0.5 * len(nu) * math.log(2 * math.pi)


def _collapse_np(w_a, a, b):
    m = w_a * a[0] + (1 - w_a) * b[0]
    da, db = a[0] - m, b[0] - m
    return m, w_a * (a[1] + np.outer(da, da)) + (1 - w_a) * (b[1] + np.outer(db, db))


def _robust_np(x, P, z, H, R, weight, d, s):
    """The docstring's rule in numpy: two Kalman updates (belief, widened belief), Bayes factor of
    the innovation under both, contradiction times weight, moment-matched collapse."""
    nu = z - H @ x
    W = P + s * s * np.eye(len(x))
    c = weight * _contradiction_np(_log_normal_np(nu, H @ W @ H.T + R) - _log_normal_np(nu, H @ P @ H.T + R), d)
    return _collapse_np(1.0 - c, _kf_np(x, P, z, H, R, weight), _kf_np(x, W, z, H, R, weight)), c


def test_robust_update_consistent_is_plain_contradicting_is_the_mixture():
    """A bearing-like linear measurement (2 of 3 directions) of a confident belief (std 3 mm).
    Consistent (innovation 1 sigma): exactly the plain update. Contradicting (5 cm off, ~12
    sigma): the mixture rule, which puts the mean near the evidence and makes the belief
    *less* confident than before the update (it was wrong), rather than locking in."""
    rng = np.random.default_rng(2)
    x = np.array([0.75, 0.0, 0.70])
    P = 0.003 ** 2 * np.eye(3)
    H = np.linalg.qr(rng.normal(size=(3, 3)))[0][:2]
    R = 0.003 ** 2 * np.eye(2)
    d, s = PAR.outlier_prior, PAR.outlier_std
    g = Gaussian(jnp.asarray(x, jnp.float32), jnp.asarray(P, jnp.float32))
    h = lambda y: jnp.asarray(H, jnp.float32) @ y  # noqa: E731
    Rj = jnp.asarray(R, jnp.float32)

    def robust(z, weight=1.0, estimating=True):
        return _np(E.robust_update(g, jnp.asarray(z, jnp.float32), h, Rj, weight, estimating, d, s))

    z_ok = H @ x + 0.004 * np.array([0.6, -0.8])
    (ref_m, ref_P), c = _robust_np(x, P, z_ok, H, R, 1.0, d, s)
    assert c == 0.0
    plain = _np(E.iekf_update(g, jnp.asarray(z_ok, jnp.float32), h, Rj, 1.0, iters=PAR.iekf_iters))
    got = robust(z_ok)
    np.testing.assert_allclose(got[0], plain[0], atol=1e-7)
    np.testing.assert_allclose(got[1], plain[1], rtol=1e-5, atol=1e-12)
    np.testing.assert_allclose(got[0], ref_m, atol=1e-6)
    np.testing.assert_allclose(got[1], ref_P, rtol=1e-3, atol=1e-10)

    z_bad = H @ (x + np.array([0.0, 0.05, 0.0]))
    (ref_m, ref_P), c = _robust_np(x, P, z_bad, H, R, 1.0, d, s)
    assert c > 0.99
    got = robust(z_bad)
    np.testing.assert_allclose(got[0], ref_m, atol=2e-5)
    np.testing.assert_allclose(got[1], ref_P, rtol=2e-3, atol=1e-8)
    plain = _np(E.iekf_update(g, jnp.asarray(z_bad, jnp.float32), h, Rj, 1.0))
    assert np.linalg.norm(H @ got[0] - z_bad) < 0.3 * np.linalg.norm(H @ plain[0] - z_bad)  # follows the evidence
    assert np.trace(got[1]) > 10 * np.trace(P) > 10 * np.trace(plain[1])                      # and lost confidence
    # a half-weighted measurement contradicts half as much (nothing measured, nothing contradicted)
    (ref_m, ref_P), c_half = _robust_np(x, P, z_bad, H, R, 0.5, d, s)
    assert c_half == pytest.approx(0.5 * c)
    half = robust(z_bad, 0.5)
    np.testing.assert_allclose(half[0], ref_m, atol=2e-5)
    np.testing.assert_allclose(half[1], ref_P, rtol=2e-3, atol=1e-8)
    zero = robust(z_bad, 0.0)
    np.testing.assert_allclose(zero[0], x, atol=1e-7)
    np.testing.assert_allclose(zero[1], P, rtol=1e-5)
    # in a decision it is the plain (predicted) update: the mean stays, no mixture
    dec = robust(z_bad, estimating=False)
    np.testing.assert_allclose(dec[0], x, atol=1e-7)
    np.testing.assert_allclose(dec[1], _kf_np(x, P, z_bad, H, R)[1], rtol=1e-4, atol=1e-12)


# ------------------------------------------------------------------ negative evidence
def _halfspace(n, b, s, e):
    """``L(x) = 1 - e sigmoid(n.(x - b) / s)``: "the handle is not beyond the plane (n, b)" with certainty e."""
    def lik(x):
        return 1.0 - e / (1.0 + np.exp(-(x - b) @ n / s))

    def lik_j(x):
        return 1.0 - e * jax.nn.sigmoid((x - jnp.asarray(b, jnp.float32)) @ jnp.asarray(n, jnp.float32) / s)

    return lik, lik_j


def _weighted_moments_mc(rng, mean, cov, lik, n=400_000):
    X = rng.multivariate_normal(mean, cov, size=n)
    w = lik(X)
    Z = w.mean()
    wn = w / w.sum()
    m = wn @ X
    D = X - m
    return Z, m, (D * wn[:, None]).T @ D


@pytest.mark.parametrize("case", ["mild", "contradicting"])
def test_condition_matches_monte_carlo_of_the_weighted_mixture(case):
    """``condition`` = the belief times L, moment-matched, mixed with the widened belief times L
    by the contradiction of their evidence ratio. Reference: 400 000 samples of each component
    (fixed seed), weighted by L. The contact's softness (5 mm) is half the belief's std, as in
    the drawer; 5 Gauss-Hermite nodes per dimension resolve it to a few percent of a std."""
    rng = np.random.default_rng(3)
    mean = np.array([0.75, 0.02, 0.70])
    cov = _random_spd(rng, 3, 0.01 ** 2)
    n = np.array([1.0, 0.3, -0.2]) / np.linalg.norm([1.0, 0.3, -0.2])
    sig_n = math.sqrt(n @ cov @ n)
    # mild: the plane 1 std ahead of the mean; contradicting: 2.5 std behind it, with certainty
    shift, e = {"mild": (1.0, 0.9), "contradicting": (-2.5, 0.999)}[case]
    lik, lik_j = _halfspace(n, mean + shift * sig_n * n, PAR.contact_soft, e)
    d, s = PAR.outlier_prior, PAR.outlier_std
    Z_in, m_in, P_in = _weighted_moments_mc(rng, mean, cov, lik)
    Z_out, m_out, P_out = _weighted_moments_mc(rng, mean, cov + s * s * np.eye(3), lik)
    c = _contradiction_np(math.log(Z_out / Z_in), d)
    ref_m, ref_P = _collapse_np(1.0 - c, (m_in, P_in), (m_out, P_out))
    got_m, got_P = _np(E.condition(Gaussian(jnp.asarray(mean, jnp.float32), jnp.asarray(cov, jnp.float32)),
                                   lik_j, d, s))
    scale = math.sqrt(np.linalg.eigvalsh(ref_P).max())
    # the widened component (std 6 cm) puts its nodes 6 cm apart across a 5 mm soft plane: the
    # quadrature's covariance error is then ~10 % (measured 9 %), against ~3 % for the belief alone
    tol = {"mild": 0.06, "contradicting": 0.12}[case]
    np.testing.assert_allclose(got_m, ref_m, atol=0.05 * scale)
    np.testing.assert_allclose(got_P, ref_P, atol=tol * scale ** 2)
    if case == "mild":
        assert c == 0.0                                   # an expected observation: a plain truncation
        assert (got_m - mean) @ n < -0.1 * sig_n          # the mass moved away from "not here"
        assert n @ got_P @ n < 0.9 * sig_n ** 2
    else:
        # measured: contradiction 0.11 (E_g[L] = 0.05 against 0.38 for the widened belief), the
        # trace 7x the prior's, the mean 1.9 std back from the plane
        assert c > 0.05                                   # the belief was where the evidence says nothing is
        assert np.trace(got_P) > 3 * np.trace(cov) and np.trace(got_P) > 3 * np.trace(P_in)   # ... so it is widened
        assert (got_m - mean) @ n < -1.5 * sig_n


def test_condition_with_an_uninformative_likelihood_leaves_the_belief():
    g = Gaussian(jnp.asarray([0.75, 0.0, 0.7], jnp.float32), jnp.asarray(np.diag([1e-4, 4e-4, 2e-4]), jnp.float32))
    for c in (1.0, 0.3):   # L = 1 everywhere, and a constant: neither says where the handle is
        m, P = _np(E.condition(g, lambda x: c + 0.0 * x[0], PAR.outlier_prior, PAR.outlier_std))
        np.testing.assert_allclose(m, np.asarray(g.mean), atol=1e-6)
        np.testing.assert_allclose(P, np.asarray(g.cov), rtol=2e-3, atol=1e-9)


# ------------------------------------------------------------------ information increments
def test_fused_increments_equal_the_batch_information_form_update():
    """A handle filter sees six bearing-like measurements (2 of 3 directions each, so every
    increment is singular); the joint filter (5-D, handle = A k) takes what it learned each
    tick. The result is the batch update ``Y = P0^-1 + sum A'C'R^-1 C A``,
    ``Y x = P0^-1 x0 + sum A'C'R^-1 z``: each measurement counted exactly once."""
    rng = np.random.default_rng(4)
    k0, P0 = rng.normal(size=5) * 0.1, _random_spd(rng, 5, 0.01)
    Am = rng.normal(size=(3, 5))
    y, Py = Am @ k0 + 0.02 * rng.normal(size=3), _random_spd(rng, 3, 0.005)   # the handle filter's own prior
    Y, b = np.linalg.inv(P0), np.linalg.inv(P0) @ k0
    g = Gaussian(jnp.asarray(k0, jnp.float32), jnp.asarray(P0, jnp.float32))
    h = lambda k: jnp.asarray(Am, jnp.float32) @ k  # noqa: E731
    for _ in range(6):
        Cm, R = rng.normal(size=(2, 3)), _random_spd(rng, 2, 0.002)
        z = Cm @ y + 0.05 * rng.normal(size=2)
        y_post, Py_post = _kf_np(y, Py, z, Cm, R)
        pred = Gaussian(jnp.asarray(y, jnp.float32), jnp.asarray(Py, jnp.float32))
        post = Gaussian(jnp.asarray(y_post, jnp.float32), jnp.asarray(Py_post, jnp.float32))
        gain, di = E.information_increment(pred, post)
        Ri = np.linalg.inv(R)
        M = Cm.T @ Ri @ Cm
        np.testing.assert_allclose(np.asarray(gain), M, rtol=2e-3, atol=2e-3 * np.abs(M).max())
        np.testing.assert_allclose(np.asarray(di), Cm.T @ Ri @ z, rtol=2e-3, atol=2e-3 * np.abs(Cm.T @ Ri @ z).max())
        g = E.fuse_increment(g, h, gain, di, post.mean)
        Y, b = Y + Am.T @ Cm.T @ Ri @ Cm @ Am, b + Am.T @ Cm.T @ Ri @ z
        y, Py = y_post, Py_post
    P_ref = np.linalg.inv(Y)
    np.testing.assert_allclose(np.asarray(g.mean), P_ref @ b, atol=2e-3 * np.abs(P_ref @ b).max())
    np.testing.assert_allclose(np.asarray(g.cov), P_ref, atol=2e-3 * np.abs(P_ref).max())
    assert np.trace(P_ref) < 0.5 * np.trace(P0)


def test_information_increment_split_keeps_only_the_gain():
    """A posterior wider in one direction (the filter widened its belief) and tighter in the two
    others: the split increment is the positive part of ``dI`` (numpy eigendecomposition), ``di``
    projected onto its range; unsplit, it is ``dI`` whole."""
    rng = np.random.default_rng(5)
    Q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    var = np.array([1e-4, 4e-4, 2e-4])
    Pp, Pq = Q @ np.diag(var) @ Q.T, Q @ np.diag(var * [2.0, 0.25, 0.8]) @ Q.T   # wider, tighter, tighter
    xp, xq = np.array([0.7, 0.0, 0.7]), np.array([0.71, 0.005, 0.69])
    pred = Gaussian(jnp.asarray(xp, jnp.float32), jnp.asarray(Pp, jnp.float32))
    post = Gaussian(jnp.asarray(xq, jnp.float32), jnp.asarray(Pq, jnp.float32))
    dI = np.linalg.inv(Pq) - np.linalg.inv(Pp)
    di = np.linalg.inv(Pq) @ xq - np.linalg.inv(Pp) @ xp
    lam, V = np.linalg.eigh(dI)
    pos = V[:, lam > 1e-3 * np.abs(lam).max()]
    ref_gain = pos @ np.diag(lam[lam > 1e-3 * np.abs(lam).max()]) @ pos.T
    gain, dip = E.information_increment(pred, post)
    assert pos.shape[1] == 2
    np.testing.assert_allclose(np.asarray(gain), ref_gain, atol=2e-3 * np.abs(dI).max())
    np.testing.assert_allclose(np.asarray(dip), pos @ pos.T @ di, atol=2e-3 * np.abs(di).max())
    assert np.linalg.eigvalsh(np.asarray(gain, float)).min() > -1e-3 * np.abs(dI).max()
    whole, di_whole = E.information_increment(pred, post, split=False)
    np.testing.assert_allclose(np.asarray(whole), dI, atol=2e-3 * np.abs(dI).max())
    np.testing.assert_allclose(np.asarray(di_whole), di, atol=2e-3 * np.abs(di).max())


def test_fuse_increment_hold_mean_freezes_only_the_means_gain():
    """In a decision ``di = gain y_post``: the mean is the same with and without ``hold_mean``,
    but with it the mean does not depend on how informative the measurement is (its
    derivative w.r.t. ``gain`` vanishes) while the covariance does."""
    rng = np.random.default_rng(6)
    k, P = rng.normal(size=4) * 0.1, _random_spd(rng, 4, 0.01)
    Am = rng.normal(size=(3, 4))
    h = lambda x: jnp.asarray(Am, jnp.float32) @ x  # noqa: E731
    y_post = jnp.asarray(Am @ k + np.array([0.02, -0.01, 0.03]), jnp.float32)
    gain0 = jnp.asarray(_random_spd(rng, 3, 50.0), jnp.float32)
    g = Gaussian(jnp.asarray(k, jnp.float32), jnp.asarray(P, jnp.float32))

    def fused(gain, hold):
        return E.fuse_increment(g, h, gain, gain @ y_post, y_post, hold_mean=hold)

    a, b = fused(gain0, True), fused(gain0, False)
    np.testing.assert_allclose(np.asarray(a.mean), np.asarray(b.mean), atol=1e-5)
    np.testing.assert_allclose(np.asarray(a.cov), np.asarray(b.cov), rtol=1e-6)
    d_held = jax.jacobian(lambda M: fused(M, True).mean)(gain0)
    d_free = jax.jacobian(lambda M: fused(M, False).mean)(gain0)
    d_cov = jax.jacobian(lambda M: fused(M, True).cov)(gain0)
    assert float(jnp.abs(d_held).max()) == 0.0
    assert float(jnp.abs(d_free).max()) > 1e-5 and float(jnp.abs(d_cov).max()) > 1e-6


def test_robust_fuse_increment_widens_only_what_may_have_moved():
    """Joint state (q, p) with the handle ``p + q a``: a handle posterior where the joint
    predicts it is the plain fusion; one 5 cm off along the bar (the cabinet moved) takes the
    mixture of the docstring (numpy: batch fusion of both components, Bayes factor, collapse):
    ``p``, the part that may have changed, takes the whole offset, where the plain fusion
    would have split it between the belief and the evidence."""
    a = np.array([-1.0, 0.0, 0.0])
    Am = np.hstack([a[:, None], np.eye(3)])                   # handle = q a + p
    k = np.array([0.05, 0.80, 0.0, 0.70])
    P = np.diag([0.003 ** 2] + [0.002 ** 2] * 3)
    wide = np.zeros((4, 4))
    wide[1:, 1:] = PAR.outlier_std ** 2 * np.eye(3)
    S_post = 0.002 ** 2 * np.eye(3)
    gain = np.linalg.inv(S_post)                              # as if the handle filter had measured it from nothing
    g = Gaussian(jnp.asarray(k, jnp.float32), jnp.asarray(P, jnp.float32))
    h = lambda x: jnp.asarray(Am, jnp.float32) @ x  # noqa: E731

    def fuse_np(k, P, y):
        Y = np.linalg.inv(P) + Am.T @ gain @ Am
        return np.linalg.solve(Y, np.linalg.inv(P) @ k + Am.T @ gain @ y), np.linalg.inv(Y)

    for off, contradicted in ((np.array([0.001, -0.001, 0.0]), False), (np.array([0.0, 0.05, 0.0]), True)):
        y = Am @ k + off
        nu = off
        c = _contradiction_np(_log_normal_np(nu, S_post + Am @ (P + wide) @ Am.T)
                              - _log_normal_np(nu, S_post + Am @ P @ Am.T), PAR.outlier_prior)
        ref = _collapse_np(1.0 - c, fuse_np(k, P, y), fuse_np(k, P + wide, y))
        yj = jnp.asarray(y, jnp.float32)
        got = _np(E.robust_fuse_increment(g, h, jnp.asarray(gain, jnp.float32), jnp.asarray(gain @ y, jnp.float32), yj,
                                          jnp.asarray(S_post, jnp.float32), jnp.asarray(wide, jnp.float32),
                                          PAR.outlier_prior))
        np.testing.assert_allclose(got[0], ref[0], atol=2e-5)
        np.testing.assert_allclose(got[1], ref[1], rtol=5e-3, atol=1e-9)
        assert (c > 0.99) == contradicted and (c == 0.0) == (not contradicted)
        plain = _np(E.fuse_increment(g, h, jnp.asarray(gain, jnp.float32), jnp.asarray(gain @ y, jnp.float32), yj))
        if contradicted:
            assert got[0][2] - k[2] > 0.9 * off[1] and plain[0][2] - k[2] < 0.7 * off[1]   # p follows the handle
            assert abs(got[0][0] - k[0]) < 0.002                                       # q does not
            assert np.trace(got[1][1:, 1:]) > np.trace(plain[1][1:, 1:])       # less sure than the naive fusion
        else:
            np.testing.assert_allclose(got[0], plain[0], atol=1e-7)
            np.testing.assert_allclose(got[1], plain[1], rtol=1e-5, atol=1e-12)


# ------------------------------------------------------------------ floors
def test_floor_eig_keeps_a_symmetric_psd_matrix_above_the_floor():
    rng = np.random.default_rng(7)
    Q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    floor = PAR.sig_min
    bad = Q @ np.diag([1e-3, 1e-9, -1e-8]) @ Q.T               # nearly singular, a rounding-negative direction
    bad[0, 1] += 1e-7                                          # and slightly asymmetric
    out = np.asarray(E.floor_eig(jnp.asarray(bad, jnp.float32), floor), float)
    assert np.array_equal(out, out.T)
    w = np.linalg.eigvalsh(out)
    assert w.min() >= floor * (1 - 1e-3)
    np.testing.assert_allclose(sorted(w), [floor, floor, 1e-3], rtol=2e-3)
    ok = _random_spd(rng, 3, 1e-4)
    np.testing.assert_allclose(np.asarray(E.floor_eig(jnp.asarray(ok, jnp.float32), floor)), ok, rtol=1e-4, atol=1e-10)
    # floor_diag (decisions): only the variances below the floor are raised
    D = np.diag([1e-8, 5e-4, 2e-7]) + 1e-9 * (1 - np.eye(3))
    got = np.asarray(E.floor_diag(jnp.asarray(D, jnp.float32), floor), float)
    np.testing.assert_allclose(np.diag(got), [floor, 5e-4, floor], rtol=1e-5)
    np.testing.assert_allclose(got - np.diag(np.diag(got)), D - np.diag(np.diag(D)), atol=1e-15)


# ------------------------------------------------------------------ geometry: poses and the camera
def test_calibration_and_poses_agree_with_the_worlds_camera_model():
    """``calib`` holds R0, the camera extrinsics and the image bounds; the network's poses
    (Rodrigues) agree with scipy's rotation vector and with the world's own camera model."""
    tx, ty, f = (float(v) for v in G.image_bounds(CALIB))
    assert (tx, ty, f) == pytest.approx((CAM.cx / CAM.fx, CAM.cy / CAM.fy, CAM.fx), rel=1e-6)
    for r in ([0.0, 0.0, 0.0], [0.2, -0.3, 0.1], [1e-5, 0.0, -2e-5]):
        x_ee = np.array([0.4, -0.1, 0.8, *r])
        p, R = (np.asarray(v, float) for v in G.ee_pose(jnp.asarray(x_ee, jnp.float32), CALIB))
        np.testing.assert_allclose(R, Rotation.from_rotvec(r).as_matrix() @ R0, atol=1e-6)
        pc, Rc = (np.asarray(v, float) for v in G.camera_pose(jnp.asarray(x_ee, jnp.float32), CALIB))
        pw, Rw = CAM.pose_from_ee(x_ee[:3], Rotation.from_rotvec(r).as_matrix() @ R0)
        np.testing.assert_allclose(pc, pw, atol=1e-6)
        np.testing.assert_allclose(Rc, Rw, atol=1e-6)
    np.testing.assert_allclose(np.asarray(G.bar_direction(jnp.asarray(AXIS, jnp.float32))), BAR, atol=1e-6)


def _segment_ref(x, n=200_001):
    """The bar sampled along its length: visible share of its image length, and the centroid of
    the visible part weighted by the bar's image width (radius / depth)."""
    t = np.linspace(-1.0, 1.0, n)
    X = x + t[:, None] * PAR.bar_half * BAR
    uv, z = _pinhole(X)
    ds = np.linalg.norm(np.gradient(uv, t, axis=0), axis=1)
    tx = CAM.cx / CAM.fx
    vis = (np.abs(uv[:, 0]) <= tx) & (z > 0)
    w = ds / z * vis
    c = (uv * w[:, None]).sum(0) / w.sum() if w.sum() > 0 else np.full(2, np.nan)
    return ds[vis].sum() / ds.sum(), c, uv[0], uv[-1], z


def _segment(x):
    c, share, a, b = G.segment_view(jnp.asarray(x, jnp.float32), jnp.asarray(AXIS, jnp.float32),
                                    jnp.asarray(X_EE, jnp.float32), CALIB, PAR.bar_half, PAR.bar_radius)
    return np.asarray(c, float), float(share), np.asarray(a, float), np.asarray(b, float)


def test_segment_view_of_a_bar_in_view_and_cut_by_the_side():
    """Wholly in view: the ends are the pinhole projections, share 1, the centroid is the
    width-weighted centroid of the sampled bar (near, not at, the centre's bearing). Cut by
    the image's side: share = the visible part of the image length, centroid of the visible
    part; a bar wholly outside has share 0."""
    tx = CAM.cx / CAM.fx
    centre = np.array([0.76, 0.03, 0.72])
    share_ref, c_ref, a_ref, b_ref, z = _segment_ref(centre)
    assert share_ref == 1.0 and z.min() > 0.2
    c, share, a, b = _segment(centre)
    np.testing.assert_allclose(a, a_ref, atol=1e-5)
    np.testing.assert_allclose(b, b_ref, atol=1e-5)
    assert share == pytest.approx(1.0, abs=1e-5)
    np.testing.assert_allclose(c, c_ref, atol=2e-5)
    assert np.linalg.norm(c - _pinhole(centre)[0]) < 0.02        # (nearly) the centre's bearing

    # closer and to the side: one end leaves the image across its right or left border
    side = np.array([0.66, 0.08, 0.72])
    share_ref, c_ref, a_ref, b_ref, _ = _segment_ref(side)
    assert 0.2 < share_ref < 0.9 and max(abs(a_ref[0]), abs(b_ref[0])) > tx
    c, share, a, b = _segment(side)
    assert share == pytest.approx(share_ref, abs=2e-3)
    np.testing.assert_allclose(c, c_ref, atol=1e-3 * tx)
    assert abs(c[0]) < tx

    gone = np.array([0.62, 0.35, 0.72])                         # far off to the side
    assert _segment_ref(gone)[0] == 0.0
    assert _segment(gone)[1] == pytest.approx(0.0, abs=1e-6)


def test_segment_view_band_cut_by_the_top_and_bottom_border():
    """Across the bar the mask is the band ``v +- r/z``: with the bar's image line on the top
    or bottom border of the image half of the band shows (share 1/2), and the centroid is the
    middle of the visible half, ``r / 2z`` inside the border."""
    pc, Rc = _cam_np()
    ty = CAM.cy / CAM.fy
    depth = 0.3
    for s in (1.0, -1.0):
        centre = pc + depth * Rc @ np.array([0.0, s * ty, 1.0])   # on the camera ray through the border's middle
        np.testing.assert_allclose(_pinhole(centre)[0], [0.0, s * ty], atol=1e-12)
        c, share, a, b = _segment(centre)
        np.testing.assert_allclose([a[1], b[1]], [s * ty, s * ty], atol=1e-5)   # the bar lies along the border
        assert share == pytest.approx(0.5, abs=1e-4)
        w = PAR.bar_radius / depth
        np.testing.assert_allclose(c, [0.0, s * (ty - 0.5 * w)], atol=1e-5)


# ------------------------------------------------------------------ hand and wrist evidence
def _hand(opening, command):
    return SimpleNamespace(gripper_opening=opening, hand_command=command)


def test_grasp_evidence_needs_a_stopped_hand_of_the_bars_width():
    """High when the fingers are held open by ~ the bar's diameter (22 mm) well above the
    commanded opening; low for a hand closed on nothing, for a hand that just follows its
    command, and for widths that are not the bar; monotone in the stop margin."""
    ev = lambda o, c: A.grasp_evidence(_hand(o, c))  # noqa: E731
    assert ev(0.020, 0.0) > 0.95                                   # closed on the bar
    assert ev(0.0005, 0.0) < 1e-3                                  # closed on nothing
    assert ev(0.020, 0.020 / PAR.max_opening) < 0.01               # open to 20 mm by command: nothing stopped it
    assert ev(0.035, 0.0) < 1e-3 and ev(0.008, 0.0) < 1e-3          # not the bar's width
    # the margin between measured and commanded opening (the servo's squeeze) at a fixed opening
    margins = np.linspace(0.0, 0.02, 41)
    vals = [ev(0.020, (0.020 - m) / PAR.max_opening) for m in margins]
    assert all(b >= a - 1e-12 for a, b in zip(vals, vals[1:])) and vals[0] < 0.01 and vals[-1] > 0.95
    for o in np.linspace(0.0, 0.08, 161):
        assert 0.0 <= ev(o, 0.0) <= 1.0


def test_contact_evidence_from_the_wrist_force():
    """Blocked = the world-frame wrist force departs from the hand's weight at rest by well
    over 30 N; monotone in that departure; no rest reading, no evidence."""
    class Obs:
        def __init__(self, f):
            self.f = np.asarray(f, float)

        def ft_world(self):
            return np.concatenate([self.f, np.zeros(3)])

    rest = np.array([0.3, 0.1, -7.5])
    assert A.contact_evidence(Obs(rest + [0.5, -1.0, 2.0]), rest) < 1e-3       # moving, pulling
    assert A.contact_evidence(Obs(rest + [-350.0, 4.0, -150.0]), rest) > 0.999  # pushed into the drawer
    assert A.contact_evidence(Obs(rest + [-350.0, 0, 0]), None) == 0.0          # no reference
    d = np.array([0.6, -0.8, 0.0])
    vals = [A.contact_evidence(Obs(rest + f * d), rest) for f in np.linspace(0, 60, 61)]
    assert all(b >= a for a, b in zip(vals, vals[1:])) and vals[20] < 0.1 < 0.9 < vals[45]


# ------------------------------------------------------------------ p_visible, p_grasped
def _p_visible(x, x_ee=X_EE):
    return float(C.p_visible(jnp.asarray(x, jnp.float32), jnp.asarray(x_ee, jnp.float32), CALIB, PAR))


def test_p_visible_is_one_in_view_and_falls_off_outside_with_a_gradient_back():
    pc, Rc = _cam_np()
    half = PAR.vis_margin * math.atan(CAM.cx / CAM.fx)

    def at(angle, dist=0.3):          # a handle at this horizontal angle from the optical axis
        return pc + dist * (math.cos(angle) * Rc[:, 2] + math.sin(angle) * Rc[:, 0])

    # (at most ~0.97: the "in front" factor is a window of half width 0, so its soft edge
    # sits at any depth in front of the camera)
    assert _p_visible(at(0.0)) > 0.95
    angles = np.radians(np.linspace(0, 80, 81))
    vals = [_p_visible(at(a)) for a in angles]
    assert all(0.0 <= v <= 1.0 for v in vals)
    assert all(b <= a + 1e-6 for a, b in zip(vals, vals[1:]))     # monotone away from the axis
    assert min(v for a, v in zip(angles, vals) if a < 0.8 * half) > 0.95 * vals[0]
    assert _p_visible(at(math.radians(60))) < 0.1
    # the Cauchy tail: far outside, the gradient still points back towards the axis
    grad = jax.grad(lambda a: C.p_visible(jnp.asarray(pc, jnp.float32) + 0.3 * (
        jnp.cos(a) * jnp.asarray(Rc[:, 2], jnp.float32) + jnp.sin(a) * jnp.asarray(Rc[:, 0], jnp.float32)),
        jnp.asarray(X_EE, jnp.float32), CALIB, PAR))(jnp.float32(math.radians(60)))
    assert float(grad) < -0.01
    assert _p_visible(pc - 0.3 * Rc[:, 2]) < 0.02                  # behind the camera
    assert _p_visible(pc + 0.01 * Rc[:, 2]) < 0.5                  # too close in front of the lens


def _grasp_pose(handle):
    """The EE pose of a perfect grasp of a bar at ``handle`` (approach along -AXIS, R = R0)."""
    return np.concatenate([handle - PAR.grasp_offset * AXIS, np.zeros(3)])


K_PREV = jnp.asarray([math.pi, 0.0, 0.0, 0.76, 0.0, 0.72], jnp.float32)   # axis angles of AXIS


def _p_grasped(x_ee, hand, handle, Sigma, z_grip=0.0, z_open=0.02, estimating=False):
    return float(C.p_grasped(jnp.asarray(x_ee, jnp.float32), jnp.float32(hand), jnp.asarray(handle, jnp.float32),
                             jnp.asarray(Sigma, jnp.float32), K_PREV, jnp.float32(z_grip), jnp.float32(z_open),
                             CALIB, estimating, PAR))


def test_p_grasped_at_its_documented_limits():
    """In [0, 1]; the hand's evidence in estimation ticks; ~1 for a closed hand around a
    well-known bar at the grasp pose, 1/2 of the quality for an open hand there, ~0 far away;
    1 while holding and staying closed; falls as the belief widens; for a hand closed on
    nothing only opening helps."""
    handle = np.array([0.76, 0.0, 0.72])
    tight = 1e-8 * np.eye(3)
    pose = _grasp_pose(handle)
    np.testing.assert_allclose(np.asarray(G.axis_of(K_PREV[0], K_PREV[1])), AXIS, atol=1e-6)
    for z in (0.0, 0.37, 1.0):
        assert _p_grasped(pose, 0.0, handle, tight, z_grip=z, estimating=True) == pytest.approx(z)
    closed = _p_grasped(pose, 0.0, handle, tight)
    assert closed > 0.95
    open_ = _p_grasped(pose, 1.0, handle, tight)
    assert open_ == pytest.approx(0.5 * closed, rel=0.05)
    far = pose + np.array([-0.3, 0.1, 0.05, 0, 0, 0])
    assert _p_grasped(far, 1.0, handle, tight) < 0.01
    assert _p_grasped(far, 0.0, handle, tight, z_grip=1.0) == pytest.approx(1.0)   # holding, hand stays closed
    widths = [1e-6, 1e-5, 1e-4, 1e-3, 1e-2]
    vals = [_p_grasped(pose, 0.0, handle, s * np.eye(3)) for s in widths]
    assert all(b < a for a, b in zip(vals, vals[1:])) and vals[-1] < 0.1
    # closed on nothing (fingers together, no grasp): the closed hand is worth nothing, opening helps
    empty = _p_grasped(pose, 0.0, handle, tight, z_open=0.0)
    assert empty < 0.01
    d_hand = jax.grad(lambda h: C.p_grasped(jnp.asarray(pose, jnp.float32), h, jnp.asarray(handle, jnp.float32),
                                            jnp.asarray(tight, jnp.float32), K_PREV, jnp.float32(0.0),
                                            jnp.float32(0.0), CALIB, False, PAR))(jnp.float32(0.0))
    assert float(d_hand) > 0.1
    rng = np.random.default_rng(8)
    for _ in range(50):
        x = pose + np.concatenate([rng.normal(0, 0.05, 3), rng.normal(0, 0.3, 3)])
        v = _p_grasped(x, rng.uniform(), handle + rng.normal(0, 0.02, 3), _random_spd(rng, 3, 1e-4),
                       z_grip=rng.uniform(), z_open=rng.uniform(0, 0.08))
        assert 0.0 <= v <= 1.0
