"""a3 · eq. (5) summed over the wrong index: the blocks X stands on (rows) instead of the blocks on X."""

EXPECTED_SCORE = 2

# %% part_a
def clear(o):
    return 1.0 - o.sum(axis=1) / o.shape[0]
