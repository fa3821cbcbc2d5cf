"""a5 · only the horizontal angle: a handle above or below the image counts as in view. Caught by
test_p_visible_hidden (values, out of view vertically), test_gradient_hidden (no gradient for a handle above
or below) and test_network_hidden (no visibility path for a handle above)."""

EXPECTED_SCORE = 6

# %% p_visible
def p_visible(x_drawer, x_ee, calib, par=DEFAULT):
    ax, _, z = G.centre_angles(x_drawer, x_ee, calib)
    tx, _, _ = G.image_bounds(calib)
    front = soft_window(jax.nn.relu(par.front_min - z), 0.0, 0.03)
    return front * soft_window(ax, par.vis_margin * jnp.arctan(tx), par.vis_soft)
