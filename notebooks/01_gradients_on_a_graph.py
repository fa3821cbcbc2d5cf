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
# # 01 · Gradients on a graph
#
# *Paper §III-C, eqs. (3)–(4).* The total derivative of a goal with respect to an
# action is the **sum over all paths** of the product of local Jacobians along each
# path. AICON keeps the paths apart: each one is a different way of acting (walk to
# the target, or first open the door), and the agent follows only the steepest.
#
# **What you learn.** What a path of the unrolled network is; that the per-path
# gradients add up to `jax.grad` (the path-sum identity); how the steepest path changes
# with the state (a regime switch); steepest selection vs. the sum of all paths; what
# making an interconnection passive removes.
#
# **What you need.** `00_overview`; the chain rule; `jax.grad` on a small function.
#
# We use the toy network of `aicon_lite.core.toy` (see `00_overview`): position `x`,
# door openness `door`, the connection `reach` (can the agent touch the door?) and
# the **active** interconnection `passable(x, door)` whose regime input is `door`.

# %%
import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

from aicon_lite.core.draw import draw_network
from aicon_lite.core.toy import initial_state, run_toy, toy_network
from aicon_lite.widgets import plot_toy_run, table, toy_panel, toy_steps

net = toy_network(horizon=2)
labels = net.path_labels()
STEPS = toy_steps()  # 80 ticks in fast mode, 200 otherwise

# %% [markdown]
# ## The paths
#
# Unrolled over two ticks, these are all paths from an action to the goal
# (`→` within a tick, `⇒` into the next tick):
#
# Why two ticks, and why is that not planning? Some effects of an action reach the
# goal only one tick later: pushing now opens the door now, but the agent moves
# through it only in the next tick. Unrolling two ticks makes that one-step effect
# visible to the gradient. No sequence of actions is searched or optimised: the second
# tick uses fixed *nominal* actions (a probe "if I walked / pushed"), and only the
# current action is changed, by one gradient step.

# %% tags=["nbval-check-output"]
for k, p in enumerate(net.paths):
    print(k, p.label())

# %% [markdown]
# ## The path-sum identity, live
#
# `net.decide` returns one exact gradient per path (computed by gating the edges of
# the unrolled graph). Summed over paths, they must equal `jax.grad` of the unrolled
# goal — here for the agent pressed against the closed door.

# %%
state = initial_state(x=0.48, door=0.0)
action = {"v": jnp.asarray(0.5), "push": jnp.asarray(0.0)}
out = net.decide(state, action, {})
ref = jax.grad(lambda a: net.unrolled_goal(a, state, {}))(action)
table(["path", "action", "∂g/∂a along this path"],
      [(k, p.action, f"{float(out.grads[p.action][k]):+.5f}") for k, p in enumerate(net.paths)])

# %% tags=["nbval-check-output"]
for a in ("v", "push"):
    s, r = float(np.asarray(out.grads[a]).sum()), float(ref[a])
    print(f"d g / d {a}: sum over paths matches jax.grad:", bool(np.isclose(s, r, rtol=1e-4, atol=1e-7)))

# %% [markdown]
# The two main walking paths have opposite signs: walking brings `x` closer to the
# target (path 2, `v → x ⇒ x → g`, −0.018) but also pushes the agent into the door,
# where `passable` drops (path 1, `v → x ⇒ passable → x → g`, +0.009). Their sum
# (−0.009) is half of either — the paths partly cancel, the *conflicting gradients*
# the paper warns about. Pushing works only through the door, the regime input of
# `passable`: a subgoal.

# %% [markdown]
# ## A regime switch: which path wins where
#
# Sweep the position and compare every path's gradient norm, with the door closed and
# open. The winner changes with the state — this is the whole trick. Each path has one
# colour in both panels; the legend below names them all.

# %%
xs = np.linspace(0.0, 0.6, 61)


def norms_at(door):
    return np.array([np.asarray(net.decide(initial_state(x, door), action, {}).selection.norms).max(axis=1)
                     for x in xs])


norms = {door: norms_at(door) for door in (0.0, 1.0)}
shown = [k for k in range(len(labels)) if max(n[:, k].max() for n in norms.values()) > 1e-4]
colors = dict(zip(shown, plt.get_cmap("tab10").colors))
fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), sharey=True)
for ax, (door, n) in zip(axes, norms.items()):
    for k in shown:
        ax.plot(xs, np.maximum(n[:, k], 1e-9), color=colors[k], lw=2 if labels[k].startswith("push") else 1.2,
                label=f"{k}: {labels[k]}")
    ax.set_yscale("log"), ax.set_ylim(1e-4, 1), ax.axvline(0.5, color="k", ls=":")
    ax.set_title(f"door = {door} ({'closed' if door == 0 else 'open'})"), ax.set_xlabel("x (dotted: the door)")
