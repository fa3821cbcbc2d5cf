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
# # Assignment 1 · Steepest-path selection and the sum ablation
#
# *Paper §III-C, eq. (4).* A network gives one gradient per path from the goal to an
# action. AICON does **not** add them up; it takes the steepest *candidate*, where a
# candidate is a (path, action group) pair — a group is the part of the action that
# moves together (the whole twist of an end-effector, or one Blocks World move).
#
# You get the path gradients of one action vector as an array `grads` of shape
# `(P, A)` (P paths, A action entries), a boolean mask `enabled` of shape `(P,)`
# (paths through a passive interconnection are disabled), and `group_ids` of shape
# `(A,)` with values in `0..G-1`.
#
# Implement, with `jax.numpy`:
#
# 0. `_pick(scores, key, rtol)` → the flat index of the largest entry of `scores`.
#    **Ties** — entries within a relative `rtol = 1e-6` of the maximum, i.e.
#    `score >= best - rtol * |best|` — are broken *uniformly at random* with the PRNG
#    key `key`, so that the same key always gives the same choice. (Gradient norms
#    computed along different paths differ in the last bits even when they are
#    mathematically equal; exact equality would miss such ties.)
# 1. `candidate_norms(grads, group_ids, n_groups)` → `(P, G)`: the Euclidean norm of
#    each path's gradient restricted to each group.
# 2. `steepest(grads, enabled, group_ids, n_groups, key)` → `(path, group)`: the
#    enabled candidate with the largest norm (ties as in `_pick`). Note that the
#    candidates are (path, group) *pairs*: this is not "the steepest path, then its
#    steepest group".
# 3. `sum_ablation(grads, enabled, group_ids, n_groups, key)` → `(direction, group)`:
#    add the gradients of all enabled paths, pick the steepest group of the sum (ties
#    as above), and return the summed gradient zeroed outside that group.
#
# **Grading.** Each function has a cell of visible tests (small examples you can check
# by hand) and a cell of hidden tests (random cases against a reference, and the tie
# rule), 14 points in all. A cell scores its points when it runs without error.

# %% nbgrader={"grade": false, "grade_id": "imports", "locked": true, "schema_version": 3, "solution": false, "task": false}
import jax
import jax.numpy as jnp
import numpy as np

# %% nbgrader={"grade": false, "grade_id": "solution", "locked": false, "schema_version": 3, "solution": true, "task": false}
def candidate_norms(grads, group_ids, n_groups):
    """Float[P, A] -> Float[P, G]: norm of each path's gradient on each group."""
    ### BEGIN SOLUTION
    onehot = jax.nn.one_hot(group_ids, n_groups)  # (A, G)
    return jnp.sqrt((grads ** 2) @ onehot)
    ### END SOLUTION


def _pick(scores, key, rtol=1e-6):
    """Index of the maximum of a flat array, ties broken uniformly at random with key."""
    ### BEGIN SOLUTION
    best = jnp.max(scores)
    tie = scores >= best - rtol * jnp.abs(best) - 1e-30
    return int(jnp.argmax(jnp.where(tie, jax.random.uniform(key, scores.shape), -1.0)))
    ### END SOLUTION


def steepest(grads, enabled, group_ids, n_groups, key):
    """Eq. (4): (path, group) of the enabled candidate with the largest norm."""
    ### BEGIN SOLUTION
    norms = jnp.where(enabled[:, None], candidate_norms(grads, group_ids, n_groups), -1.0)
    return divmod(_pick(norms.ravel(), key), n_groups)
    ### END SOLUTION


def sum_ablation(grads, enabled, group_ids, n_groups, key):
    """The ablation: sum enabled path gradients, keep only the steepest group of the sum."""
    ### BEGIN SOLUTION
    total = jnp.tensordot(enabled.astype(grads.dtype), grads, axes=1)
    group = _pick(candidate_norms(total[None], group_ids, n_groups)[0], key)
    return jnp.where(group_ids == group, total, 0.0), group
    ### END SOLUTION


# %% [markdown]
# ## Tests
# A small example you can check by hand: three paths, an action with four entries in
# two groups `[0, 0, 1, 1]`.

# %% nbgrader={"grade": true, "grade_id": "test_pick", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
key = jax.random.PRNGKey(0)
assert int(_pick(jnp.array([0.1, 3.0, 2.0]), key)) == 1
picks = {int(_pick(jnp.array([2.0, 0.5, 2.0]), jax.random.PRNGKey(s))) for s in range(30)}
assert picks == {0, 2}, f"exact ties must be broken at random among the tied entries only, got {picks}"

# %% nbgrader={"grade": true, "grade_id": "test_pick_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: the tolerance rtol = 1e-6 (near-ties are ties, a gap of 1e-4 is not), the same key gives the same pick
### BEGIN HIDDEN TESTS
_near = jnp.array([1.0, 1.0 - 1e-7, 0.3], jnp.float32)  # within rtol 1e-6: a tie
assert {int(_pick(_near, jax.random.PRNGKey(s))) for s in range(40)} == {0, 1}, "near-ties within rtol are ties"
_big = jnp.array([3.0e5, 3.0e5 * (1 - 5e-7), 1.0], jnp.float32)
assert {int(_pick(_big, jax.random.PRNGKey(s))) for s in range(40)} == {0, 1}, "the tolerance is relative"
_gap = jnp.array([1.0, 1.0 - 1e-4, 0.3], jnp.float32)  # not a tie
assert {int(_pick(_gap, jax.random.PRNGKey(s))) for s in range(40)} == {0}, "only entries within rtol tie"
_k = jax.random.PRNGKey(7)
assert int(_pick(_near, _k)) == int(_pick(_near, _k))
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_norms", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
G3 = jnp.array([[3.0, 4.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 1.0],
                [-6.0, 0.0, 0.0, 8.0]])
