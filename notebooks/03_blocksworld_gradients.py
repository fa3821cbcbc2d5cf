# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 03 · Blocks World gradients step by step (paper fig. 2a)
#
# *Paper §IV-A/B, eqs. (5)–(8).* Blocks World as an AICON network: the likelihoods
# `on(X, Y)` (block X directly on Y, the table is column `n`) and `clear(X)`, updated
# from the action signals `a_stack(X, Y)` (put X on Y) and `a_unstack(X, Y)` (take X
# off Y). The goal is `g = Σ pull · (1 − on)` over the goal relations. There is no
# planner: every move is the one whose **steepest path gradient** is largest.
#
# **What you learn.** How Blocks World becomes an AICON network; which of its four
# paths are the paper's eqs. (7) and (8); how the unstack path (eq. 8) produces the
# subgoals "clear R" and "clear O" without a planner; how to read one step's gradients
# as heatmaps; and the two places where this implementation departs from the printed
# equations, and why.
#
# **What you need.** `01` (paths, steepest selection) and `02` (declaring a network,
# regime inputs, nominal second-tick actions).
#
# The example is the paper's fig. 2a: three towers, and the only goal is
# *R on O* (`o(R, O)`). Everything else is "don't care". The paper's figure
# takes B and G off R (subgoal `c(R)`), then C off O (subgoal `c(O)`), then puts R on
# O; the solver below makes exactly these moves. Each block's letter names its colour
# (R red, G green, B blue, O orange, C cyan, Or a second, darker orange, M magenta,
# T teal); the paper's figure draws the goal block O in yellow.

# %%
import matplotlib.pyplot as plt
import numpy as np

from aicon_lite.blocksworld.draw import draw_state
from aicon_lite.blocksworld.explain import (draw_path_network, draw_plan_paths, draw_step_gradients,
                                            step_gradients, trace)
from aicon_lite.blocksworld.model import clear_of, on_matrix
from aicon_lite.blocksworld.optimal import optimal_length
from aicon_lite.blocksworld.solver import _network
from aicon_lite.blocksworld.state import FREE, from_towers
from aicon_lite.widgets import table

NAMES = "R G B O C Or M T".split()  # the letters name the colours the blocks are drawn in
R, G, B, O, C, Or, M, T = range(8)
start = from_towers([[R, G, B], [O, C], [Or, M, T]], 8)
goal = np.full(8, FREE)
goal[R] = O  # the only goal relation: R on O

ax = draw_state(start, labels=NAMES, title="fig. 2a start; goal: R on O")
plt.show()

# %% [markdown]
# ## The network
#
# One component (`on`, eq. 6) and two connections (`above`, `clear`, eq. 5). `on`
# reads the previous tick's `on` and `clear` (curved edges) and the actions; `clear`
# is its **regime input** (dash-dotted): how much an action changes `on(X, Y)`
# depends on whether X and Y are clear. Unrolled over two ticks there are four
# paths from an action to the goal:

# %% tags=["nbval-check-output"]
net = _network(8)
for k, label in enumerate(net.path_labels()):
    print(k, label)

# %%
fig, axes = plt.subplots(1, 2, figsize=(13, 3.6))
draw_path_network(8, 0, ax=axes[0], title="path 0: stack (eq. 7)")
draw_path_network(8, 3, ax=axes[1], title="path 3: unstack via clear (eq. 8)")
plt.show()

