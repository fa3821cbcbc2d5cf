"""Small dense matrices (2x2, 3x3) in closed form, for estimators inside differentiated ticks.

On a CPU, ``jnp.linalg.inv`` / ``solve`` / ``det`` / ``cholesky`` call LAPACK once per
matrix; under ``jacfwd`` (one tangent per input dimension) and ``vmap`` those calls
multiply, and each costs far more than the arithmetic of a 3x3 matrix. The adjugate
formulas below are plain element-wise JAX: they fuse and vectorise, and their
derivatives are the derivatives of polynomials.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

Array = jax.Array


def det2(A: Array) -> Array:
    return A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]


def inv2(A: Array) -> Array:
    """Inverse of a 2x2 matrix."""
    adj = jnp.array([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]])
    return adj / det2(A)


def _cof3(A: Array) -> Array:
    """Cofactor matrix of a 3x3 matrix (``adj(A) = cof(A)^T``)."""
    a, b, c = A[0]
    d, e, f = A[1]
    g, h, i = A[2]
    return jnp.array([[e * i - f * h, f * g - d * i, d * h - e * g],
                      [c * h - b * i, a * i - c * g, b * g - a * h],
                      [b * f - c * e, c * d - a * f, a * e - b * d]])


def det3(A: Array) -> Array:
    return A[0] @ _cof3(A)[0]


def inv3(A: Array) -> Array:
    """Inverse of a 3x3 matrix (adjugate over determinant)."""
    C = _cof3(A)
    return C.T / (A[0] @ C[0])


def inv(A: Array) -> Array:
    """Inverse of a 1x1, 2x2 or 3x3 matrix in closed form (larger: ``jnp.linalg.inv``)."""
    n = A.shape[-1]
    if n == 1:
        return 1.0 / A
    if n == 2:
        return inv2(A)
    if n == 3:
        return inv3(A)
    return jnp.linalg.inv(A)


def det(A: Array) -> Array:
    n = A.shape[-1]
    if n == 1:
        return A[0, 0]
    if n == 2:
        return det2(A)
    if n == 3:
        return det3(A)
    return jnp.linalg.det(A)


def solve(A: Array, B: Array) -> Array:
    """``A^-1 B`` for a small ``A`` (closed-form inverse)."""
    return inv(A) @ B


def log_normal(nu: Array, S: Array) -> Array:
    """``log N(nu; 0, S)`` for a small covariance ``S``."""
    return -0.5 * (nu @ solve(S, nu)) - 0.5 * jnp.log(det(S)) - 0.5 * nu.shape[0] * jnp.log(2 * jnp.pi)
