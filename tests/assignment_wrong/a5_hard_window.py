"""a5 · a hard window (1 inside, 0 outside): out of view p_visible and its gradient are exactly zero, so the
visibility path carries nothing. Caught by every cell that looks outside the window: test_window (0 outside),
test_window_hidden, test_p_visible, test_p_visible_hidden, test_gradient(_hidden), test_network(_hidden)."""

EXPECTED_SCORE = 0

# %% window
def soft_window(a, half, soft):
    return jnp.where(jnp.abs(a) <= half, 1.0, 0.0)
