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
# **What you learn.** The idea of AICON in one picture and one run: a network of
# estimators, a goal, one gradient per path, and a sequence of behaviours that nobody
# planned.
#
# **What you need.** Gradients and the chain rule; nothing about robotics. The later
# notebooks assume this one.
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
# goal; loops and curved edges read the previous tick. The dash-dotted edge
# `door → passable` is the regime input of the active interconnection `passable`.
# Highlighted: the subgoal path *push the door open so that `x` can move*.

# %%
net = toy_network()
subgoal = ["push", "door", "passable", "x", "g"]
ax = draw_network(net, path=subgoal, title="toy network: the 'open the door' path highlighted")
plt.show()

# %% [markdown]
# ## A two-minute tour
#
# Run the agent with eq. (3)–(4). The network is unrolled over two ticks, so a path
# label such as `v → x ⇒ x → g` reads: `v` changes `x` in this tick (`→`), that `x` is
# carried into the next tick (`⇒`), where it sets the goal. The agent walks (path
# `v → x ⇒ x → g`), stops at the closed door when walking's gradient vanishes,
# pushes the door (a path `push → door → …`, the subgoal through `passable`), and
# walks on once the door is open enough.

# %% tags=["nbval-check-output"]
log = run_toy("steepest", steps=200)
print(log.reason, "| door opened to at least 0.25:", bool(log.door[-1] > 0.25))

# %%
fig = plot_toy_run(log, net.path_labels(), title="steepest path: walk, push, walk")
plt.show()

# %% [markdown]
# The push path wins only three ticks, yet the door keeps opening for about ten. Eq.
# (3) *changes* an action, `a ← a − k ∇*g`; between changes the action keeps its
# value. So `push` stays where the three push ticks left it, and the door opens as
# long as the agent is within reach of it — until the agent has walked past.
#
# ## The series
#
# | notebook | what you see |
# |---|---|
# | `01_gradients_on_a_graph` | the paths, the path-sum identity checked against `jax.grad`, steepest vs. sum, a regime switch, a widget to toggle interconnections |
# | `02_build_a_network` | declare your own network with `Network()` and watch a subgoal appear through a regime input |
# | `03`–`05` | Blocks World (paper §IV, fig. 2): subgoals from `clear`, goals and their limits, the benchmark |
# | `06_recursive_estimators` | EKF components in JAX, bearing-only triangulation, and the gradient of uncertainty that moves the camera |
# | `07`–`09` | the drawer task (paper §V, figs. 3–6) in MuJoCo |
# | `assignments/` | nbgrader exercises: steepest-path selection, a switching EKF update, Blocks World's eqs. 5–8, a network with a subgoal of your own |
#
# ## Exercises
#
# 1. Make `passable` passive: `run_toy("steepest", passive=("passable",))`. Where does
#    the agent end up, and what happened to the door?
#    *Hint:* the subgoal path runs through `door → passable`, the regime input.
# 2. Start with the door wide open: `run_toy("steepest", door0=1.0)`. The agent stops
#    at `x = 0.90`, short of the target at 1, and the run ends at the step bound. Why?
#    *Hint:* the network is unrolled over two ticks, and in the second tick the
#    actions take their nominal values (`aicon_lite.core.toy.NOMINAL`).
#
# <details><summary>Answers</summary>
#
# 1. It walks to the door and waits just before it (`x ≈ 0.59`); the door stays
#    closed. A passive `passable` still lets the door's value through, but no
#    gradient runs through its regime input: the push paths are disabled, and no
#    other path moves `push`.
# 2. The goal is evaluated after the second tick, in which the agent is assumed to
#    walk at the nominal `v = 1`, i.e. 0.1 further. At `x = 0.9` that probe lands
#    exactly on the target, so the walking gradient is zero there: the agent stops
#    one probe step early (and the velocity it had built up decays to zero there).
#    Nominal actions are a modelling choice with consequences; `02` shows one where
#    they are essential.
# </details>