# %% [markdown]
# **Eq. (7)**, the stack gradient, is path 0: `a_stack(X, Y)` raises `on(X, Y)`,
# which the goal wants. **Eq. (8)**, the unstack gradient, is path 3: taking Z off X
# lowers `on(Z, X)`, so fewer blocks are `above` X, so `clear(X)` rises, so in the
# next tick stacking X where the goal wants it works better. Neither is written by
# hand — both come out of differentiating the network along its paths.
#
# ## Two changes to the printed equations
#
# *Eq. (5) as printed*, `c(X) = 1 − (1/|B|) Σ_Y o(Y, X)`, makes a covered block
# `1 − 1/n` clear — almost 1 — so an infeasible stack (onto a covered block) pulls
# nearly as hard as a feasible one. A hard 0/1 clear instead kills the unstack path
# whenever the block to clear sits under *more than one* block. We use
#
# $$c(X) = \bigl(1 + \mathrm{above}(X)\bigr)^{-2}, \qquad
#   \mathrm{above}(X) = \sum_Y o(Y, X)\,\bigl(1 + \mathrm{above}(Y)\bigr),$$
#
# so a block under k others is `1/(1+k)²` clear: infeasible moves are scaled down by
# at least 4, and the "clear X" gradient reaches the top block of X's tower (here B,
# two blocks above R).
#
# *Nominal second-tick actions.* Eq. (8) needs two ticks, so the Jacobians of the
# second tick are taken at nominal action values. At `a_stack = a_unstack = 1` the
# factor `∂o/∂c(X) = c(Y) − 1` is ≈ 0 and the unstack path dies. So the second
# tick's stack signal is 1 only for pairs not yet stacked, and its unstack signal 1
# only for stacked pairs the goal does not hold (`model.nominal_stack`,
# `model.nominal_unstack`).
#
# ## The goal's second half: R leaves the table
#
# A block stands on exactly one thing, so `R on O` also means "R no longer on its
# current support" — here the table. The interconnected goal (`goals` module) gives
# that relation a negative weight, `pull(R, table) = −0.6 · w · c(O)` (w = 2 is the
# weight of `R on O`; `c(O)` is read from the state). It matters for the *order* of
# the subgoals. In eq. (6) the stack term `c(X) c(Y) a_stack` treats the mover R and
# the destination O alike, so on its own "clear R" scores `w c(O) |c′(R)|` and
# "clear O" `w c(R) |c′(O)|`: with O under one block and R under two, C off O would
# win (`1/18` against `1/27`). Only the unstack term `− c(X) a_unstack` depends on the
# mover's clear alone, and the leave half acts through it — eq. (8) exactly as
# printed, with `∂o(R, table)/∂c(R) = −1`. "Clear R" then scores `1.6 · w c(O) |c′(R)|
# = 0.059`, a little more than "clear O" (`0.056`): B comes off first, as in the figure.
#
# Does fig. 2a depend on this weight? Its *order* does: without the leave half the
# solver makes the same four moves in the order C, B, G, then R → O (the shallower
# tower is cleared first). The number of moves, four and optimal, does not.

# %% tags=["nbval-check-output"]
s = step_gradients(start, goal)
c = np.asarray(clear_of(on_matrix(start)))
print("c(X) at the start:", "  ".join(f"{b} {c[k]:.3f}" for k, b in enumerate(NAMES)))
print("winning move:", NAMES[s.move[0]], "->", "table" if s.move[1] < 0 else NAMES[s.move[1]],
      "| path:", s.labels[s.path])
print("goal weights of R: R on O", s.pull[R, O], "| R on table", round(float(s.pull[R, 8]), 3))
print(f"unstack via clear: B off G (clear R) {s.descent[3, 1, B, G]:.4f} | C off O (clear O) {s.descent[3, 1, C, O]:.4f}")

# %% [markdown]
# ## The gradient matrices of the first step
#
# Each heatmap is one path's `−∂g/∂a` (blue: this move lowers the goal). Rows are the
# moved block X, columns the block Y it goes onto / comes off (last column: table).
# Black squares are the moves the world allows now; the star is the winner.

# %%
fig = draw_step_gradients(s, NAMES)
plt.show()

