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
# # Assignment 3 · Blocks World: clear, on, and the stack and unstack gradients
#
# *Paper §IV-A/B, eqs. (5)–(8).* A block $X$ is *on* a block $Y$ with likelihood
# $o(X, Y)$ and *clear* (nothing on it) with likelihood $c(X)$. With $\mathbb{B}$ the
# set of blocks, the paper writes
#
# $$c_t(X) = 1 - \frac{1}{|\mathbb{B}|}\sum_{Y\in\mathbb{B}} o_t(Y, X) \qquad (5)$$
#
# $$o_t(X,Y) = o_{t-1}(X,Y) + c_{t-1}(X)\,c_{t-1}(Y)\,a_\mathrm{stack}(X,Y)
#   - c_{t-1}(X)\,a_\mathrm{unstack}(X,Y) \qquad (6)$$
#
# We store $o$ as a matrix `o[X, Y]` (row: the block on top, column: the block
# below; a block on the table has no entry), $c$ as a vector, and the actions as
# matrices of the same shape as `o`. The goal is
# `goal_cost(o, goal) = Σ goal(X, Y) (1 − o(X, Y))²` over the wanted pairs.
#
# **A known trap in eq. (5) as printed.** With the factor $1/|\mathbb{B}|$, a block
# covered by one other block is still $1 - 1/|\mathbb{B}|$ clear — almost 1 for many
# blocks. A stack onto (or of) a covered block, which the world does not allow, then
# pulls nearly as hard as a feasible one. You will see it in part B. (The package's
# notebook `03` explains the modified clear it uses instead.) Here we keep eq. (5) as
# printed, so that every number can be checked by hand.
#
# This assignment is self-contained: do not import `aicon_lite`.
#
# **Grading.** 16 points in all; each group of tests is a visible cell and a hidden
# cell, and a cell scores its points when it runs without error.

# %% nbgrader={"grade": false, "grade_id": "imports", "locked": true, "schema_version": 3, "solution": false, "task": false}
import inspect

import jax
import jax.numpy as jnp
import numpy as np

A, B, C = 0, 1, 2  # three blocks


def state(*on, n=3):
    """o matrix from (top, bottom) pairs, e.g. state((C, A)) is C on A, A and B on the table."""
    o = np.zeros((n, n), np.float32)
    for x, y in on:
        o[x, y] = 1.0
    return jnp.asarray(o)


def goal_cost(o, goal):
    """g = sum over goal pairs (X, Y) of (1 - o(X, Y))^2; goal is a 0/1 matrix like o."""
    return jnp.sum(goal * (1.0 - o) ** 2)


# %% [markdown]
# ## Part A · Eqs. (5) and (6)
#
# Implement `clear(o)` (eq. 5 as printed) and `on_update(o_prev, c_prev, a_stack,
# a_unstack)` (eq. 6).

# %% nbgrader={"grade": false, "grade_id": "part_a", "locked": false, "schema_version": 3, "solution": true, "task": false}
def clear(o):
    """Eq. (5): c[X] = 1 - (1/|B|) sum_Y o[Y, X]."""
    ### BEGIN SOLUTION
    return 1.0 - o.sum(axis=0) / o.shape[0]
    ### END SOLUTION


def on_update(o_prev, c_prev, a_stack, a_unstack):
    """Eq. (6): one recursive update of the on-likelihoods."""
    ### BEGIN SOLUTION
    return o_prev + c_prev[:, None] * c_prev[None, :] * a_stack - c_prev[:, None] * a_unstack
    ### END SOLUTION


# %% [markdown]
# By hand: with C on A, block A carries one of three possible blocks, so
# $c(A) = 1 - 1/3 = 2/3$ while B and C are clear.

# %% nbgrader={"grade": true, "grade_id": "test_clear", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
np.testing.assert_allclose(clear(state((C, A))), [2 / 3, 1.0, 1.0], rtol=1e-6)
np.testing.assert_allclose(clear(state()), [1.0, 1.0, 1.0])

