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
# # 00 · Overview: no plan, but everything under control
#
# *Mengers & Brock, "No Plan but Everything Under Control", ICRA 2025, §III.*
#
# A robot's knowledge is a **network of recursive estimators** (*components*, eq. 1)
# joined by **active interconnections** (eq. 2) whose information flow depends on the
# state — a door passes the agent only when it is open, a camera informs an estimate
# only when the object is visible. A **goal** is a differentiable cost of some
# estimate. Differentiating it back to the actions through every path of the network
# gives one gradient per path (the set $\mathbb{G}(g, \mathbf{a})$); the agent follows
# only the **steepest** one (eq. 4) with plain gradient descent (eq. 3):
#
# $$\mathbf{a}_{t+1} = \mathbf{a}_t - \mathbf{k}\,\nabla^* g(\mathbf{a}_t), \qquad
#   \nabla^* g = \arg\max_{\nabla g \in \mathbb{G}(g, \mathbf{a}_t)} \|\nabla g\|.$$
#
# Paths through the *regime* input of an interconnection are **subgoals**: "open the
# door so that walking works again". Which subgoal wins changes with the state, so a
# sequence of behaviours emerges — without any planning.

# %%
import matplotlib.pyplot as plt

from aicon_lite import fast_mode
from aicon_lite.core.draw import draw_network
from aicon_lite.core.toy import run_toy, toy_network
from aicon_lite.widgets import plot_toy_run

print("fast mode:", fast_mode())

# %% [markdown]
# ## The idea in one picture
#
# The toy network of `aicon_lite.core.toy`: an agent at `x` must reach the target at
# `x = 1`, but a closed door stands at `x = 0.5`. Yellow squares are actions, blue
# circles components (estimators), pink hexagons interconnections, the red star the
# goal; curved edges read the previous tick. The dash-dotted edge `door → passable`
# is the regime input of the active interconnection `passable`. Highlighted: the
# subgoal path *push the door open so that `x` can move*.

# %%
net = toy_network()
subgoal = ["push", "door", "passable", "x", "g"]
ax = draw_network(net, path=subgoal, title="toy network: the 'open the door' path highlighted")
plt.show()

# %% [markdown]
# ## A two-minute tour
#
# Run the agent with eq. (3)–(4). It walks (path `v → x → g`), stops at the closed
# door when walking's gradient vanishes, pushes the door (the subgoal path through
# `passable`), and walks on once the door is open enough.

# %% tags=["nbval-check-output"]
log = run_toy("steepest", steps=200)
print(log.reason, "| door opened to at least 0.25:", bool(log.door[-1] > 0.25))

# %%
fig = plot_toy_run(log, net.path_labels(), title="steepest path: walk, push, walk")
plt.show()

# %% [markdown]
# Three things to try next, each a notebook of this series:
#
# | notebook | what you see |
# |---|---|
# | `01_gradients_on_a_graph` | the paths, the path-sum identity checked against `jax.grad`, steepest vs. sum, a regime switch, a widget to toggle interconnections |
# | `06_recursive_estimators` | EKF components in JAX, bearing-only triangulation, and the gradient of uncertainty that moves the camera |
# | `assignments/` | nbgrader exercises: steepest-path selection, a switching EKF update, Blocks World's clear/on update |
#
# Blocks World (paper §IV) and the drawer task (§V) notebooks follow the same pattern
# on larger networks.
