"""Robust Gaussian updates of the drawer's estimators (eq. 1 as Bayesian filters).

Every piece of evidence enters as a likelihood, and every belief may be wrong: each robust
update is a two-component Gaussian sum -- "the belief is right" (the usual update) and
"the handle is somewhere else" (the same belief widened by ``outlier_std``) -- weighted by
how well each explains the evidence, then collapsed to one Gaussian by moment matching
(as an interacting-multiple-model filter collapses its modes). The weight of the second
component is the *evidence against* the belief: its posterior probability above its prior
(:func:`contradiction`), so evidence that does not discriminate leaves the belief as it is,
and a confident belief that the evidence contradicts loses its confidence instead of
locking in. The widened belief is what makes the information paths of the decision
(viewpoint change, visibility) worth taking again.

* :func:`iekf_update`: weighted, iterated EKF update; its innovation is scaled by ``estimating``
  (0 in decisions: the predicted measurement, so the mean is untouched while the
  covariance shrinks as the measurement model at the candidate pose says).
* :func:`robust_update`: :func:`iekf_update` inside the mixture (measurements that may
  contradict the belief: a moved cabinet, a wrong prior).
* :func:`condition`: a belief times an arbitrary likelihood ``L(x)`` (negative evidence:
  not detected, closed on nothing, blocked by contact), by Gauss-Hermite moment matching,
  inside the same mixture.
* :func:`information_increment` / :func:`fuse_increment`: what one filter learned in a tick,
  passed on to another without counting it twice (the joint estimator listens to the
  handle estimator this way).
"""
from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from ...core import Gaussian
from ...core import linalg as L

Array = jax.Array


def symmetrize(P: Array) -> Array:
    return 0.5 * (P + P.T)


def floor_diag(P: Array, var_min: float) -> Array:
    """``P`` with every variance raised to at least ``var_min`` (differentiable; for decisions)."""
    return P + jnp.diag(jax.nn.relu(var_min - jnp.diag(P)))


def floor_eig(P: Array, var_min: float) -> Array:
    """``P`` with every eigenvalue raised to at least ``var_min`` (estimation ticks): a covariance
    that a sequence of updates made (nearly) singular in some direction stays invertible."""
    w, V = jnp.linalg.eigh(symmetrize(P))
    return symmetrize((V * jnp.maximum(w, var_min)) @ V.T)


def iekf_update(g: Gaussian, z: Array, h: Callable[[Array], Array], R: Array, weight, estimating: bool = True,
                iters: int = 2) -> Gaussian:
    """Weighted iterated EKF update (Gauss-Newton on ``h``), Joseph-form covariance.

    Args:
        g: prior ``N(x, P)``, x (n,), P (n, n).
        z: measurement (m,); h: measurement model (n,) -> (m,); R: noise (m, m).
        weight: scales the gain (0: no update; the switching weight of eq. 2).
        estimating: ``True`` in estimation ticks; ``False`` in decisions (the measurement is the
            predicted one: the mean stays, the covariance shrinks as the model at the mean says).
    """
    x, P = g
    xi = x
    for _ in range(iters if estimating else 1):
        H = jax.jacfwd(h)(xi)
        S = H @ P @ H.T + R
        K = weight * L.solve(S, H @ P).T
        if estimating:
            xi = x + K @ (z - h(xi) - H @ (x - xi))
    IKH = jnp.eye(x.shape[0], dtype=P.dtype) - K @ H
    return Gaussian(xi, symmetrize(IKH @ P @ IKH.T + K @ R @ K.T))


def contradiction(log_bf: Array, prior: float) -> Array:
    """How much the evidence says "the belief is wrong": ``max(0, p_out - d) / (1 - d)``.

    ``p_out = d BF / (d BF + 1 - d)`` is the posterior probability of the widened component
    for the Bayes factor ``BF = exp(log_bf)`` (widened over current belief) and its prior
    ``d``. Its excess over ``d`` is used, so that a neutral observation (``BF = 1``) never
    widens the belief: the outlier hypothesis is a test, not a process noise.
    """
    p_out = jax.nn.sigmoid(jnp.log(prior) - jnp.log1p(-prior) + log_bf)
    return jax.nn.relu(p_out - prior) / (1.0 - prior)


