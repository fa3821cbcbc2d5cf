"""a5 · the angles in the hand's (TCP) frame instead of the camera's: the camera's offset and tilt are
ignored, so the window sits in the wrong place. Caught by test_p_visible_hidden (values against the reference
at random poses, symmetry about the optical axis), test_gradient_hidden (from a rotated EE pose the gradient
nearly vanishes for a handle 1.2 rad off the camera's axis) and test_network_hidden (a handle in view of the
camera lies outside the misplaced window: the visibility path is not zero there)."""

EXPECTED_SCORE = 6

# %% p_visible
def p_visible(x_drawer, x_ee, calib, par=DEFAULT):
    p, R = G.ee_pose(x_ee, calib)
    v = R.T @ (x_drawer - p)
    z = jnp.maximum(v[2], 1e-3)
    ax, ay = jnp.arctan2(v[0], z), jnp.arctan2(v[1], z)
    tx, ty, _ = G.image_bounds(calib)
    front = soft_window(jax.nn.relu(par.front_min - v[2]), 0.0, 0.03)
    return front * soft_window(ax, par.vis_margin * jnp.arctan(tx), par.vis_soft) * \
        soft_window(ay, par.vis_margin * jnp.arctan(ty), par.vis_soft)
