"""a3 · second tick with every action at 1 instead of the nominal actions.

Then do(X,Y)/dc(X) = c(Y) - 1, which is zero for a clear destination: the unstack
path of eq. (8) dies.
"""

EXPECTED_SCORE = 10

# %% part_c
def two_tick_cost(o, a_stack, a_unstack, goal):
    o1 = on_update(o, clear(o), a_stack, a_unstack)
    ones = jnp.ones_like(o)
    return goal_cost(on_update(o1, clear(o1), ones, ones), goal)