# %% [markdown]
# Reading the four panels:
#
# - **stack (eq. 7)**: only `R on O` is wanted, but R is covered by G and B and O by
#   C, so `c(R) c(O) = 1/9 · 1/4` — a small, infeasible pull (no black square).
# - **stack via clear**: stacking anything onto a block covers it, and covered blocks
#   cannot move or receive R next tick: all red, never a descent direction here.
# - **unstack direct**: the leave half pulls R off the table — not a move the world
#   has (there is no black square); nothing useful.
# - **unstack via clear (eq. 8)**: taking C off O or B off G raises `clear(O)` or
#   `clear(R)`. `clear(R)` counts for both halves of the goal (R on O, R off the
#   table), `clear(O)` only for the first, so B off G wins although R is the more
#   covered block.
#
# ## The moves
#
# Each move: sense the world, recompute the gradients, execute the steepest move.

# %% tags=["nbval-check-output"]
plan, reason, moves = trace(start, goal)
print(reason, "in", len(plan), "moves; optimal:", optimal_length(start, goal))
print("the same moves at seeds 0-9:", all(trace(start, goal, seed=k)[0] == plan for k in range(10)))

# %%
table(["move", "block", "onto", "winning path", "score"],
      [(m.step, NAMES[m.move[0]], "table" if m.move[1] < 0 else NAMES[m.move[1]], m.path_name, f"{m.score:.4f}")
       for m in moves])

# %%
fig = draw_plan_paths(start, moves, None, NAMES, title="fig. 2a regenerated: each move and the path that won it")
plt.show()

# %% [markdown]
# The orange-red/magenta/teal tower is never touched: no path of the goal leads
# through it. Three moves come from the unstack path (subgoals "clear R" twice, then
# "clear O"), the last from the stack path — the paper's fig. 2a move for move. The
# winning path per move, on the network:

# %%
fig, axes = plt.subplots(1, len(moves), figsize=(4.2 * len(moves), 2.6))
for ax, m in zip(axes, moves):
    draw_path_network(8, m.path, ax=ax, title=f"{m.step}: {NAMES[m.move[0]]} → "
                      f"{'table' if m.move[1] < 0 else NAMES[m.move[1]]}")
plt.show()

# %% [markdown]
# ## After the first move
#
# With B on the table, R and O are each under one block. The stack pull on `R on O`
# grows (`c(R)` rose from 1/9 to 1/4), and of the two unstack moves G off R now wins
# clearly (0.2 against 0.125 for C off O): at equal depth only the leave half decides.

# %%
fig = draw_step_gradients(step_gradients(moves[1].before, goal), NAMES)
plt.show()

# %% [markdown]
# ## Exercises
#
# 1. **A taller tower.** Put a fourth block on R: `from_towers([[R, G, B, Or], [O, C],
#    [M, T]], 8)` (same goal, R on O). How many moves now, which subgoal comes first,
#    and is it still optimal? *Hint:* `trace` and `optimal_length`; compare `1 + above`
#    of R and O with the rule `1 + above(R) < 1.6 (1 + above(O))` from the section on
#    the goal's second half.
# 2. **The printed eq. (5).** With `c(X) = 1 − (1/|B|) Σ_Y o(Y, X)` and 8 blocks, what is
#    the clear likelihood of R at the start, and of O? What would the stack gradient of
#    `R on O` be compared with a stack onto a clear block? *Hint:* count the blocks on R
#    and on O; eq. (7) is `∂g/∂o(R, O) · c(R) c(O)`.
#
# <details><summary>Answers</summary>
#
# 1. Five moves, optimal (`optimal_length` is 5 as well). Now R is under three blocks
#    and O under one: `1 + 3 = 4` is not below `1.6 · 2 = 3.2`, so the shallower tower
#    goes first — C off O — then Or, B and G off R, then R → O.
# 2. Only one block stands directly on R (G) and one on O (C), so printed eq. (5) gives
#    `c(R) = c(O) = 1 − 1/8 = 0.875`: the infeasible stack `R on O` gets
#    `0.875² ≈ 0.77` of the gradient of a feasible one. That is the trap the modified
#    clear avoids; with ours it is `1/9 · 1/4 ≈ 0.03`.
# </details>
#
# Next: `04_goals_and_limits` — what happens with full goal towers, where the naive
# goal has competing subgoals, and where gradients are not enough.
