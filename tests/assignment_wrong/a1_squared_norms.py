"""a1 · candidate norms without the square root (squared norms: same ranking, wrong values)."""

EXPECTED_SCORE = 12

# %% solution
def candidate_norms(grads, group_ids, n_groups):
    return (grads ** 2) @ jax.nn.one_hot(group_ids, n_groups)