def collapse(w_a: Array, a: Gaussian, b: Gaussian) -> Gaussian:
    """Moment-matched single Gaussian of the mixture ``w_a N(a) + (1 - w_a) N(b)``."""
    m = w_a * a.mean + (1.0 - w_a) * b.mean
    da, db = a.mean - m, b.mean - m
    P = w_a * (a.cov + jnp.outer(da, da)) + (1.0 - w_a) * (b.cov + jnp.outer(db, db))
    return Gaussian(m, symmetrize(P))


def widen(g: Gaussian, std: float) -> Gaussian:
    """The belief "somewhere around here": the covariance plus ``std^2`` in every direction."""
    return Gaussian(g.mean, g.cov + std * std * jnp.eye(g.mean.shape[0], dtype=g.cov.dtype))


def robust_update(g: Gaussian, z: Array, h: Callable[[Array], Array], R: Array, weight, estimating: bool,
                  outlier_prior: float, outlier_std: float, iters: int = 2) -> Gaussian:
    """:func:`iekf_update` of a belief that may be wrong (estimation ticks; plain in decisions).

    The Bayes factor of "the belief is wrong" is ``N(nu; 0, S_out) / N(nu; 0, S)`` with the
    innovation ``nu = z - h(x)``, ``S = H P H' + R`` and ``S_out`` the same for the widened
    belief; its :func:`contradiction` (times ``weight``: nothing measured, nothing
    contradicted) weights the updated widened component in the collapse.
    """
    inlier = iekf_update(g, z, h, R, weight, estimating, iters)
    if not estimating:
        return inlier
    wide = widen(g, outlier_std)
    out = iekf_update(wide, z, h, R, weight, estimating, iters)
    H = jax.jacfwd(h)(g.mean)
    nu = z - h(g.mean)
    l_in = L.log_normal(nu, H @ g.cov @ H.T + R)
    l_out = L.log_normal(nu, H @ wide.cov @ H.T + R)
    return collapse(1.0 - weight * contradiction(l_out - l_in, outlier_prior), inlier, out)


_GH = np.polynomial.hermite.hermgauss(5)


