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
# # 02 · Build a network: look, then reach
#
# *Paper §III, eqs. (1)–(4).*
#
# **What you learn.** How to declare an AICON network yourself with `Network()`:
# actions, a sensed input, components (recursive estimators, eq. 1), an active
# interconnection with a regime input (eq. 2) and a goal; how to compile it, list its
# paths and check them against `jax.grad`; how to run the control law (eqs. 3–4) by
# hand; and how a **subgoal appears through a regime input** — and disappears when that
# interconnection is made passive.
#
# **What you need.** Notebook `01` (paths, the path-sum identity, steepest selection);
# `jax.numpy` and `jax.grad` at the level of "write a function, differentiate it".
#
# ## The task
#
# An agent has a head (gaze angle, radians) and a hand (one coordinate). Its goal: the
# hand at the target, `hand = 1`. The target's direction is roughly known (a sensed
# input, 1 rad to the side), but the reach is blind: the hand makes progress towards
# the target only as far as the target is **localised**, and the target is localised
# only while it is in the field of view. Nothing in the network says "look first";
# the order will come out of the gradients.

# %%
import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

from aicon_lite.core import Network, NetworkError, descend, prev
from aicon_lite.core.draw import draw_network
from aicon_lite.widgets import table

DT = 0.1          # s per tick
TARGET = 1.0      # where the hand must go
FOV = 0.35        # rad: half-width of the field of view
SOFT = 0.05       # softness of the view's edge (a differentiable "is it in view?")
RATE = 0.4        # how fast the target is localised while in view
SENSED = {"target_dir": jnp.asarray(1.0)}  # the target's direction, given by the world every tick

# %% [markdown]
# ## Declaring the network, one quantity at a time
#
# **Actions** are the signals that gradient descent adjusts (eq. 3): `look`, the gaze
# the head is asked to turn to, and `v`, the hand's velocity. The network is unrolled
# over two ticks (below); in the second tick an action takes its *nominal* value — for
# `v` the probe "if I moved the hand forward" (`v = 1`), for `look` its current value.

# %%
net = Network()
net.action("look", (), doc="gaze set-point (rad)")
net.action("v", (), nominal=lambda known: jnp.asarray(1.0), doc="hand velocity")

# %% [markdown]
# A **sensed input** is given by the world each tick and never differentiated:

# %%
net.sensed("target_dir", (), doc="direction of the target (rad)")

# %% [markdown]
# A **component** (eq. 1) is a recursive estimator: it reads its own previous value
# with `prev(...)`. The head turns half-way to its set-point every tick:

# %%
net.component("gaze", lambda gaze, look: gaze + 0.5 * (look - gaze), inputs=(prev("gaze"), "look"), shape=())

# %% [markdown]
# A **connection** relates quantities within a tick. `visible` is 1 when the gaze is
# within `FOV` of the target's direction and falls off smoothly outside — smoothly, so
# that it has a gradient everywhere:

# %%
def visible_fn(gaze, target_dir):
    return jax.nn.sigmoid((jnp.cos(gaze - target_dir) - jnp.cos(FOV)) / SOFT)


net.connection("visible", visible_fn, inputs=("gaze", "target_dir"), shape=())

# %% [markdown]
# The second component, `known` in [0, 1], says how well the target is localised. It
# moves towards 1 at a rate proportional to the visibility (a moving-average filter,
# one of the recursive estimators the paper names besides Bayesian filters):

# %%
net.component("known", lambda known, vis: known + RATE * vis * (1.0 - known),
              inputs=(prev("known"), "visible"), shape=())

# %% [markdown]
# Now the **active interconnection** (eq. 2). `aim` is how much of the hand's motion
# goes towards the target: a blind reach goes nowhere useful. Its information flow —
# whether `v` moves the hand towards the target at all — depends on the state of
# `known`, so `known` is declared its **regime input**:

# %%
net.connection("aim", lambda known: known, inputs=("known",), shape=(), regime=("known",))
net.component("hand", lambda hand, v, aim: hand + DT * v * aim, inputs=(prev("hand"), "v", "aim"), shape=())

# %% [markdown]
# Finally the **goal**, a differentiable cost of the last unrolled tick:

# %%
net.goal("g", lambda hand: (hand - TARGET) ** 2, inputs=("hand",))

# %% [markdown]
# `build` checks the declaration and compiles it. Mistakes get an error that names the
# culprit — for instance a component that reads a quantity nobody declared:

# %%
broken = Network()
broken.action("v", ())
broken.component("hand", lambda hand, v: hand + v, inputs=(prev("hand"), "vel"), shape=())
broken.goal("g", lambda hand: hand ** 2, inputs=("hand",))
try:
    broken.build()
except NetworkError as e:
    print("NetworkError:", e)

