"""a2 · the short covariance form (I - wKH) Σ instead of the Joseph form.

Exact only for the optimal gain (w = 1); for w < 1 it removes too much covariance.
"""

EXPECTED_SCORE = 8

# %% solution
def weighted_update(mean, cov, z, h, R, w=1.0):
    H = jax.jacfwd(h)(mean)
    K = w * cov @ H.T @ jnp.linalg.inv(H @ cov @ H.T + R)
    return mean + K @ (z - h(mean)), (jnp.eye(mean.shape[0]) - K @ H) @ cov