ids = jnp.array([0, 0, 1, 1])
np.testing.assert_allclose(candidate_norms(G3, ids, 2), [[5, 0], [0, np.sqrt(2)], [6, 8]], rtol=1e-6)

# %% nbgrader={"grade": true, "grade_id": "test_norms_hidden", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
# hidden: random gradients and groups against a reference
### BEGIN HIDDEN TESTS
from aicon_lite.core.select import group_norms
_rng = np.random.default_rng(1)
for _ in range(5):
    _g = jnp.asarray(_rng.normal(size=(4, 6)), jnp.float32)
    _ids = jnp.asarray(_rng.integers(0, 3, 6))
    _ref = jax.vmap(lambda f: group_norms(f, _ids, 3))(_g)
    np.testing.assert_allclose(candidate_norms(_g, _ids, 3), _ref, rtol=1e-5, atol=1e-6)
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_steepest", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
assert tuple(map(int, steepest(G3, jnp.array([True, True, True]), ids, 2, key))) == (2, 1)
assert tuple(map(int, steepest(G3, jnp.array([True, True, False]), ids, 2, key))) == (0, 0)

# %% nbgrader={"grade": true, "grade_id": "test_steepest_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: random cases against the library's selection (eq. 4)
### BEGIN HIDDEN TESTS
from aicon_lite.core.select import STEEPEST, select
_rng = np.random.default_rng(2)
for _k in range(10):
    _g = jnp.asarray(_rng.normal(size=(5, 6)), jnp.float32)
    _ids = jnp.asarray(_rng.integers(0, 3, 6))
    _en = jnp.asarray(_rng.random(5) < 0.7).at[0].set(True)
    _n = jax.vmap(lambda f: group_norms(f, _ids, 3))(_g) * _en[:, None]
    _p, _grp, _ = select(_n, _n[0], _en, jnp.asarray(STEEPEST), jax.random.PRNGKey(_k))
    assert tuple(map(int, steepest(_g, _en, _ids, 3, jax.random.PRNGKey(_k)))) == (int(_p), int(_grp))
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_ties", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
tied = jnp.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.0]])  # paths 0 and 1 tie
picks = [tuple(map(int, steepest(tied, jnp.ones(3, bool), jnp.array([0, 0]), 1, jax.random.PRNGKey(s))))
         for s in range(30)]
assert set(picks) == {(0, 0), (1, 0)}, "ties must be broken at random among the tied candidates only"

# %% nbgrader={"grade": true, "grade_id": "test_ties_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: same key, same pick; five-way ties; disabled paths never win; near-ties of computed norms
### BEGIN HIDDEN TESTS
_k = jax.random.PRNGKey(123)
assert steepest(tied, jnp.ones(3, bool), jnp.array([0, 0]), 1, _k) == steepest(tied, jnp.ones(3, bool), jnp.array([0, 0]), 1, _k)
_five = jnp.ones((5, 1))
_seen = {int(steepest(_five, jnp.ones(5, bool), jnp.array([0]), 1, jax.random.PRNGKey(s))[0]) for s in range(80)}
assert _seen == {0, 1, 2, 3, 4}
_seen = {int(steepest(_five, jnp.array([True, False, True, False, True]), jnp.array([0]), 1,
                      jax.random.PRNGKey(s))[0]) for s in range(60)}
assert _seen == {0, 2, 4}, "disabled paths must never be chosen"
_g = jnp.array([[0.6, 0.8], [1.0 - 1e-7, 0.0], [0.1, 0.1]], jnp.float32)  # norms 1.0 and 0.9999999: a tie
_seen = {int(steepest(_g, jnp.ones(3, bool), jnp.array([0, 0]), 1, jax.random.PRNGKey(s))[0]) for s in range(40)}
assert _seen == {0, 1}, "norms equal up to rounding must tie"
### END HIDDEN TESTS

# %% nbgrader={"grade": true, "grade_id": "test_sum", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
d, g = sum_ablation(G3, jnp.array([True, True, True]), ids, 2, key)
assert int(g) == 1
np.testing.assert_allclose(d, [0.0, 0.0, 1.0, 9.0])

# %% nbgrader={"grade": true, "grade_id": "test_sum_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: random cases with disabled paths against the library's sum ablation
### BEGIN HIDDEN TESTS
from aicon_lite.core.select import SUM
_rng = np.random.default_rng(3)
for _k in range(10):
    _g = jnp.asarray(_rng.normal(size=(5, 6)), jnp.float32)
    _ids = jnp.asarray(_rng.integers(0, 3, 6)).at[:3].set(jnp.arange(3))
    _en = jnp.asarray(_rng.random(5) < 0.7).at[0].set(True)
    _tot = jnp.tensordot(_en.astype(jnp.float32), _g, axes=1)
    _sn = group_norms(_tot, _ids, 3)
    _n = jax.vmap(lambda f: group_norms(f, _ids, 3))(_g)
    _p, _grp, _norm = select(_n, _sn, _en, jnp.asarray(SUM), jax.random.PRNGKey(_k))
    _d, _gg = sum_ablation(_g, _en, _ids, 3, jax.random.PRNGKey(_k))
    assert int(_p) == -1 and int(_gg) == int(_grp)
    np.testing.assert_allclose(_d, jnp.where(_ids == _grp, _tot, 0.0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(jnp.linalg.norm(_d), _norm, rtol=1e-5)
### END HIDDEN TESTS
