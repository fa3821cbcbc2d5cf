"""a5 · the in-front factor forgotten: a handle right behind the camera has both angles 0 (the depth is clamped
to 1 mm) and counts as in view. Caught by test_p_visible_hidden (values against the reference, and behind the
camera) and test_network_hidden: in the closed loop from 1.3 rad off the axis the camera moves past the handle,
which ends up behind it, and nothing pulls it back in front."""

EXPECTED_SCORE = 8

# %% p_visible
def p_visible(x_drawer, x_ee, calib, par=DEFAULT):
    ax, ay, _ = G.centre_angles(x_drawer, x_ee, calib)
    tx, ty, _ = G.image_bounds(calib)
    return soft_window(ax, par.vis_margin * jnp.arctan(tx), par.vis_soft) * \
        soft_window(ay, par.vis_margin * jnp.arctan(ty), par.vis_soft)
