"""Blocks World on the core: the gradients of eqs. 7-8 are path gradients; the solver is legal and near-optimal."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aicon_lite.blocksworld.generate import random_state
from aicon_lite.blocksworld.goals import final_mask, pull_weights
from aicon_lite.blocksworld.model import clear_of, count_above, on_matrix
from aicon_lite.blocksworld.optimal import optimal_length
from aicon_lite.blocksworld.solver import _network, solve, solve_batch
from aicon_lite.blocksworld.state import FREE, apply_plan, from_towers, in_final_position, is_goal


def _grads(under, goal, interconnected=True):
    n = len(under)
    net = _network(n)
    on = on_matrix(jnp.asarray(under))
    state = {"on": on, "clear": clear_of(on)}
    z = jnp.zeros((n, n + 1))
    pull = pull_weights(jnp.asarray(under), jnp.asarray(goal), jnp.ones(n, bool), interconnected)
    res = net.decide({"on": on, "clear": state["clear"]}, {"a_stack": z, "a_unstack": z}, {"pull": pull})
    return net, res


def test_stack_is_direct_path_and_unstack_goes_through_clear():
    # fig. 2-like: goal X=0 on Y=1; block 2 sits on 0.  Towers: [0, 2], [1]
    u, g = from_towers([[0, 2], [1]], 3), np.array([1, -1, -1])
    net, res = _grads(u, g)
    labels = net.path_labels()
    direct = labels.index("a_stack → on ⇒ on → g")
    via_clear = labels.index("a_unstack → on → above → clear ⇒ on → g")
    # unstack 2 off 0 has a descent gradient only along the path through clear (eq. 8)
    gu = np.asarray(res.grads["a_unstack"])[:, 2, 0]
    assert gu[via_clear] < -1e-3 and np.count_nonzero(gu) == 1
    # stacking 0 on 1 is infeasible now (0 covered): its direct gradient (eq. 7) is scaled by c(0) = 1/4
    gs = np.asarray(res.grads["a_stack"])[direct]
    assert gs[0, 1] == pytest.approx(-0.25 * 1.5, rel=1e-5)  # weight 1 + 1/(1+1) (height 1), c(0) c(1) = 1/4
    # once 2 is on the table the stack is feasible and its gradient is the full weight
    net, res2 = _grads(from_towers([[0], [1], [2]], 3), g)
    assert float(np.asarray(res2.grads["a_stack"])[direct][0, 1]) == pytest.approx(-1.5)


def test_infeasible_moves_nearly_vanish():
    rng = np.random.default_rng(3)
    for _ in range(10):
        u, g = random_state(8, rng), random_state(8, rng)
        net, res = _grads(u, g, interconnected=False)
        direct = net.path_labels().index("a_stack → on ⇒ on → g")
        gs = -np.asarray(res.grads["a_stack"])[direct][:, :8]
        covered = np.zeros(8, bool)
        covered[u[u >= 0]] = True
        feasible = ~covered[:, None] & ~covered[None, :]
        if (gs[feasible] > 0).any() and (gs[~feasible] > 0).any():
            assert gs[~feasible].max() <= 0.25 * gs[feasible][gs[feasible] > 0].min() + 1e-7


def test_count_above_and_its_gradient():
    """Pointer jumping and its custom VJP agree with a dense linear solve of u = 1 + A^T u and its jax.grad."""
    rng = np.random.default_rng(4)
    for n in (5, 9, 17):
        u = random_state(n, rng)
        A = on_matrix(jnp.asarray(u))[:, :n]

        def dense(A):
            return jnp.linalg.solve(jnp.eye(n) - A.T, jnp.ones(n)) - 1.0

        np.testing.assert_allclose(count_above(A), dense(A), atol=1e-5)
        w = jnp.asarray(rng.normal(size=n), jnp.float32)
        g = jax.grad(lambda A: jnp.sum(w * count_above(A)))(A)
        ref = jax.grad(lambda A: jnp.sum(w * dense(A)))(A)
        np.testing.assert_allclose(g, ref, rtol=1e-4, atol=1e-4)
    tall = from_towers([[0, 1, 2, 3], [4]], 5)
    np.testing.assert_allclose(count_above(on_matrix(jnp.asarray(tall))[:, :5]), [3, 2, 1, 0, 0])


def test_final_mask_matches_reference():
    rng = np.random.default_rng(1)
    for n in (3, 6, 10):
        for _ in range(20):
            u, g = random_state(n, rng), random_state(n, rng)
            g = np.where(rng.random(n) < 0.3, FREE, g)
            ref = in_final_position(u, g)
            got = np.asarray(final_mask(jnp.asarray(u), jnp.asarray(g), jnp.ones(n, bool)))
            np.testing.assert_array_equal(got, ref)


def _fig2a():
    R, G, B, O, C, Or, M, T = range(8)
    u = from_towers([[R, G, B], [O, C], [Or, M, T]], 8)
    g = np.full(8, FREE)
    g[R] = O
    return u, g


def test_fig2a_solves_with_only_the_needed_blocks():
    """The paper's fig. 2a move for move, at every seed: B, G off R (subgoal c(R)), C off O (c(O)), R on O.

    Orange/magenta/teal are never touched. R is cleared before O although O carries fewer blocks:
    the goal's "R leaves the table" half (goals module docstring) adds to the subgoal c(R) only.
    """
    R, G, B, O, C = range(5)
    u, g = _fig2a()
    assert optimal_length(u, g) == 4
    for seed in range(8):
        plan, reason, _ = solve(u, g, seed=seed)
        assert reason == "goal reached" and is_goal(apply_plan(u, plan), g)
        assert plan == [(B, -1), (G, -1), (C, -1), (R, O)], (seed, plan)


def test_fig2b_naive_goal_conflict_and_interconnected_fix():
    R, G, B = 0, 1, 2
    u = from_towers([[R], [G], [B]], 3)
    g = np.array([-1, R, G])  # goal tower R, G, B
    first_naive = set()
    for seed in range(12):
        plan, reason, _ = solve(u, g, goal_kind="naive", seed=seed)
        if plan:
            first_naive.add(plan[0])
    assert (B, G) in first_naive  # the naive goal sometimes stacks B on G first and must backtrack
    for seed in range(12):
        plan, reason, _ = solve(u, g, goal_kind="interconnected", seed=seed)
        assert plan == [(G, R), (B, G)]


def test_interconnected_solves_random_problems_near_optimally_and_reproducibly():
    rng = np.random.default_rng(7)
    probs = [(random_state(n, rng), random_state(n, rng)) for n in (4, 7, 10, 13, 16, 20) for _ in range(3)]
    res = solve_batch(probs, seed=5)
    ratios = []
    for (u, g), (plan, reason) in zip(probs, res):
        assert plan is not None, reason
        assert is_goal(apply_plan(u, plan), g)
        ratios.append(len(plan) / max(1, optimal_length(u, g)))
    assert np.mean(ratios) <= 1.05
    assert solve_batch(probs, seed=5) == res
    single = [solve(u, g, seed=5)[0] for u, g in probs[:3]]
    assert all(p is not None for p in single)


def test_pure_unstack_and_stack_are_optimal():
    rng = np.random.default_rng(2)
    for n in (5, 12, 25):
        u = random_state(n, rng)
        table = np.full(n, -1)
        plan, _, _ = solve(u, table)
        assert len(plan) == optimal_length(u, table)
        plan, _, _ = solve(table, u)
        assert len(plan) == optimal_length(table, u)


def test_passive_clear_removes_unstack_paths_and_sum_mode_runs():
    u, g = from_towers([[0, 2], [1]], 3), np.array([1, -1, 0])  # goal tower 1, 0, 2: 2 must come off 0 first
    net = _network(3)
    assert not net.enabled(("on",)).all()
    plan, reason, _ = solve(u, g, passive=("on",))
    assert plan is None and reason.startswith("stalled")
    plan, reason, _ = solve(u, g)
    assert plan is not None
    _, reason, _ = solve(u, g, mode="sum")
    assert reason in ("goal reached", "stalled: no move has a non-negligible gradient", "step bound reached")


def test_partial_goal_moves_dont_care_blocks_out_of_the_way():
    # goal "1 on 0", block 0 don't care: 0 must first be freed from under... it is on 1, so 0 moves away
    plan, reason, _ = solve([1, -1], [FREE, 0])
    assert reason == "goal reached" and plan is not None
    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(3, 9))
        u, g = random_state(n, rng), random_state(n, rng)
        g = np.where(rng.random(n) < 0.4, FREE, g)
        plan, reason, _ = solve(u, g)
        assert plan is not None, (u, g, reason)
        assert is_goal(apply_plan(u, plan), g)


def test_library_rejects_bad_problems_and_options():
    with pytest.raises(ValueError, match="two blocks|on block 2"):
        solve([2, 2, -1], [-1, -1, -1])
    with pytest.raises(ValueError, match="out of range|5"):
        solve([5, -1, -1], [-1, -1, -1])
    with pytest.raises(ValueError, match="goal has 2"):
        solve([-1, -1, -1], [-1, -1])
    with pytest.raises(ValueError, match="goal_kind"):
        solve([-1, -1], [1, -1], goal_kind="interconected")
    with pytest.raises(ValueError, match="mode"):
        solve([-1, -1], [1, -1], mode="avg")
