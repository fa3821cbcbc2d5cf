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
# # 05 · The Blocks World benchmark (paper fig. 2c)
#
# *Paper §IV-C.*
#
# **What you learn.** How AICON's plans compare with the optimum and with two classic
# Blocks World heuristics on the paper's 130 random problems (fig. 2c); why pure
# stacking and unstacking problems come out optimal; why the naive goal cycles.
#
# **What you need.** `03` and `04` (the Blocks World network, naive and interconnected
# goals, the shortcut that needs foresight).
#
# The paper set: 130 seeded random problems, 10–30 blocks, initial
# tower counts spread over 1–15, uniform random goals (`aicon_lite/data/blocksworld/paper_set.json`,
# built by `aicon_lite.blocksworld.problems`). Every method's plans are validated
# independently and compared with the exact optimum (misplaced blocks + a minimum
# feedback vertex set of the deadlock graph):
#
# - **US**: misplaced blocks to the table, then build (about 1.2 × optimal);
# - **GN1** (Gupta & Nau): a constructive move when one exists, else a deadlocked
#   block to the table (about 1.01 ×);
# - **naive** and **interconnected**: the AICON solver of `03`/`04`, no search.
#
# Fast mode (`AICON_FAST=1`, what the tests run) uses the first 20 problems and one
# seed; full mode all 130 and seeds 0, 1, 2. The same command line writes the table
# and figure to a folder: `python -m aicon_lite.blocksworld benchmark --out DIR`.

# %%
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
from IPython.display import Image, display

from aicon_lite import fast_mode
from aicon_lite.blocksworld.benchmark import evaluate, load_set, plot_fig2c, summary_rows
from aicon_lite.blocksworld.explain import revisits, trace
from aicon_lite.widgets import table

problems = load_set("paper_set")
seeds = (0,) if fast_mode() else (0, 1, 2)
if fast_mode():
    problems = problems[:20]
print(f"{len(problems)} problems, {min(len(p['initial']) for p in problems)}-"
      f"{max(len(p['initial']) for p in problems)} blocks, seeds {seeds}")

# %% [markdown]
# ## Run everything
#
# One call: US, GN1, the optimum, and the AICON solver with both goals at each seed
# (each goal and seed is one compiled batch over all problems). `evaluate` asserts
# that every baseline plan is legal and reaches the goal, and marks an invalid AICON
# plan as unsolved.

# %%
res = evaluate(problems, seeds=seeds)
print("wall time (s):", {k: round(v, 2) for k, v in res["timing_s"].items()})

# %% [markdown]
# ## Fig. 2c: plan length against optimal

# %%
with tempfile.TemporaryDirectory() as tmp:
    display(Image(filename=str(plot_fig2c(res, Path(tmp) / "fig2c.png"))))

# %% [markdown]
# ## The table
#
# Solved fraction, and the mean of plan length / optimal over the solved problems.

# %%
table(["method", "solved", "length / optimal"],
      [(key, f"{100 * solved:.1f} %", f"{ratio:.4f}") for key, solved, ratio, _ in summary_rows(res)])

# %% tags=["nbval-check-output"]
inter = [k for k in res if k.startswith("interconnected/") and not k.endswith("/reasons")]
print("interconnected solves every problem at every seed:", all(x is not None for k in inter for x in res[k]))
ratio = np.mean([x / o for k in inter for x, o in zip(res[k], res["optimal"])])
print("interconnected within 1.05 x optimal:", bool(ratio <= 1.05))
print("GN1 closer to optimal than US:", bool(np.mean(np.array(res["GN1"]) / res["optimal"])
                                          < np.mean(np.array(res["US"]) / res["optimal"])))

# %% [markdown]
# The interconnected goal solves everything, close to GN1 and far better than US. The
# remaining gap is the shortcut of `04`: a block that could go straight from its
# tower onto its final place, if that place were cleared first, goes via the table.
#
# ## Pure unstack and pure stack problems: exactly optimal
#
# Unstacking a tower to the table, or building towers from blocks on the table, has
# no competing subgoals (paper: "gradient descent consistently solves unstacking
# tasks optimally").

