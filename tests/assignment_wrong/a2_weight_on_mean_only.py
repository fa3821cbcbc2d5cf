"""a2 · the weight scales only the mean's correction; the covariance gets the full update."""

EXPECTED_SCORE = 4

# %% solution
def weighted_update(mean, cov, z, h, R, w=1.0):
    H = jax.jacfwd(h)(mean)
    K = cov @ H.T @ jnp.linalg.inv(H @ cov @ H.T + R)
    IKH = jnp.eye(mean.shape[0]) - K @ H
    return mean + w * K @ (z - h(mean)), IKH @ cov @ IKH.T + K @ R @ K.T