# %% nbgrader={"grade": true, "grade_id": "test_clear_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: towers, two blocks on one, four blocks
### BEGIN HIDDEN TESTS
np.testing.assert_allclose(clear(state((A, B), (B, C))), [1.0, 2 / 3, 2 / 3], rtol=1e-6)
np.testing.assert_allclose(clear(state((A, B), (C, B), n=4)), [1.0, 0.5, 1.0, 1.0], rtol=1e-6)
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_on_update", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
o = state((C, A))
stack_AB = state((A, B))  # a_stack(A, B) = 1
nothing = jnp.zeros((3, 3))
# A is not clear (c(A) = 2/3): stacking A on B only gets 2/3 of the way
np.testing.assert_allclose(on_update(o, clear(o), stack_AB, nothing)[A, B], 2 / 3, rtol=1e-6)
# unstacking C from A: C is clear, so o(C, A) drops to 0
np.testing.assert_allclose(on_update(o, clear(o), nothing, state((C, A)))[C, A], 0.0, atol=1e-7)

# %% nbgrader={"grade": true, "grade_id": "test_on_update_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: a covered mover, random states and actions against eq. (6) written out
### BEGIN HIDDEN TESTS
_o = state((A, B), (B, C))
_c = clear(_o)
_new = on_update(_o, _c, state((C, A)), state((B, C)))
np.testing.assert_allclose(_new[C, A], 2 / 3, rtol=1e-6)  # C carries B: c(C) = 2/3, c(A) = 1
np.testing.assert_allclose(_new[B, C], 1 - 2 / 3, rtol=1e-5)  # unstacking B, covered by A: only c(B) = 2/3 of it
_ref = np.asarray(_o) + np.outer(_c, _c) * np.asarray(state((C, A))) - _c[:, None] * np.asarray(state((B, C)))
np.testing.assert_allclose(_new, _ref, rtol=1e-6)
_rng = np.random.default_rng(5)
for _ in range(3):
    _o, _s, _u = (jnp.asarray(_rng.random((4, 4)) * 0.3, jnp.float32) for _ in range(3))
    _c = 1.0 - np.asarray(_o).sum(axis=0) / 4
    np.testing.assert_allclose(clear(_o), _c, rtol=1e-5)
    np.testing.assert_allclose(on_update(_o, jnp.asarray(_c), _s, _u),
                               np.asarray(_o) + np.outer(_c, _c) * np.asarray(_s) - _c[:, None] * np.asarray(_u),
                               rtol=1e-5, atol=1e-6)
### END HIDDEN TESTS

# %% [markdown]
# ## Part B · The stack gradient, eq. (7)
#
# $\nabla_\mathrm{stack} = \frac{\partial g}{\partial o(X,Y)}
# \frac{\partial o(X,Y)}{\partial a_\mathrm{stack}(X,Y)}$: the gradient of the goal
# through one update with respect to `a_stack`.
#
# 1. `stack_gradient(o, goal)`: let `jax.grad` compute it — the gradient of
#    `goal_cost(on_update(o, clear(o), a_stack, 0), goal)` with respect to `a_stack`,
#    at `a_stack = a_unstack = 0`.
# 2. `stack_gradient_by_hand(o, goal)`: the same matrix from the chain rule, derived by
#    you and written with `jnp` only (no `jax.grad`, no `jax.jacfwd`, no call of
#    `stack_gradient`).

# %% nbgrader={"grade": false, "grade_id": "part_b", "locked": false, "schema_version": 3, "solution": true, "task": false}
def stack_gradient(o, goal):
    """Eq. (7) via jax.grad: d goal_cost(on_update(o, clear(o), a_stack, 0)) / d a_stack at a_stack = 0."""
    ### BEGIN SOLUTION
    zero = jnp.zeros_like(o)
    return jax.grad(lambda a: goal_cost(on_update(o, clear(o), a, zero), goal))(zero)
    ### END SOLUTION


def stack_gradient_by_hand(o, goal):
    """Eq. (7) in closed form: dg/do(X,Y) * do(X,Y)/da_stack(X,Y), every (X, Y) at once."""
    ### BEGIN SOLUTION
    c = clear(o)
    return -2.0 * goal * (1.0 - o) * c[:, None] * c[None, :]
    ### END SOLUTION


# %% [markdown]
# All blocks on the table, goal "A on B": the stack gradient is $-2$ at (A, B) and zero
# elsewhere (descending it raises `a_stack(A, B)`).

