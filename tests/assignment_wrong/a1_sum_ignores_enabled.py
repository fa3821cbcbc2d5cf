"""a1 · the sum ablation adds every path, also the disabled ones (passive interconnections)."""

EXPECTED_SCORE = 12

# %% solution
def sum_ablation(grads, enabled, group_ids, n_groups, key):
    total = grads.sum(axis=0)
    group = _pick(candidate_norms(total[None], group_ids, n_groups)[0], key)
    return jnp.where(group_ids == group, total, 0.0), group
