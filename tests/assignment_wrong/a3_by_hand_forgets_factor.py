"""a3 · the hand-derived stack gradient forgets dg/do's factor 2 (1 - o): only the clear factors."""

EXPECTED_SCORE = 14

# %% part_b
def stack_gradient_by_hand(o, goal):
    c = clear(o)
    return -goal * c[:, None] * c[None, :]
