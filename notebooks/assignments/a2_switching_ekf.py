# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Assignment 2 · A switching (weighted) EKF update
#
# *Paper §III-A/B and §V.* An active interconnection decides *how much* a measurement
# informs a component: the handle is only seen when it is visible, the drawer only
# moves with the hand when it is grasped. We model this with a likelihood weight
# $w \in [0, 1]$ (e.g. `p_visible`) that scales the Kalman gain:
#
# $$H = \frac{\partial h}{\partial x}\Big|_{\mu},\quad S = H\Sigma H^\top + R,\quad
#   K = w\,\Sigma H^\top S^{-1},$$
# $$\mu' = \mu + K\,(z - h(\mu)),\qquad
#   \Sigma' = (I - KH)\,\Sigma\,(I - KH)^\top + K R K^\top \quad\text{(Joseph form)}.$$
#
# The Joseph form is exact for *any* gain, so $w = 1$ is the ordinary EKF, $w = 0$
# ignores the measurement, and everything in between stays a valid covariance. Because
# it is plain JAX, the update is differentiable in $w$ — that is what lets a goal on
# uncertainty pull on `p_visible`.
#
# Implement `weighted_update(mean, cov, z, h, R, w)` returning `(mean', cov')`. Use
# `jax.jacfwd` for $H$. Do not call `aicon_lite`.
#
# Two things to think about before you write it: why must the weight scale the *gain*
# (and not, say, the measurement noise `R`: what happens at `w = 0`?), and why is the
# short covariance form `(I − K H) Σ` not good enough once `w < 1`?
#
# **Grading.** Three groups of tests (linear, the switch, nonlinear), each a visible
# cell and a hidden cell, 12 points in all; a cell scores its points when it runs
# without error.

# %% nbgrader={"grade": false, "grade_id": "imports", "locked": true, "schema_version": 3, "solution": false, "task": false}
import jax
import jax.numpy as jnp
import numpy as np

# %% nbgrader={"grade": false, "grade_id": "solution", "locked": false, "schema_version": 3, "solution": true, "task": false}
def weighted_update(mean, cov, z, h, R, w=1.0):
    """Switching EKF update with likelihood weight w (Joseph form). Returns (mean, cov)."""
    ### BEGIN SOLUTION
    H = jax.jacfwd(h)(mean)
    S = H @ cov @ H.T + R
    K = w * cov @ H.T @ jnp.linalg.inv(S)
    IKH = jnp.eye(mean.shape[0]) - K @ H
    P = IKH @ cov @ IKH.T + K @ R @ K.T
    return mean + K @ (z - h(mean)), 0.5 * (P + P.T)
    ### END SOLUTION


# %% [markdown]
# ## Tests
# First against an exact linear Kalman filter written out by hand.

# %% nbgrader={"grade": true, "grade_id": "test_linear", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
mu, P = jnp.array([0.0, 1.0]), jnp.array([[2.0, 0.3], [0.3, 1.0]])
Hl, Rl, z = jnp.array([[1.0, 0.0]]), jnp.array([[0.5]]), jnp.array([1.0])
K = P @ Hl.T / (Hl @ P @ Hl.T + Rl)
m1, P1 = weighted_update(mu, P, z, lambda x: Hl @ x, Rl, 1.0)
np.testing.assert_allclose(m1, mu + K @ (z - Hl @ mu), rtol=1e-5)
np.testing.assert_allclose(P1, (jnp.eye(2) - K @ Hl) @ P, rtol=1e-5, atol=1e-6)

# %% nbgrader={"grade": true, "grade_id": "test_linear_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: random linear models against a Kalman filter
### BEGIN HIDDEN TESTS
from aicon_lite.core.estimators import Gaussian, kf_update
_rng = np.random.default_rng(4)
for _ in range(5):
    _A = _rng.normal(size=(3, 3))
    _P = jnp.asarray(_A @ _A.T + np.eye(3), jnp.float32)
    _H = jnp.asarray(_rng.normal(size=(2, 3)), jnp.float32)
    _R = jnp.asarray(np.diag(_rng.uniform(0.1, 1, 2)), jnp.float32)
    _m, _z = jnp.asarray(_rng.normal(size=3), jnp.float32), jnp.asarray(_rng.normal(size=2), jnp.float32)
    _ref = kf_update(Gaussian(_m, _P), _z, _H, _R)
    _got = weighted_update(_m, _P, _z, lambda x: _H @ x, _R, 1.0)
    np.testing.assert_allclose(_got[0], _ref.mean, rtol=1e-3, atol=1e-4)
    np.testing.assert_allclose(_got[1], _ref.cov, rtol=1e-3, atol=1e-4)
