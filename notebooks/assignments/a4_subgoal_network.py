# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Assignment 4 · Build a network in which a subgoal appears: grasp, then carry
#
# *Paper §III-C and §V.* The central idea of AICON: a goal that cannot be reached
# directly in the current regime of an active interconnection gets a second gradient,
# through that interconnection's **regime input** — a subgoal. Nobody programs "first
# grasp, then carry"; the order comes out of the steepest path (eq. 4). Notebook
# `02_build_a_network` builds such a network for "look, then reach". Here you build one
# for the drawer task's core behaviour: the object moves with the hand only when it is
# grasped (the paper's `p_grasped`).
#
# **The world** (one coordinate, ticks of `DT = 0.1` s; given below as `world_step`):
#
# - the gripper closes at the commanded rate `close ∈ [0, 1]`:
#   `grip ← grip + CLOSE_RATE · close · (1 − grip)` (so `grip` saturates at 1);
# - the hand moves with velocity `v ∈ [−1, 1]`: `hand ← hand + DT · v`;
# - the object follows the hand by the fraction
#   `carried = grip · near(hand_prev, obj_prev)`, with `near(h, o) = exp(−((h − o)/REACH)²)`:
#   `obj ← obj + carried · (hand − obj_prev)`.
#
# The hand starts at the object (`hand = obj = 0`), the gripper open; the goal is the
# object at `target` (1.0 unless stated otherwise).
#
# **Your task.** Write `build_network(horizon=2)`, which declares this world as an AICON
# network with `aicon_lite.core.Network` and returns `net.build(horizon=horizon)`. Use
# exactly these names:
#
# | name | kind | shape | notes |
# |---|---|---|---|
# | `v` | action | `()` | nominal value `0.1 · sign(target − obj)` in the second tick (see below) |
# | `close` | action | `()` | default nominal (its current value) |
# | `target` | sensed | `()` | |
# | `grip`, `hand`, `obj` | components | `()` | each reads its own previous value |
# | `carried` | connection | `()` | active: its regime input is `grip` |
# | `g` | goal | | `(obj − target)²` |
#
# The state that the runner below gives your network each tick is `{"grip", "hand",
# "obj"}`: these must be exactly the quantities your network reads with `prev(...)`.
# (Hint: `carried` must read the *previous* hand and object, or `obj` and `carried`
# would read each other within one tick.)
#
# **The probe.** In the second unrolled tick `v` takes a nominal value, a small step
# towards the target, `0.1 · sign(target − obj)` (a nominal function receives a dict
# `known` with the current state and the sensed values). Why a probe at all: at rest
# (`v = 0`) nothing the gripper does changes the object within the unrolled ticks
# unless the hand is assumed to move. Why towards the target: a probe that always
# moves forward makes grasping look harmful when the target lies behind. Why small:
# the goal is evaluated after the probe, so the agent settles where the probe would
# land on the target, one probe step short (compare exercise 2 of `00_overview`).
#
# **Grading** (10 points; a cell scores its points when it runs without error):
#
# 1. the declaration has the names and kinds above (1);
# 2. a path runs from `close` through the regime input `grip → carried` to the goal (2);
# 3. that subgoal is **zero** once the object is grasped (`grip = 1`) and the
#    **steepest** path while the gripper is open (3);
# 4. in closed loop (the runner below, in the world, not in your model) the object
#    reaches the target (2);
# 5. with `carried` passive, it does not (2).

# %% nbgrader={"grade": false, "grade_id": "imports", "locked": true, "schema_version": 3, "solution": false, "task": false}
import jax
import jax.numpy as jnp
import numpy as np

from aicon_lite.core import Network, NetworkError, descend, prev

DT, CLOSE_RATE, REACH = 0.1, 0.5, 0.2


def near(hand, obj):
    """How close the hand is to the object for grasping: 1 at the object, about 0 at 2 REACH."""
    return jnp.exp(-((hand - obj) / REACH) ** 2)


def world_step(world: dict, act: dict) -> dict:
    """The world (not your model): one tick of the dynamics stated above, in plain floats."""
    grip = world["grip"] + CLOSE_RATE * act["close"] * (1.0 - world["grip"])
    hand = world["hand"] + DT * act["v"]
    carried = grip * float(np.exp(-((world["hand"] - world["obj"]) / REACH) ** 2))
    return {"grip": grip, "hand": hand, "obj": world["obj"] + carried * (hand - world["obj"])}


def run(net, target=1.0, passive=(), steps=150, gain=10.0, max_step=0.3, tol=0.02):
    """Closed loop, eqs. (3)-(4): your network decides, the world moves. Returns (reached, ticks)."""
    world = {"grip": 0.0, "hand": 0.0, "obj": 0.0}
    act = {"v": 0.0, "close": 0.0}
    enabled, flags = net.enabled(passive), net.flags(passive)
    for t in range(steps):
        out = net.decide({k: jnp.asarray(x, jnp.float32) for k, x in world.items()},
                         {k: jnp.asarray(x, jnp.float32) for k, x in act.items()},
                         {"target": jnp.asarray(target, jnp.float32)}, key=jax.random.PRNGKey(t),
                         enabled=enabled, flags=flags)
        d = out.selection.direction
        act = {"v": float(jnp.clip(descend(act["v"], d["v"], gain, max_step), -1.0, 1.0)),
               "close": float(jnp.clip(descend(act["close"], d["close"], gain, max_step), 0.0, 1.0))}
        world = world_step(world, act)
        if abs(world["obj"] - target) < tol:
            return True, t + 1
    return False, steps


