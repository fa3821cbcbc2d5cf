"""a3 · the unstack gradient through one tick only: clear(X) changes too late to matter, so it is zero."""

EXPECTED_SCORE = 12

# %% part_c
def unstack_gradient(o, goal):
    zero = jnp.zeros_like(o)
    return jax.grad(lambda u: goal_cost(on_update(o, clear(o), zero, u), goal))(zero)