### END HIDDEN TESTS

# %% [markdown]
# The switch: weight 0 leaves the belief unchanged, and any weight keeps the
# covariance symmetric positive definite.

# %% nbgrader={"grade": true, "grade_id": "test_switch", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
m0, P0 = weighted_update(mu, P, z, lambda x: Hl @ x, Rl, 0.0)
np.testing.assert_allclose(m0, mu, atol=1e-7)
np.testing.assert_allclose(P0, P, atol=1e-7)
mh, Ph = weighted_update(mu, P, z, lambda x: Hl @ x, Rl, 0.5)
assert 0 < float(mh[0]) < float(m1[0]), "half weight should move the mean part of the way"

# %% nbgrader={"grade": true, "grade_id": "test_switch_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: intermediate weights keep the covariance symmetric positive definite, between prior and full update
### BEGIN HIDDEN TESTS
for _w in (0.1, 0.37, 0.9):
    _mw, _Pw = weighted_update(mu, P, z, lambda x: Hl @ x, Rl, _w)
    np.testing.assert_allclose(_Pw, _Pw.T, atol=1e-7)
    assert float(jnp.linalg.eigvalsh(_Pw).min()) > 0
    assert float(jnp.trace(P1)) < float(jnp.trace(_Pw)) < float(jnp.trace(P))
    _Kw = _w * K  # the weighted gain, with the Joseph form's exact covariance
    _IKH = jnp.eye(2) - _Kw @ Hl
    np.testing.assert_allclose(_Pw, _IKH @ P @ _IKH.T + _Kw @ Rl @ _Kw.T, rtol=1e-5, atol=1e-6)
### END HIDDEN TESTS

# %% [markdown]
# A nonlinear measurement: range and bearing to a landmark, compared with the
# library's `ekf_update` (only the hidden test imports it).

# %% nbgrader={"grade": true, "grade_id": "test_nonlinear", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
def range_bearing(x):
    d = jnp.array([4.0, 2.0]) - x[:2]
    return jnp.array([jnp.linalg.norm(d), jnp.arctan2(d[1], d[0])])


mu3, P3 = jnp.array([0.0, 0.0, 0.1]), jnp.diag(jnp.array([0.5, 0.5, 0.2]))
Rnl, znl = jnp.diag(jnp.array([0.1, 0.01])), jnp.array([4.3, 0.5])
mn, Pn = weighted_update(mu3, P3, znl, range_bearing, Rnl, 1.0)
assert float(jnp.trace(Pn)) < float(jnp.trace(P3))
np.testing.assert_allclose(Pn[2], P3[2], atol=1e-6)  # the third state is not observed and uncorrelated
# differentiable in the weight: more weight, less uncertainty
dtr = jax.grad(lambda w: jnp.trace(weighted_update(mu3, P3, znl, range_bearing, Rnl, w)[1]))(0.5)
assert float(dtr) < 0

# %% nbgrader={"grade": true, "grade_id": "test_nonlinear_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: against the library's EKF update at several weights, and its gradient in the weight
### BEGIN HIDDEN TESTS
from aicon_lite.core.estimators import Gaussian, ekf_update
for _w in (1.0, 0.6, 0.05):
    _ref = ekf_update(Gaussian(mu3, P3), znl, range_bearing, Rnl, weight=_w)
    _got = weighted_update(mu3, P3, znl, range_bearing, Rnl, _w)
    np.testing.assert_allclose(_got[0], _ref.mean, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(_got[1], _ref.cov, rtol=1e-4, atol=1e-5)
_dref = jax.grad(lambda w: jnp.trace(ekf_update(Gaussian(mu3, P3), znl, range_bearing, Rnl, weight=w).cov))(0.5)
np.testing.assert_allclose(dtr, _dref, rtol=1e-3)
_mu = jnp.array([0.8, -0.5, 0.1])  # away from the origin: the Jacobian must be taken at the mean
for _w in (1.0, 0.3):
    _ref = ekf_update(Gaussian(_mu, P3), znl, range_bearing, Rnl, weight=_w)
    _got = weighted_update(_mu, P3, znl, range_bearing, Rnl, _w)
    np.testing.assert_allclose(_got[0], _ref.mean, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(_got[1], _ref.cov, rtol=1e-4, atol=1e-5)
### END HIDDEN TESTS
