"""a1 · two-stage selection: first the steepest path (norm over all entries), then its steepest group.

Eq. (4) picks the steepest (path, group) *pair*; a path with a large total norm spread
over several groups can lose to a path that is steep in one group.
"""

EXPECTED_SCORE = 12

# %% solution
def steepest(grads, enabled, group_ids, n_groups, key):
    total = jnp.where(enabled, jnp.linalg.norm(grads, axis=1), -1.0)
    path = _pick(total, key)
    return path, _pick(candidate_norms(grads[path][None], group_ids, n_groups)[0], key)