# %% nbgrader={"grade": true, "grade_id": "test_stack_gradient", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
goal = state((A, B))
expected = np.zeros((3, 3))
expected[A, B] = -2.0
np.testing.assert_allclose(stack_gradient(state(), goal), expected, atol=1e-6)

# %% nbgrader={"grade": true, "grade_id": "test_stack_gradient_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: a covered mover, a satisfied goal, random states
### BEGIN HIDDEN TESTS
_e = np.zeros((3, 3))
_e[A, B] = -4 / 3
np.testing.assert_allclose(stack_gradient(state((C, A)), goal), _e, rtol=1e-5, atol=1e-6)
np.testing.assert_allclose(stack_gradient(state((A, B)), goal), np.zeros((3, 3)), atol=1e-7)
_rng = np.random.default_rng(6)
_o = jnp.asarray(_rng.random((4, 4)) * 0.3, jnp.float32)
_goal = jnp.asarray(_rng.random((4, 4)) < 0.4, jnp.float32)
_c = 1.0 - np.asarray(_o).sum(axis=0) / 4
np.testing.assert_allclose(stack_gradient(_o, _goal),
                           -2 * np.asarray(_goal) * (1 - np.asarray(_o)) * np.outer(_c, _c), rtol=1e-4, atol=1e-6)
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_stack_by_hand", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
np.testing.assert_allclose(stack_gradient_by_hand(state(), goal), stack_gradient(state(), goal), atol=1e-6)
_src = inspect.getsource(stack_gradient_by_hand)
assert "grad(" not in _src and "jacfwd" not in _src and "jacrev" not in _src and "stack_gradient(" not in _src, \
    "derive it by hand: no automatic differentiation here"

# %% nbgrader={"grade": true, "grade_id": "test_stack_by_hand_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: covered blocks, partial likelihoods and several goal pairs against the closed form
### BEGIN HIDDEN TESTS
_goal = state((A, B), (B, C))
_o = state((C, B))
_c = np.array([1.0, 2 / 3, 1.0])
np.testing.assert_allclose(stack_gradient_by_hand(_o, _goal),
                           -2 * np.asarray(_goal) * (1 - np.asarray(_o)) * np.outer(_c, _c), rtol=1e-5, atol=1e-6)
_rng = np.random.default_rng(7)
for _ in range(3):
    _o = jnp.asarray(_rng.random((4, 4)) * 0.4, jnp.float32)
    _goal = jnp.asarray(_rng.random((4, 4)) < 0.5, jnp.float32)
    _c = 1.0 - np.asarray(_o).sum(axis=0) / 4
    np.testing.assert_allclose(stack_gradient_by_hand(_o, _goal),
                               -2 * np.asarray(_goal) * (1 - np.asarray(_o)) * np.outer(_c, _c), rtol=1e-4, atol=1e-6)
### END HIDDEN TESTS

# %% [markdown]
# Now the trap. With C on A and the goal "A on B", the stack `a_stack(A, B)` is not a
# move the world allows (A is covered), yet your gradient gives it $-4/3$ — two thirds
# of the pull of a feasible stack. Keep that number in mind for part C.
#
# ## Part C · The unstack gradient, eq. (8), needs two ticks
#
# $$\nabla_\mathrm{unstack} = \frac{\partial g}{\partial o(X,Y)}
#   \frac{\partial o(X,Y)}{\partial c(X)} \frac{\partial c(X)}{\partial o(Z,X)}
#   \frac{\partial o(Z,X)}{\partial a_\mathrm{unstack}(Z,X)} \qquad (8)$$
#
# Taking Z off X changes `o(Z, X)` in tick 1; that changes `c(X)`, and only in tick 2
# does `c(X)` change how much stacking X on Y — the goal — achieves (eq. 6 reads the
# *previous* tick's clear). So the network must be unrolled over two ticks. In the
# second tick the actions take **nominal** values, given below: stack every pair not
# yet stacked (`1 − o`), unstack every stacked pair the goal does not want
# (`o (1 − goal)`), both read from the current state `o` (constants, not
# differentiated).
#
# 1. `two_tick_cost(o, a_stack, a_unstack, goal)`: tick 1 with the given actions from
#    state `o`, tick 2 with the nominal actions, then `goal_cost`.
# 2. `unstack_gradient(o, goal)`: `jax.grad` of `two_tick_cost` with respect to
#    `a_unstack`, at `a_stack = a_unstack = 0`.
# 3. `eq8_by_hand(o, goal, Z, X, Y)`: the product of the four factors of eq. (8) for one
#    triple (unstack Z from X, so that X can go onto Y), at zero actions, from the
#    chain rule and `jnp` only. With a single goal pair (X, Y) and Z on X, it equals
#    `unstack_gradient(o, goal)[Z, X]`: no other path connects that action to the goal.

