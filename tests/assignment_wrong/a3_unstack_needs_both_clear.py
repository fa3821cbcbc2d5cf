"""a3 · eq. (6) with the unstack term gated by both clears, c(X) c(Y), like the stack term."""

EXPECTED_SCORE = 10

# %% part_a
def on_update(o_prev, c_prev, a_stack, a_unstack):
    cc = c_prev[:, None] * c_prev[None, :]
    return o_prev + cc * a_stack - cc * a_unstack
