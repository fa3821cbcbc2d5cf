"""a1 · ties by exact equality: ignores the stated relative tolerance 1e-6.

Norms that are equal in exact arithmetic but differ in the last float32 bits (or
differ by less than 1e-6 relative) are not treated as ties, so only the first is
ever chosen.
"""

EXPECTED_SCORE = 10

# %% solution
def _pick(scores, key, rtol=1e-6):
    best = jnp.max(scores)
    tie = scores == best
    return int(jnp.argmax(jnp.where(tie, jax.random.uniform(key, scores.shape), -1.0)))
