"""Smoke tests of the Blocks World drawing helpers (headless backend)."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from aicon_lite.blocksworld.draw import draw_plan, draw_problem, draw_state  # noqa: E402
from aicon_lite.blocksworld.optimal import optimal_plan  # noqa: E402


def test_draw_state_and_problem():
    ax = draw_state(np.array([-1, 0, -1]), title="s", highlight={1})
    assert len(ax.patches) == 3 and ax.get_title() == "s"
    fig, (a0, a1) = draw_problem([-1, 0, -1], [-2, 2, -1])
    assert a1.get_title() == "goal (partial)" and len(a1.patches) == 3
    plt.close("all")


def test_draw_plan_strip():
    ini, goal = np.array([-1, 0, 1, -1]), np.array([3, 2, -1, -1])
    plan = optimal_plan(ini, goal)
    fig = draw_plan(ini, plan, goal)
    assert len(fig.axes) == len(plan) + 2
    fig = draw_plan(ini, plan, max_frames=2)
    assert len(fig.axes) == 2
    plt.close("all")


def test_block_colours_follow_colour_letters():
    """Labels that name colours (the paper's fig. 2) colour the blocks; other labels keep the index colours."""
    from matplotlib.colors import to_rgb

    from aicon_lite.blocksworld.draw import LETTER_COLORS, colors_for

    ax = draw_state(np.array([-1, 0, -1]), labels=["R", "G", "B"])
    faces = [to_rgb(p.get_facecolor()) for p in ax.patches]
    assert faces == [to_rgb(LETTER_COLORS[k]) for k in "RGB"]
    red, green, blue = (to_rgb(LETTER_COLORS[k]) for k in "RGB")
    assert red[0] > max(red[1:]) and green[1] > max(green[0], green[2]) and blue[2] > max(blue[:2])
    mixed = [to_rgb(c) for c in colors_for(["A", "B", "C"], 3)]  # not all colour letters: by index
    assert mixed == [to_rgb(c) for c in colors_for(None, 3)] and len(set(mixed)) == 3
    plt.close("all")