# %% nbgrader={"grade": false, "grade_id": "solution", "locked": false, "schema_version": 3, "solution": true, "task": false}
def build_network(horizon=2):
    """The grasp-then-carry network (names and kinds as in the table above), compiled."""
    ### BEGIN SOLUTION
    net = Network()
    net.action("v", (), nominal=lambda known: 0.1 * jnp.sign(known["target"] - known["obj"]), doc="hand velocity")
    net.action("close", (), doc="gripper closing rate")
    net.sensed("target", (), doc="where the object must go")
    net.component("grip", lambda grip, close: grip + CLOSE_RATE * close * (1.0 - grip),
                  inputs=(prev("grip"), "close"), shape=())
    net.component("hand", lambda hand, v: hand + DT * v, inputs=(prev("hand"), "v"), shape=())
    net.connection("carried", lambda grip, hand, obj: grip * near(hand, obj),
                   inputs=("grip", prev("hand"), prev("obj")), shape=(), regime=("grip",))
    net.component("obj", lambda obj, hand, carried: obj + carried * (hand - obj),
                  inputs=(prev("obj"), "hand", "carried"), shape=())
    net.goal("g", lambda obj, target: (obj - target) ** 2, inputs=("obj", "target"))
    return net.build(horizon=horizon)
    ### END SOLUTION


# %% [markdown]
# ## Look at your network
#
# Print its paths before you run the tests. Which of them is the subgoal "grasp, so
# that carrying works"? Why must the network be unrolled over two ticks for it to be
# non-zero while the hand is at rest?

# %%
net = build_network()
for k, label in enumerate(net.path_labels()):
    print(k, label)

# %% [markdown]
# ## Tests

# %% nbgrader={"grade": true, "grade_id": "test_declaration", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
net = build_network()
kinds = {q.name: q.kind for q in net.spec.quantities}
assert kinds == {"v": "action", "close": "action", "target": "sensed", "grip": "component", "hand": "component",
                 "obj": "component", "carried": "connection", "g": "goal"}, kinds
assert sorted(net.state_names) == ["grip", "hand", "obj"], f"quantities read with prev(): {net.state_names}"
assert ("carried", "grip") in net.regimes, "declare grip as the regime input of carried"


# %% nbgrader={"grade": false, "grade_id": "test_helpers", "locked": true, "schema_version": 3, "solution": false, "task": false}
def subgoal_paths(net):
    """Indices of the paths from close through grip -> carried to the goal."""
    out = []
    for k, p in enumerate(net.paths):
        q = p.quantities
        if p.action == "close" and "grip" in q and "carried" in q and q.index("grip") < q.index("carried"):
            out.append(k)
    return out


def norms(net, grip, hand=0.3, obj=0.3, target=1.0):
    s = {"grip": jnp.asarray(grip), "hand": jnp.asarray(hand), "obj": jnp.asarray(obj)}
    rest = {"v": jnp.asarray(0.0), "close": jnp.asarray(0.0)}
    return np.asarray(net.decide(s, rest, {"target": jnp.asarray(target)}).selection.norms).max(axis=1)


# %% nbgrader={"grade": true, "grade_id": "test_subgoal_path", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
assert subgoal_paths(net), f"no path from close through grip -> carried to g: {net.path_labels()}"

# %% nbgrader={"grade": true, "grade_id": "test_subgoal_path_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: the subgoal path crosses into the second tick, and passive carried removes every such path
### BEGIN HIDDEN TESTS
assert any("⇒" in net.paths[k].label() for k in subgoal_paths(net))
_en = net.enabled(("carried",))
assert not any(_en[k] for k in subgoal_paths(net))
assert any(_en[k] for k, p in enumerate(net.paths) if p.action == "v")
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_regimes", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
grasped = norms(net, grip=1.0)
assert subgoal_paths(net), "no subgoal path to check"
assert np.all(grasped[subgoal_paths(net)] < 1e-9), f"grasped: the subgoal paths should be zero, got {grasped}"

# %% nbgrader={"grade": true, "grade_id": "test_regimes_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: gripper open (at the start and elsewhere): the steepest path is a subgoal path, and it is not tiny
### BEGIN HIDDEN TESTS
for _hand, _target in ((0.0, 1.0), (0.3, 1.0), (0.0, 0.6), (0.5, -0.4)):
    _n = norms(net, grip=0.0, hand=_hand, obj=_hand, target=_target)
    assert int(np.argmax(_n)) in subgoal_paths(net), (_hand, _target, _n)
    assert _n.max() > 1e-3, _n
    _s = {"grip": jnp.asarray(0.0), "hand": jnp.asarray(_hand), "obj": jnp.asarray(_hand)}
    _d = net.decide(_s, {"v": jnp.asarray(0.0), "close": jnp.asarray(0.0)}, {"target": jnp.asarray(_target)})
    assert float(_d.selection.direction["close"]) < 0, "descending the subgoal must close the gripper"
_n = norms(net, grip=1.0, hand=0.2, obj=0.2, target=0.7)
assert np.all(_n[subgoal_paths(net)] < 1e-9) and int(np.argmax(_n)) not in subgoal_paths(net)
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_run", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
reached, ticks = run(net)
assert reached, f"the object did not reach the target within {ticks} ticks"

# %% nbgrader={"grade": true, "grade_id": "test_run_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: other targets, on both sides
### BEGIN HIDDEN TESTS
for _target in (0.6, -0.5, 1.4):
    assert run(net, target=_target)[0], _target
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_passive", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
reached, ticks = run(net, passive=("carried",), steps=60)
assert not reached, "with carried passive there is no subgoal: the object should stay where it is"

# %% nbgrader={"grade": true, "grade_id": "test_passive_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: passive carried fails for other targets too
### BEGIN HIDDEN TESTS
for _target in (0.6, -0.5):
    assert not run(net, target=_target, passive=("carried",), steps=60)[0], _target
### END HIDDEN TESTS
