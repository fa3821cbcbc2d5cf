"""a5 · a logistic window with the same edge slope: right inside, but its tail (and gradient) vanishes
exponentially outside, and a window of half width 0 (the in-front factor) is only 1/2 in front of the camera.
Caught by test_window_hidden (values, the tail's slope far out), test_p_visible (0.5 on the optical axis) and
the cells after it."""

EXPECTED_SCORE = 1

# %% window
def soft_window(a, half, soft):
    return jax.nn.sigmoid(-4.0 * (jnp.abs(a) - half) / soft)
