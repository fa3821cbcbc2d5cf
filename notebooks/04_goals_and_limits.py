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
# # 04 · Goals and their limits (paper fig. 2b, §IV-B/C)
#
# The network of `03` finds subgoals by itself, but *which* subgoal wins depends on
# how the goal is written. This notebook shows the **naive goal**'s competing
# subgoals (fig. 2b), the **interconnected goal** that removes them, where the method
# still needs planning, and two ablations: a passive `on` interconnection and the
# sum of all paths instead of the steepest.
#
# **What you learn.** Why the way a goal is written decides which subgoal wins; the
# naive goal's competing subgoals and the interconnected goal that orders them; why
# the Sussman anomaly needs no planning here but a shortcut does; what the two
# ablations (passive `on`, sum of paths) break.
#
# **What you need.** `03` (the Blocks World network, eqs. 7–8, the heatmaps).

# %%
import matplotlib.pyplot as plt
import numpy as np

from aicon_lite.blocksworld.draw import draw_problem
from aicon_lite.blocksworld.explain import (draw_plan_paths, draw_step_gradients, find_suboptimal, revisits,
                                            step_gradients, tower_to_tower, trace)
from aicon_lite.blocksworld.optimal import optimal_length
from aicon_lite.blocksworld.state import FREE, from_towers, towers
from aicon_lite.widgets import blocksworld_panel, blocksworld_summary, table

# %% [markdown]
# ## Fig. 2b: the naive goal's conflict
#
# Three blocks on the table, goal: the tower R, G, B (G on R, B on G). The **naive**
# goal pulls every goal relation with weight 1.

# %%
RGB = ["R", "G", "B"]
R, G, B = range(3)
flat = from_towers([[R], [G], [B]], 3)
tower = np.array([-1, R, G])  # R on the table, G on R, B on G
fig, _ = draw_problem(flat, tower, labels=RGB)
plt.show()

# %% [markdown]
# Both `G on R` and `B on G` are feasible and both have stack gradient 1: a tie,
# broken by the solver's seeded random choice. If it stacks B on G first, G is
# covered and must be cleared again before it can go on R — the unstack path (eq. 8)
# asks for exactly that, and the agent backtracks.

# %% tags=["nbval-check-output"]
s = step_gradients(flat, tower, goal_kind="naive")
print("naive stack gradients: G on R", s.descent[0, 0, G, R], "| B on G", s.descent[0, 0, B, G],
      "| tied candidates:", s.ties)
naive_runs = [trace(flat, tower, goal_kind="naive", seed=k) for k in range(10)]
print("over seeds 0-9: some run backtracks:", any(len(p) > 2 for p, _, _ in naive_runs),
      "| every run reaches the goal:", all(r == "goal reached" for _, r, _ in naive_runs))

# %% [markdown]
# Per seed (which seed backtracks depends on the tie-breaking random numbers), with the
# states the run came back to as `(first visit, revisit)` move counts:

# %%
table(["seed", "moves", "states revisited (first visit, revisit)"],
      [(seed, len(plan), revisits(flat, moves) or "none") for seed, (plan, _, moves) in enumerate(naive_runs)])

# %% [markdown]
# The paper's fig. 2b backtracks once: four moves, B on G, B off again, G on R, B on G.
# The first seed that does exactly that:

# %%
once = next(k for k, (plan, _, _) in enumerate(naive_runs) if len(plan) == 4)
fig = draw_plan_paths(flat, naive_runs[once][2], tower, RGB,
                      title=f"naive goal, seed {once}: B on G wins the tie and must come off again (fig. 2b)")
plt.show()

# %% [markdown]
# ## The interconnected goal
#
# Let the goal read the state: a goal relation pulls only when its lower block is
# already in its final place, and lower relations pull harder ("lowest unstacked
# block first", weight `1 + 1/(1 + depth)`). `B on G` does not pull until `G on R`
# holds, so there is nothing to compete with. The goal also states the other half
# of `G on R`: G must leave the table, a negative weight `−0.6 · w · c(R) = −0.9` on
# `o(G, table)` (last column; it orders the subgoals "clear G" before "clear R", see
# `03` and the `goals` module, and changes nothing here, where all is clear).

# %% tags=["nbval-check-output"]
s = step_gradients(flat, tower, goal_kind="interconnected")
print("interconnected pull weights:\n", np.round(s.pull, 3))
print("stack gradients: G on R", s.descent[0, 0, G, R], "| B on G", s.descent[0, 0, B, G])
print("plans over seeds 0-5:", {tuple(trace(flat, tower, seed=k)[0]) for k in range(6)})

# %% [markdown]
# ## The Sussman anomaly
#
# The classic trap for planners that pursue goal relations one at a time: C on A,
# goal A on B on C. Achieving `A on B` first (it is one move away once C is gone)
# blocks `B on C`. The naive goal falls into it at some seeds, the interconnected
# goal never: `B on C` pulls only once C is on the table, `A on B` only once B is on C.