# %% [markdown]
# Our network is fine. `horizon=2` unrolls two ticks: an action at tick 0 can act on the
# goal through a change that only matters one tick later (tick 0's `known` feeds tick
# 1's `aim`), which is how a subgoal's effect reaches the goal.

# %%
net = net.build(horizon=2)
subgoal = ["look", "gaze", "visible", "known", "aim", "hand", "g"]
ax = draw_network(net, path=subgoal, title="look, then reach: the subgoal path through aim's regime input")
plt.show()

# %% [markdown]
# Yellow squares are actions, the grey diamond the sensed input, blue circles
# components, pink hexagons connections, the red star the goal. Loops are reads of
# the previous tick; the dash-dotted edge `known → aim` is the regime input.
#
# ## The paths
#
# Every path from an action at tick 0 to the goal at tick 1 (`→` within a tick, `⇒`
# into the next tick):

# %% tags=["nbval-check-output"]
labels = net.path_labels()
for k, label in enumerate(labels):
    print(k, label)

# %% [markdown]
# Three paths start at `look`; they differ only in the tick where the look's effect
# crosses over (in `gaze`, in `known`, or in `hand`). One path starts at `v`: the
# direct way, "move the hand". Every `look` path runs through `known → aim`, the
# regime input: they are the **subgoal** "localise the target, so that reaching works".
#
# ## The path-sum identity
#
# As in `01`: summed over the paths of each action, the per-path gradients equal
# `jax.grad` of the unrolled goal. Here at a state with the target half-localised and
# half in view, the hand moving:

# %%
state = {"gaze": jnp.asarray(0.8), "known": jnp.asarray(0.5), "hand": jnp.asarray(0.3)}
action = {"look": jnp.asarray(0.8), "v": jnp.asarray(0.5)}
out = net.decide(state, action, SENSED)
ref = jax.grad(lambda a: net.unrolled_goal(a, state, SENSED))(action)
table(["path", "action", "∂g/∂a along this path"],
      [(label, p.action, f"{float(out.grads[p.action][k]):+.6f}") for k, (p, label) in enumerate(zip(net.paths, labels))])

# %% tags=["nbval-check-output"]
for a in ("look", "v"):
    s, r = float(np.asarray(out.grads[a]).sum()), float(ref[a])
    print(f"d g / d {a}: sum over paths matches jax.grad:", bool(np.isclose(s, r, rtol=1e-4, atol=1e-8)))

# %% [markdown]
# ## A subgoal through the regime input
#
# Compare the paths in the two regimes of `aim`, with the gaze away from the target
# (`gaze = 0`) and the hand at rest:
#
# - **target unknown** (`known = 0`): `aim ≈ 0`, so moving the hand does almost
#   nothing — the direct path is stuck. The look paths are not: turning the head
#   raises `visible`, which raises `known`, which opens `aim`.
# - **target localised** (`known = 1`): `known` is saturated, `1 − known = 0`, and
#   every look path is exactly zero. Only the direct path is left.
#
# (Path 2 is zero in both columns: it reaches the goal through this tick's hand
# motion and so multiplies by the actual velocity, 0 at rest.)

# %%
rest = {"look": jnp.asarray(0.0), "v": jnp.asarray(0.0)}


def path_norms(known, gaze=0.0, hand=0.0):
    s = {"gaze": jnp.asarray(gaze), "known": jnp.asarray(known), "hand": jnp.asarray(hand)}
    return np.asarray(net.decide(s, rest, SENSED).selection.norms).max(axis=1)


unknown, localised = path_norms(0.0), path_norms(1.0)
table(["path", "target unknown", "target localised"],
      [(label, f"{a:.2e}", f"{b:.2e}") for label, a, b in zip(labels, unknown, localised)])

# %% tags=["nbval-check-output"]
look_paths = [k for k, p in enumerate(net.paths) if p.action == "look"]
direct = labels.index("v → hand ⇒ hand → g")
print("target unknown: the steepest path is a look path:", int(np.argmax(unknown)) in look_paths)
print("target unknown: direct path below 1e-4:", bool(unknown[direct] < 1e-4))
print("target localised: every look path exactly zero:", bool(np.all(localised[look_paths] == 0.0)))
print("target localised: the steepest path is the direct one:", int(np.argmax(localised)) == direct)

# %% [markdown]
# Between the two regimes the winner changes. Sweeping `known` from 0 to 1:

# %%
knowns = np.linspace(0.0, 1.0, 51)
sweep = np.array([path_norms(k) for k in knowns])
fig, ax = plt.subplots(figsize=(7, 3.4))
for k, label in enumerate(labels):
    ax.plot(knowns, np.maximum(sweep[:, k], 1e-9), label=f"{k}: {label}", lw=2 if k == direct else 1.2,
            ls="-" if k == direct else "--")