def _gh_points(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Standard-normal Gauss-Hermite nodes (P, n) and weights (P,), 5 per dimension."""
    x, w = _GH
    x, w = x * np.sqrt(2.0), w / np.sqrt(np.pi)
    grids = np.meshgrid(*([x] * n), indexing="ij")
    wgrid = np.prod(np.meshgrid(*([w] * n), indexing="ij"), axis=0)
    return np.stack([g.ravel() for g in grids], axis=1).astype(np.float32), wgrid.ravel().astype(np.float32)


_NODES3, _W3 = _gh_points(3)


def _moments(g: Gaussian, likelihood: Callable[[Array], Array]) -> tuple[Array, Gaussian]:
    """``E_g[L]`` and the moments of ``g(x) L(x) / E_g[L]`` (Gauss-Hermite, 125 nodes in 3-D)."""
    C = jnp.linalg.cholesky(g.cov + 1e-12 * jnp.eye(3, dtype=g.cov.dtype))
    X = g.mean + jnp.asarray(_NODES3) @ C.T
    wl = jnp.asarray(_W3) * jax.vmap(likelihood)(X)
    Z = jnp.sum(wl)
    wn = wl / jnp.maximum(Z, 1e-30)
    m = wn @ X
    D = X - m
    return Z, Gaussian(m, symmetrize((D * wn[:, None]).T @ D))


def condition(g: Gaussian, likelihood: Callable[[Array], Array], outlier_prior: float,
              outlier_std: float) -> Gaussian:
    """The belief ``g`` (3-D) times a likelihood ``L(x)`` in [0, 1], inside the outlier mixture.

    ``L`` is the probability of what was sensed if the handle were at ``x`` (e.g. "not
    detected": ``1 - P(detect | x)``). Moments of both mixture components come from
    Gauss-Hermite quadrature; the Bayes factor ``E_wide[L] / E_g[L]`` gives the widened
    component's weight (:func:`contradiction`). So an observation that the belief makes
    unlikely (``E_g[L]`` small) moves the belief's mass to where the observation is likely
    *and* widens it. ``L = 1`` everywhere leaves ``g``.
    """
    Z_in, inlier = _moments(g, likelihood)
    Z_out, out = _moments(widen(g, outlier_std), likelihood)
    log_bf = jnp.log(jnp.maximum(Z_out, 1e-30)) - jnp.log(jnp.maximum(Z_in, 1e-30))
    return collapse(1.0 - contradiction(log_bf, outlier_prior), inlier, out)


def information_increment(pred: Gaussian, post: Gaussian, split: bool = True) -> tuple[Array, Array]:
    """What a filter learned between its prediction ``pred`` and its posterior ``post`` (n-D).

    In information form the update is ``dI = P_post^-1 - P_pred^-1`` and
    ``di = P_post^-1 x_post - P_pred^-1 x_pred``. With ``split`` only the gain of
    information is kept: the positive part ``dI+`` of ``dI``, with ``di`` projected onto its
    subspace; where the filter widened its belief (the evidence contradicted it) the
    receiving filter runs its own test (:func:`robust_fuse_increment`). Without (a decision:
    a predicted update only gains) ``dI`` is returned whole. Returns ``(dI+, P+ di)``.
    """
    Ipost, Ipred = L.inv(post.cov), L.inv(pred.cov)
    # written as differences of covariances and means, not of large inverses (float32):
    # P_post^-1 - P_pred^-1 = P_post^-1 (P_pred - P_post) P_pred^-1
    dI = symmetrize(Ipost @ (pred.cov - post.cov) @ Ipred)
    di = Ipost @ (post.mean - pred.mean) + dI @ pred.mean
    if not split:
        return dI, di
    lam, V = jnp.linalg.eigh(dI)
    pos = (lam > 0).astype(dI.dtype)
    return (V * (lam * pos)) @ V.T, ((V * pos) @ V.T) @ di


def fuse_increment(g: Gaussian, h: Callable[[Array], Array], gain: Array, di: Array, y_post: Array,
                   hold_mean: bool = False) -> Gaussian:
    """Update ``g`` (k-D) with information ``(gain, di)`` learned about ``y = h(x)`` by another filter.

    The other filter's update is the likelihood ``exp(-y' gain y / 2 + di' y)`` of ``y``;
    linearised at the mean, ``Y' = P^-1 + H' gain H`` and the mean moves by
    ``Y'^-1 H' (di - gain h(x))``. Each piece of information reaches ``g`` once, in the
    tick it was learned (feeding the other filter's whole estimate every tick would count
    it again and again).

    ``hold_mean`` (``True`` in decisions): the mean's gain is held fixed
    under differentiation. In a decision the other filter's update has no innovation
    (``y_post`` is its predicted mean), so ``di - gain h = gain (y_post - h)``; the
    expected posterior mean does not depend on how informative a measurement will be,
    so only the covariance may carry that dependence.
    """
    x, P = g
    H = jax.jacfwd(h)(x)
    # (P^-1 + H' M H)^-1 = P - P H' (I + M H P H')^-1 M H P: one inverse of the size of y,
    # also for a singular M (a bearing gains no information along its ray)
    PH = P @ H.T
    K = PH @ L.solve(jnp.eye(gain.shape[0], dtype=P.dtype) + gain @ H @ PH, gain)
    Pn = symmetrize(P - K @ PH.T)
    if hold_mean:
        return Gaussian(x + jax.lax.stop_gradient(K) @ (y_post - h(x)), Pn)
    # the mean: Pn H' (di - M h) = K (M^-1 di - h) in the range of M, written without M^-1
    return Gaussian(x + Pn @ H.T @ (di - gain @ h(x)), Pn)


def robust_fuse_increment(g: Gaussian, h: Callable[[Array], Array], gain: Array, di: Array, y_post: Array,
                          cov_post: Array, wide: Array, outlier_prior: float) -> Gaussian:
    """:func:`fuse_increment` inside the outlier mixture (estimation ticks).

    The other filter's posterior ``N(y_post, cov_post)`` is compared with what ``g`` predicts
    for it, ``N(h(x), H P H')``; the alternative is ``g`` with ``wide`` (k, k) added to its
    covariance (the parts of ``g`` that may have changed unnoticed, e.g. a moved cabinet).
    Both are fused and collapsed by the :func:`contradiction` of their Bayes factor.
    """
    x, P = g
    H = jax.jacfwd(h)(x)
    nu = y_post - h(x)
    l_in = L.log_normal(nu, cov_post + H @ P @ H.T)
    l_out = L.log_normal(nu, cov_post + H @ (P + wide) @ H.T)
    inlier = fuse_increment(g, h, gain, di, y_post)
    out = fuse_increment(Gaussian(x, P + wide), h, gain, di, y_post)
    return collapse(1.0 - contradiction(l_out - l_in, outlier_prior), inlier, out)
