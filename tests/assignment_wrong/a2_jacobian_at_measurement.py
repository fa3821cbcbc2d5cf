"""a2 · the Jacobian H taken at the wrong point (the origin instead of the mean).

Linear models do not notice (H is constant); a nonlinear measurement does.
"""

EXPECTED_SCORE = 10

# %% solution
def weighted_update(mean, cov, z, h, R, w=1.0):
    H = jax.jacfwd(h)(jnp.zeros_like(mean))
    S = H @ cov @ H.T + R
    K = w * cov @ H.T @ jnp.linalg.inv(S)
    IKH = jnp.eye(mean.shape[0]) - K @ H
    P = IKH @ cov @ IKH.T + K @ R @ K.T
    return mean + K @ (z - h(mean)), 0.5 * (P + P.T)
