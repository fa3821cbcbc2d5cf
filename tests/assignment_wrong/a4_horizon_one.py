"""a4 · the right network unrolled over one tick only: at rest the subgoal carries the factor v = 0."""

EXPECTED_SCORE = 5

# %% solution
_build_two_ticks = build_network


def build_network(horizon=1):
    return _build_two_ticks(horizon=horizon)