axes[0].set_ylabel("|path gradient|")
handles, names = axes[0].get_legend_handles_labels()
fig.legend(handles, names, loc="lower center", ncol=2, fontsize=8, frameon=False)
fig.tight_layout(rect=(0, 0.25, 1, 1))
plt.show()

# %% tags=["nbval-check-output"]
for door in (0.0, 1.0):
    sel = net.decide(initial_state(0.53, door), action, {}).selection
    print(f"at the door, door={door}: steepest path is", labels[int(sel.path)])

# %% [markdown]
# ## Steepest vs. sum
#
# The same agent, once following only the steepest path (eq. 4) and once descending
# the sum of all path gradients (the ablation). Below each run: which path won in
# each tick.

# %%
runs = {mode: run_toy(mode, steps=STEPS) for mode in ("steepest", "sum")}
fig, axes = plt.subplots(2, 2, figsize=(11, 4.8), sharex="col", gridspec_kw={"height_ratios": [2, 1.3]})
for col, (mode, log) in enumerate(runs.items()):
    plot_toy_run(log, labels, title=f"{mode}: {log.reason}", axes=axes[:, col])
plt.show()

# %% tags=["nbval-check-output"]
for mode, log in runs.items():
    print(f"{mode:8s} {log.reason}; paths used: {sorted(set(int(p) for p in log.path))}")

# %% [markdown]
# In this small world the sum also gets through the door, and sooner (19 ticks against
# 30): `push` is moved only by push paths, so adding the paths cannot cancel the
# subgoal, and the sum walks and pushes at the same time. Steepest selection gives
# clean phases (walk, back off, push, walk) but does one thing at a time. The sum's
# weakness shows in larger networks, where many paths move the same action: in Blocks
# World (`04`) stacking G on R has a helpful and a harmful path through the same
# action, and their sum stalls.
#
# ## Making an interconnection passive
#
# A passive `passable` still passes the door's *value* to `x`, but no gradient runs
# through its regime input: every path through `door → passable` disappears, and with
# it the subgoal. The agent walks to the door and waits there.

# %%
passive = ("passable",)
print("enabled paths:", [labels[k] for k, e in enumerate(net.enabled(passive)) if e])
ax = draw_network(net, passive=passive, title="passable passive: its regime edge is dashed")
plt.show()

# %% tags=["nbval-check-output"]
waiting = run_toy("steepest", passive=passive, steps=STEPS)
print("goal reached:", waiting.reason == "goal reached", "| stuck before the door:", bool(waiting.x[-1] < 0.62),
      "| door untouched:", bool(waiting.door[-1] == 0.0))

# %% [markdown]
# ## Try it: the interconnection panel
#
# Toggle `passable` between active and passive and switch between steepest and sum;
# each change re-runs the agent and redraws. (In a static copy, or under nbval, you
# see the panel's first run as a plain figure.)

# %% tags=["nbval-ignore-output"]
panel = toy_panel(steps=STEPS)
panel.show()

# %% [markdown]
# ## Exercises
#
# 1. **Count the paths.** Build `toy_network(horizon=3)` and count its paths. Which
#    new kinds of path appear, and why does the count grow so fast?
#    *Hint:* print `net3.path_labels()` and look for labels with two `⇒`.
# 2. **Check the identity elsewhere.** Repeat the path-sum check at `x = 0.2`, door
#    closed, and at `x = 0.55`, door half open. Which paths are exactly zero at
#    `x = 0.2`, and why?
#    *Hint:* `reach` and the sigmoid in `passable` are (almost) flat far from the door.
# 3. **Where does the winner change?** From the regime-switch figure, read off the `x`
#    at which a push path first becomes the steepest with the door closed. Check it
#    with `net.decide(...).selection.path` for a few `x`.
#
# <details><summary>Answers</summary>
#
# 1. 24 paths instead of 7 (`len(toy_network(horizon=3).paths)`): every path may now
#    cross a tick boundary twice, and each crossing can go through `x`, `door`,
#    `reach` or `passable`, so the count multiplies. (`toy_network` is cached per
#    horizon.)
# 2. The sums match `jax.grad` in both states. At `x = 0.2` the paths through `reach`
#    and `passable` are (numerically almost) zero: the door is out of reach and
#    `passable` is 1 and flat there, so only `v → x ⇒ x → g` carries gradient.
# 3. With the door closed the push paths win from about `x ≈ 0.5`, once the walking
#    paths have collapsed at the door; before that walking wins (the door is far away
#    and out of reach).
# </details>