ax.set_yscale("log"), ax.set_ylim(1e-7, 1)
ax.set_xlabel("known (how well the target is localised)"), ax.set_ylabel("|path gradient|")
ax.set_title("gaze away from the target, hand at rest: which path is steepest?", fontsize=10)
ax.legend(fontsize=7, loc="lower center")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Eqs. (3)–(4) by hand, a few ticks
#
# Each tick: compute every path's gradient, take the steepest candidate (eq. 4), move
# only that action by eq. (3), `a ← a − k ∇*g`, then let the world tick. The world
# here is the network's own model (as in the toy of `00`/`01`), so `net.tick` plays it.
#
# **The gain.** At rest the look gradient is about `1e-4` (the view's soft edge is far
# away), near the target the gradients reach `0.1`. We take `k = 1000` and cap each
# step at 0.15 (rad for `look`, velocity units for `v`): far from anything the capped
# step gives steady progress, near a minimum the step shrinks with the gradient. The
# velocity `v` is also kept within ±1.

# %%
GAIN, MAX_STEP = 1000.0, 0.15
KEY = jax.random.PRNGKey(0)  # eq. 4 breaks exact ties at random; seeded


def control_step(state, act, t, enabled=None, flags=None):
    """One tick of eqs. (3)-(4): decide, move the winning action, tick the world."""
    out = net.decide(state, act, SENSED, key=jax.random.fold_in(KEY, t), enabled=enabled, flags=flags)
    new = {k: descend(act[k], out.selection.direction[k], GAIN, MAX_STEP) for k in act}
    new["v"] = jnp.clip(new["v"], -1.0, 1.0)
    state, _ = net.tick(state, new, SENSED)
    return state, new, int(out.selection.path)


start = {"gaze": jnp.asarray(0.0), "known": jnp.asarray(0.0), "hand": jnp.asarray(0.0)}
state, act, rows = start, rest, []
for t in range(8):
    state, act, path = control_step(state, act, t)
    rows.append((t, labels[path].split(" ")[0] + f" (path {path})", *(f"{float(x):.3f}" for x in
                 (act["look"], act["v"], state["gaze"], state["known"], state["hand"]))))
table(["tick", "winner", "look", "v", "gaze", "known", "hand"], rows)

# %% [markdown]
# The head turns; `v` does not move yet. Now the whole run, until the hand is within
# 0.02 of the target or a bound of 100 ticks is reached:

# %%
def run(passive=(), steps=100, tol=0.02):
    """Closed loop from `start`; returns (log of arrays, reason it stopped)."""
    en, fl = net.enabled(passive), net.flags(passive)
    state, act, log = start, rest, {k: [] for k in ("gaze", "known", "hand", "v", "path")}
    for t in range(steps):
        state, act, path = control_step(state, act, t, en, fl)
        for k in ("gaze", "known", "hand"):
            log[k].append(float(state[k]))
        log["v"].append(float(act["v"])), log["path"].append(path)
        if abs(log["hand"][-1] - TARGET) < tol:
            return {k: np.array(v) for k, v in log.items()}, f"goal reached after {t + 1} ticks"
    return {k: np.array(v) for k, v in log.items()}, f"step bound {steps} reached"


def plot_run(log, reason, title):
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 4.4), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    t = np.arange(1, len(log["hand"]) + 1)
    axes[0].plot(t, log["gaze"], label="gaze (rad)")
    axes[0].plot(t, log["known"], label="known")
    axes[0].plot(t, log["hand"], label="hand", lw=2)
    axes[0].axhline(float(SENSED["target_dir"]), color="k", ls=":", lw=1, label="target direction / position")
    axes[0].set_ylim(-0.05, 1.15), axes[0].legend(fontsize=7, loc="center right")
    axes[0].set_title(f"{title}: {reason}", fontsize=10)
    used = sorted(set(log["path"].tolist()))
    axes[1].scatter(t, [used.index(p) for p in log["path"]], s=10, c="#E03131")
    axes[1].set_yticks(range(len(used)), [f"path {p} ({net.paths[p].action})" for p in used], fontsize=8)
    axes[1].set_ylim(-0.5, len(used) - 0.5), axes[1].set_xlabel("tick"), axes[1].set_title("winning path", fontsize=9)
    fig.tight_layout()
    return fig


log, reason = run()
fig = plot_run(log, reason, "aim active")
plt.show()

# %% tags=["nbval-check-output"]
first_v = int(np.argmax(log["path"] == direct))
print(reason.split(" after")[0], "| look paths win first:", all(p in look_paths for p in log["path"][:first_v]),
      "| then the direct path:", first_v > 0 and bool(np.all(log["path"][first_v:] == direct)))
