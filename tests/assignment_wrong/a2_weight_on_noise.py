"""a2 · the weight inflates the measurement noise (R / w) instead of scaling the gain.

A common way to "trust a measurement less", but at w = 0 it divides by zero, and for
0 < w < 1 it is a different update from the weighted gain.
"""

EXPECTED_SCORE = 6

# %% solution
def weighted_update(mean, cov, z, h, R, w=1.0):
    H = jax.jacfwd(h)(mean)
    K = cov @ H.T @ jnp.linalg.inv(H @ cov @ H.T + R / w)
    IKH = jnp.eye(mean.shape[0]) - K @ H
    return mean + K @ (z - h(mean)), IKH @ cov @ IKH.T + K @ (R / w) @ K.T