# %%
ABC = ["A", "B", "C"]
A, Bb, C = range(3)
sussman = from_towers([[A, C], [Bb]], 3)
sussman_goal = from_towers([[C, Bb, A]], 3)
fig, _ = draw_problem(sussman, sussman_goal, labels=ABC)
plt.show()

# %% tags=["nbval-check-output"]
lengths = {kind: [len(trace(sussman, sussman_goal, goal_kind=kind, seed=k)[0]) for k in range(10)]
           for kind in ("naive", "interconnected")}
print("optimal:", optimal_length(sussman, sussman_goal))
print("interconnected optimal at seeds 0-9:", set(lengths["interconnected"]) == {3})
print("naive longer than optimal at some seed:", max(lengths["naive"]) > 3)

# %%
table(["goal", *[f"seed {k}" for k in range(10)]], [(kind, *v) for kind, v in lengths.items()])

# %%
worst = int(np.argmax(lengths["naive"]))
_, _, moves = trace(sussman, sussman_goal, goal_kind="naive", seed=worst)
fig = draw_plan_paths(sussman, moves, sussman_goal, ABC, title=f"naive goal, seed {worst}: A on B too early, undone")
plt.show()

# %% [markdown]
# So the Sussman anomaly needs no planning here: the interconnected goal encodes the
# ordering in the state-dependent goal. What *does* need foresight is a **shortcut**:
# a block that must move anyway can sometimes go straight onto its final place
# instead of via the table — if another tower is cleared first. We search small
# random problems for one where the interconnected goal is longer than optimal at
# every seed 0–4. `find_suboptimal` draws 400 uniform random 6-block problems (initial
# state and goal), solves each with the interconnected goal at the five seeds and with
# the exact optimal solver, and returns the problem whose *shortest* run exceeds the
# optimum by the most moves.

# %% tags=["nbval-check-output"]
found = find_suboptimal(6, count=400, seed=0, solver_seeds=range(5))
print("found a problem where the interconnected goal is suboptimal at every seed:", found is not None)

# %%
ini, goal6, plan6, opt6 = found
print("initial towers:", towers(ini), "| goal towers:", towers(goal6))
print(f"interconnected: {len(plan6)} moves {plan6}, tower-to-tower moves of blocks {tower_to_tower(ini, plan6)}")
print(f"optimal:        {len(opt6)} moves {opt6}, tower-to-tower moves of blocks {tower_to_tower(ini, opt6)}")

# %%
_, _, moves6 = trace(ini, goal6)
fig = draw_plan_paths(ini, moves6, goal6, title=f"interconnected: {len(plan6)} moves")
plt.show()
fig = draw_plan_paths(ini, opt6, goal6, title=f"optimal: {len(opt6)} moves")
plt.show()

# %% [markdown]
# The optimal plan moves a block *directly* from its tower onto its final place (the
# tower-to-tower moves above), after first clearing that place; the interconnected run
# sends the same block via the table, because when it has to move, its goal support is
# not yet clear — one move lost. Seeing that "clear 1 now" pays off
# two moves later is a prediction, not a gradient of the current state — exactly the
# paper's remark that consistently finding such shortcuts is planning (NP-hard in
# general, Chenoweth 1991).
#
# ## Ablation 1: `on` passive — no unstack paths
#
# Making the `on` interconnection passive freezes its regime input `clear`: the two
# paths through `above → clear` disappear. Only direct stacking remains, so the agent
# stalls as soon as a block must be cleared that has no goal of its own: in fig. 2a
# (see `03`) C, B and G must come off, but only R's relation pulls.

# %% tags=["nbval-check-output"]
fig2a = from_towers([[0, 1, 2], [3, 4], [5, 6, 7]], 8)
fig2a_goal = np.full(8, FREE)
fig2a_goal[0] = 3  # R on O
rows = []
for problem, g, name in ((flat, tower, "fig. 2b"), (sussman, sussman_goal, "Sussman"), (fig2a, fig2a_goal, "fig. 2a")):
    for passive in ((), ("on",)):
        plan, reason, moves = trace(problem, g, passive=passive)
        rows.append((name, "passive" if passive else "active", reason, len(moves)))
        print(f"{name:8s} on {rows[-1][1]:7s}: {reason} after {len(moves)} moves")

# %% [markdown]
# Fig. 2b still works (it only stacks), and so does Sussman: C's own goal is the
# table, and `a_stack(C, table)` is a direct stack path. Fig. 2a stalls at once: only
# the unstack path through `clear` asks to take B off G or C off O.
#
# ## Ablation 2: the sum of all paths — cancellation
#
# Instead of the steepest path, descend the sum of all path gradients. It stalls:

# %% tags=["nbval-check-output"]
for problem, g, name in ((flat, tower, "fig. 2b"), (sussman, sussman_goal, "Sussman")):
    plan, reason, moves = trace(problem, g, mode="sum")
    print(f"{name:8s} sum: {reason} after {len(moves)} moves")
s = step_gradients(flat, tower)
print("G on R: stack path", s.descent[0, 0, G, R], "+ stack-via-clear path", s.descent[1, 0, G, R],
      "=", s.descent[:, 0, G, R].sum())

# %% [markdown]
# Why: stacking G on R has two paths. The **stack path** (eq. 7) raises `on(G, R)`
# now: `−∂g/∂a = w` (here `w = 1.5`). The **stack-via-clear path** sees that G on R
# covers R: `above(R)` grows by 1, `clear(R) = (1 + above)^−2` falls with slope −2,
# and in the second tick the nominal stack term `c(G) c(R) · 1` of the *same*
# relation shrinks by 2 — the goal gets worse by `2w`. Sum: `w − 2w < 0`, no move
# descends, the agent stalls. (Unstacking moves are fine under the sum — in Sussman
# it takes C off A and then stalls at the first stack.) Steepest selection keeps the
# paths apart and follows the one that helps; the harmful one is simply not chosen.
# Making `on` passive removes the stack-via-clear path too — and the sum works again
# on problems that need no unstacking subgoal (see the last table below).

# %%
fig = draw_step_gradients(s, RGB, paths=[0, 1])
plt.show()

# %% [markdown]
# ## Try it: the Blocks World panel
#
# The Sussman problem with all switches: goal naive/interconnected, steepest/sum,
# `on` active/passive, and the seed. Each change re-solves and redraws the plan strip
# (titles: the move and the path that won it). Under nbval or in a static copy, the
# panel's first run is shown; the cell after it lists every setting as text.

# %% tags=["nbval-ignore-output"]
panel = blocksworld_panel(sussman, sussman_goal, ABC)
panel.show()

# %%
fig = panel.static("steepest", (), "naive", 3)
plt.show()

# %% [markdown]
# Every setting of the panel at seed 3, as one table (the interconnected goal has no
# ties here, so its rows are the same at every seed):

# %%
opt = optimal_length(sussman, sussman_goal)
settings = {}
for kind in ("interconnected", "naive"):
    for mode in ("steepest", "sum"):
        for passive in ((), ("on",)):
            plan, reason, moves = trace(sussman, sussman_goal, goal_kind=kind, mode=mode, passive=passive, seed=3)
            settings[kind, mode, passive] = (plan, reason, moves)
table(["goal", "gradient", "on", "outcome", "moves (optimal %d)" % opt],
      [(k, m, "passive" if p else "active", r, len(mv)) for (k, m, p), (_, r, mv) in settings.items()])

# %% tags=["nbval-check-output"]
for mode in ("steepest", "sum"):
    for passive in ((), ("on",)):
        plan, reason, moves = settings["interconnected", mode, passive]
        print(blocksworld_summary("interconnected", mode, passive, 3, plan, reason, moves, optimal=opt))

# %% [markdown]
# ## Exercises
#
# 1. **Four blocks.** Four blocks A, B, C, D on the table; goal: the tower A, B, C, D
#    (D on top). Run both goals at seeds 0–9 and compare with the optimum. *Hint:*
#    `A, B, C, D = range(4)`, `from_towers([[A], [B], [C], [D]], 4)`,
#    `from_towers([[A, B, C, D]], 4)`, `trace(..., goal_kind=..., seed=k)`.
# 2. **Why the sum stalls.** In the ablation-2 cell, the stack path gives `+1.5` and the
#    stack-via-clear path `−3.0` for G on R. Derive the `−3` from `clear = (1 + above)^−2`
#    and the nominal second-tick stack signal. *Hint:* `d clear/d above` at `above = 0`.
#
# <details><summary>Answers</summary>
#
# 1. Optimal is 3 moves. The interconnected goal needs 3 at every seed: only
#    `B on A` pulls at first, then `C on B`, then `D on C`. The naive goal pulls all
#    three relations at once; whenever it stacks a block onto one that still has to
#    move, the unstack path asks for it back. At seeds 0–9 it needs between 3 and 13
#    moves, and at seed 0 it does not reach the goal at all: it runs into the step
#    bound, cycling between the competing subgoals (the reason line says so).
# 2. Stacking G on R sets `o(G, R)` to 1, so `above(R)` grows by 1 and
#    `clear(R) = (1 + above)^−2` changes by `−2 (1 + 0)^−3 = −2` per unit. In the
#    second tick the nominal stack signal of the same relation is 1 (the pair is not
#    yet stacked before the move), and its stack term `c(G) c(R) · 1` carries the goal
#    weight `w = 1.5`: `w · c(G) · (−2) = −3`.
# </details>