# %%
pure = {}
for name in ("unstack_set", "stack_set"):
    ps = load_set(name)[: 10 if fast_mode() else None]
    pure[name] = evaluate(ps, seeds=(0,))
table(["set", "method", "solved", "length / optimal"],
      [(name, key, f"{100 * solved:.1f} %", f"{ratio:.4f}") for name, r in pure.items()
       for key, solved, ratio, _ in summary_rows(r) if not key.startswith("naive")])

# %% tags=["nbval-check-output"]
for name, r in pure.items():
    print(f"{name}: interconnected exactly optimal on every problem:",
          r["interconnected/seed0"] == r["optimal"])

# %% [markdown]
# ## The naive goal: why it fails here
#
# The paper reports that the naive goal, too, solves all instances. Ours does not —
# it mostly runs into the step bound (`4n + 10` moves):

# %%
for key in [k for k in res if k.startswith("naive/") and not k.endswith("/reasons")]:
    solved = sum(x is not None for x in res[key])
    kinds = Counter(r.split(" after")[0] for r in res[key + "/reasons"])  # reasons may carry move counts
    print(f"{key}: solved {solved}/{len(problems)}; {dict(kinds)}")

# %% [markdown]
# Every goal relation pulls with the same weight, so two subgoals compete as in fig. 2b,
# but now dozens at once: stacking X on Y pays now (stack path), and if Y is not yet
# in its final place, unstacking X again pays too (unstack path via `clear(Y)`, so
# that Y can move). The solver has no memory of where it has been, so it alternates
# between such moves and passes through the same states again and again. One failed
# problem, traced:

# %%
failed = next(k for k, x in enumerate(res["naive/seed0"]) if x is None)
p = problems[failed]
plan, reason, moves = trace(np.array(p["initial"]), np.array(p["goal"]), goal_kind="naive", seed=0)
back = revisits(np.array(p["initial"]), moves)
print(f"problem {p['id']} ({len(p['initial'])} blocks, optimal {res['optimal'][failed]}): stopped after "
      f"{len(moves)} moves; {len(back)} of them led back to a state already visited")
print("last 8 moves (block, destination):", [m.move for m in moves[-8:]])

# %% [markdown]
# The interconnected goal removes the competition by construction: a relation pulls
# only once its lower block is final, so nothing that is stacked has to come off again.
# The paper reports that its naive goal solved every instance too; the paper does not
# say how its runs avoided such cycles, and here, without any memory of visited
# states, plain steepest descent on the naive goal cycles.
#
# ## Exercises
#
# 1. **Where the gap comes from.** Take the interconnected runs that are longer than
#    optimal and count, for each, how many blocks the optimal plan moves tower-to-tower
#    that the AICON plan sends via the table. *Hint:* `explain.tower_to_tower(initial,
#    plan)` on both plans (`optimal.optimal_plan` gives an optimal one); `res` holds
#    the lengths.
# 2. **A memory for the naive goal.** Sketch (in words or code) the smallest change to
#    the naive solver that would stop it from cycling, and say what it costs: which of
#    the method's properties does a memory of visited states give up?
#
# <details><summary>Answers</summary>
#
# 1. On the full paper set at seed 0, 39 of the 130 interconnected runs are longer than
#    optimal, and in all 39 the number of extra moves equals the number of extra
#    tower-to-tower moves in the optimal plan: each extra move is a missed shortcut.
#    The optimal plan moves a block straight onto its final place; the interconnected
#    run moves it to the table first because its goal support was not yet clear (the
#    example in `04` is one).
# 2. For example: forbid moves that lead back to a state already visited (a tabu
#    list), or add a penalty for revisits to the score. It breaks cycles, but the
#    decision then depends on the history, not only on the current state and goal:
#    the controller is no longer a pure function of the estimates, and after a
#    disturbance (a block moved by someone else) the memory can forbid exactly the
#    move that is now needed.
# </details>
