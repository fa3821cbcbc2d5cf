"""a1 · no random tie-break: always the first of the tied candidates (plain argmax)."""

EXPECTED_SCORE = 8

# %% solution
def _pick(scores, key, rtol=1e-6):
    return int(jnp.argmax(scores))