print("the hand stays put while the head turns:", bool(np.all(log["hand"][:first_v] == 0.0)),
      "| the gaze has turned by more than 0.5 rad when the hand starts:", bool(log["gaze"][first_v - 1] > 0.5))

# %% [markdown]
# Look, then reach: the look paths win while the target is unknown; the head turns
# until the target is well enough in view, `known` rises, and once the direct path is
# the steeper one the hand goes. The head stops turning when the direct path takes
# over, a little short of the target's direction — seeing the target at the edge of
# the view was enough.
#
# ## Making `aim` passive
#
# A passive interconnection still passes its regime input's *value* (`aim` still equals
# `known`), but no gradient runs through the regime input. Every look path runs through
# `known → aim`, so every look path is disabled: the subgoal is gone.

# %%
passive = ("aim",)
print("enabled paths:", [labels[k] for k, e in enumerate(net.enabled(passive)) if e])
ax = draw_network(net, passive=passive, title="aim passive: its regime edge is dashed")
plt.show()

# %%
log_p, reason_p = run(passive)
fig = plot_run(log_p, reason_p, "aim passive")
plt.show()

# %% tags=["nbval-check-output"]
print("aim passive:", reason_p, "| the head never turns:", bool(np.all(log_p["gaze"] == 0.0)),
      "| hand still below 0.1:", bool(log_p["hand"][-1] < 0.1))

# %% [markdown]
# Without the subgoal the agent pushes a blind hand: `v` goes to its limit, but with
# `known` barely above zero (the target is far outside the view) the hand creeps.
# The passive run changes only the decisions; the world (`net.tick`) is the same.
#
# ## The paper's equations in this notebook
#
# | paper | here |
# |---|---|
# | eq. (1), a component `x_t = f(x_{t−1}; c…)` | `net.component(name, f, inputs=(prev(name), …))` |
# | eq. (2), an (active) interconnection | `net.connection(name, c, inputs=…, regime=(…))` |
# | the set of path gradients `𝔾(g, a)` | `net.paths`, `net.decide(…).grads` |
# | eq. (4), the steepest candidate | `net.decide(…).selection` |
# | eq. (3), `a ← a − k ∇*g` | `descend(a, grad, gain, max_step)` |
#
# ## Exercises
#
# 1. **The nominal action.** Rebuild the network with `nominal=None` for `v` (so the
#    second tick uses the current `v`). Print `path_norms(0.0)`. Which paths vanish at
#    rest, and what does `run()` do now?
#    *Hint:* every look path reaches the goal through `hand = hand + DT · v · aim`.
#
# <details><summary>Answer</summary>
#
# With `v = 0` the factor `DT · v` is zero on every look path (in the second tick `v`
# is the current value, 0; path 2 multiplies by the actual `v`, also 0). At rest only
# the direct path is non-zero, so the first tick pushes the blind hand. After that the
# direct path keeps winning: the target's faint visibility at the edge of the view
# raises `known` a little every tick, and the direct path grows with `known` while
# the look paths do not. The head never turns within 100 ticks and the hand creeps to
# about 0.07. A probe value for the second tick is what lets a subgoal be seen
# *before* acting.
# </details>
#
# 2. **One tick is not enough.** Build the same network with `horizon=1` and list its
#    paths. Which of the three look paths survive, and why does the survivor not help
#    at rest?
#    *Hint:* with one tick, `known` of tick 0 can only reach the goal through `aim`
#    and `hand` of the same tick.
#
# <details><summary>Answer</summary>
#
# Only `look → gaze → visible → known → aim → hand → g` (one tick) and
# `v → hand → g` remain. The look path multiplies by the actual `v`, which is 0 at
# rest: the subgoal is invisible until the hand already moves. Two unrolled ticks
# with a nominal second-tick action are what let the agent "think one step ahead"
# without planning.
# </details>
#
# 3. **Your own regime input.** Change `aim` so that it reads `known` but is *not*
#    declared active (drop `regime=`), build, and call `net.enabled(("aim",))`. What
#    happens, and what does that say about what "passive" means?
#    *Hint:* read the error message.
#
# <details><summary>Answer</summary>
#
# `NetworkError: 'aim' is not an active interconnection`. Passivity is defined per
# regime input: only a declared regime input can be frozen. The paths through
# `known → aim` still exist and still carry gradient; declaring the regime input is
# what lets you switch the subgoal off and see that the behaviour depended on it.
# </details>
#
# Next: `03_blocksworld_gradients` — the same machinery on Blocks World, where the
# regime input `clear` turns "stack R on O" into "first take B off R". Assignment
# `a4` asks you to build a network of your own in which a subgoal appears.