# %% nbgrader={"grade": false, "grade_id": "nominal", "locked": true, "schema_version": 3, "solution": false, "task": false}
def nominal_actions(o, goal):
    """Second-tick actions: (a_stack, a_unstack) = (1 - o, o (1 - goal)), constants of the current state."""
    o = jax.lax.stop_gradient(o)
    return 1.0 - o, o * (1.0 - goal)


# %% nbgrader={"grade": false, "grade_id": "part_c", "locked": false, "schema_version": 3, "solution": true, "task": false}
def two_tick_cost(o, a_stack, a_unstack, goal):
    """goal_cost after tick 1 (the given actions) and tick 2 (nominal_actions of the state o)."""
    ### BEGIN SOLUTION
    o1 = on_update(o, clear(o), a_stack, a_unstack)
    s2, u2 = nominal_actions(o, goal)
    o2 = on_update(o1, clear(o1), s2, u2)
    return goal_cost(o2, goal)
    ### END SOLUTION


def unstack_gradient(o, goal):
    """d two_tick_cost / d a_unstack at a_stack = a_unstack = 0 (eq. 8 and every other path)."""
    ### BEGIN SOLUTION
    zero = jnp.zeros_like(o)
    return jax.grad(lambda u: two_tick_cost(o, zero, u, goal))(zero)
    ### END SOLUTION


def eq8_by_hand(o, goal, Z, X, Y):
    """Eq. (8) for one triple: dg/do(X,Y) * do(X,Y)/dc(X) * dc(X)/do(Z,X) * do(Z,X)/da_unstack(Z,X)."""
    ### BEGIN SOLUTION
    n = o.shape[0]
    c0 = clear(o)
    o1, c1 = o, c0  # tick 1 at zero actions changes nothing
    s2, u2 = nominal_actions(o, goal)
    o2 = on_update(o1, c1, s2, u2)
    dg_do = -2.0 * goal[X, Y] * (1.0 - o2[X, Y])
    do_dc = c1[Y] * s2[X, Y] - u2[X, Y]
    dc_do = -1.0 / n
    do_da = -c0[Z]
    return dg_do * do_dc * dc_do * do_da
    ### END SOLUTION


# %% [markdown]
# By hand: C on A, goal "A on B". Tick 1 takes C off A by `u`: `o(C, A) = 1 − u`, so
# `c(A) = 1 − (1 − u)/3`. Tick 2 stacks A on B by the nominal 1: `o(A, B) = c(A) c(B) =
# c(A)`. So $g = ((1 - u)/3)^2$ and $\partial g / \partial u = -2/9$ at $u = 0$.

# %% nbgrader={"grade": true, "grade_id": "test_two_ticks", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
o, zero = state((C, A)), jnp.zeros((3, 3))
np.testing.assert_allclose(two_tick_cost(o, zero, zero, goal), 1 / 9, rtol=1e-5)
np.testing.assert_allclose(two_tick_cost(state(), zero, zero, goal), 0.0, atol=1e-7)  # A is clear: done in tick 2

