"""a1 · tolerance too loose: anything within 1e-3 of the maximum counts as a tie."""

EXPECTED_SCORE = 12

# %% solution
def _pick(scores, key, rtol=1e-6):
    best = jnp.max(scores)
    tie = scores >= best - 1e-3 * jnp.abs(best)
    return int(jnp.argmax(jnp.where(tie, jax.random.uniform(key, scores.shape), -1.0)))