# %% nbgrader={"grade": true, "grade_id": "test_two_ticks_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: random states and actions against the two ticks written out
### BEGIN HIDDEN TESTS
_rng = np.random.default_rng(8)
for _ in range(3):
    _o, _s, _u = (jnp.asarray(_rng.random((4, 4)) * 0.3, jnp.float32) for _ in range(3))
    _goal = jnp.asarray(_rng.random((4, 4)) < 0.4, jnp.float32)
    _on, _g = np.asarray(_o), np.asarray(_goal)
    _c0 = 1 - _on.sum(0) / 4
    _o1 = _on + np.outer(_c0, _c0) * np.asarray(_s) - _c0[:, None] * np.asarray(_u)
    _c1 = 1 - _o1.sum(0) / 4
    _o2 = _o1 + np.outer(_c1, _c1) * (1 - _on) - _c1[:, None] * (_on * (1 - _g))
    np.testing.assert_allclose(two_tick_cost(_o, _s, _u, _goal), np.sum(_g * (1 - _o2) ** 2), rtol=1e-4)
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_unstack_gradient", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
du = unstack_gradient(o, goal)
np.testing.assert_allclose(du[C, A], -2 / 9, rtol=1e-5)
np.testing.assert_allclose(unstack_gradient(o, state((B, C)))[C, A], 0.0, atol=1e-7)  # goal B on C: A is irrelevant

# %% nbgrader={"grade": true, "grade_id": "test_unstack_gradient_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: a tower (clear the block under the goal's mover), random states against a numerical derivative
### BEGIN HIDDEN TESTS
_o = state((B, A), (C, B))  # tower A, B, C; goal A on C: B must come off A, but C is on B
_goal = state((A, C))
_du = unstack_gradient(_o, _goal)
assert float(_du[B, A]) < -1e-3, "taking B off A clears A for the goal A on C"
_rng = np.random.default_rng(9)
for _ in range(2):
    _o = jnp.asarray(_rng.random((4, 4)) * 0.3, jnp.float32)
    _goal = jnp.asarray(_rng.random((4, 4)) < 0.4, jnp.float32)
    _z = jnp.zeros((4, 4))
    _num = np.zeros((4, 4))
    for _i in range(4):
        for _j in range(4):
            _e = np.zeros((4, 4), np.float64)
            _e[_i, _j] = 1e-2
            _num[_i, _j] = (float(two_tick_cost(_o, _z, jnp.asarray(_e, jnp.float32), _goal))
                            - float(two_tick_cost(_o, _z, jnp.asarray(-_e, jnp.float32), _goal))) / 2e-2
    np.testing.assert_allclose(unstack_gradient(_o, _goal), _num, rtol=2e-2, atol=2e-4)
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_eq8_by_hand", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
np.testing.assert_allclose(eq8_by_hand(o, goal, C, A, B), -2 / 9, rtol=1e-5)
_src = inspect.getsource(eq8_by_hand)
assert "grad(" not in _src and "jacfwd" not in _src and "jacrev" not in _src and "unstack_gradient(" not in _src, \
    "derive it by hand: no automatic differentiation here"

# %% nbgrader={"grade": true, "grade_id": "test_eq8_by_hand_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: other blocks, four blocks, a partly satisfied goal
### BEGIN HIDDEN TESTS
# (Z on X, X wanted on Y; Z clear; c(X) = 1 - 1/n; Y clear or under one block)
for _on, _triple, _n, _cy in ((((A, C),), (A, C, B), 3, 1.0), (((B, C),), (B, C, A), 3, 1.0),
                              (((3, 1), (0, 2)), (3, 1, 2), 4, 0.75)):
    _o = state(*_on, n=_n)
    _z, _x, _y = _triple
    _goal = state((_x, _y), n=_n)
    _cx = 1 - 1 / _n
    _ref = -2 * (1 - _cx * _cy) * _cy * (-1 / _n) * (-1.0)
    np.testing.assert_allclose(eq8_by_hand(_o, _goal, _z, _x, _y), _ref, rtol=1e-5)
    np.testing.assert_allclose(unstack_gradient(_o, _goal)[_z, _x], _ref, rtol=1e-4)
### END HIDDEN TESTS

# %% [markdown]
# ## What the numbers say
#
# With C on A and the goal "A on B", the infeasible stack of A on B has gradient $-4/3$
# (part B) while the unstack that would make it feasible has only $-2/9$ (part C). A
# solver that descended the steepest *of all* moves would keep pushing on the stack;
# one that keeps to the moves the world allows takes C off A. With the printed eq. (5)
# the clear likelihood of a covered block stays close to 1, so feasibility hardly
# shows in the gradient: that is why the package's network uses a clear that drops to
# `1/(1 + k)²` under `k` blocks (notebook `03`).
