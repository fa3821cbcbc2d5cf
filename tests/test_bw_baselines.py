"""US / GN1 baselines, the exact optimal solver (vs BFS) and the validator."""
import re
from itertools import product

import numpy as np
import pytest

from aicon_lite import DATA_DIR

from aicon_lite.blocksworld.baselines import constructive_moves, gn1_plan, us_plan
from aicon_lite.blocksworld.generate import enumerate_states, random_state, random_state_k
from aicon_lite.blocksworld.optimal import (bfs_length, deadlock_graph, min_feedback_vertex_set,
                                            optimal_length, optimal_plan)
from aicon_lite.blocksworld.problems import load_problems
from aicon_lite.blocksworld.state import check_goal
from aicon_lite.blocksworld.validate import validate_plan

DATA = DATA_DIR / "blocksworld"


def _partial(goal, rng, p=0.4):
    g = np.array(goal).copy()
    g[rng.random(g.shape[0]) < p] = -2
    return g


# ---------------------------------------------------------------- optimal
def test_optimal_matches_bfs_all_pairs_n3_n4():
    for n in (3, 4):
        states = enumerate_states(n)
        for a, b in product(states, states):
            plan = optimal_plan(a, b)
            assert len(plan) == bfs_length(a, b), (a, b)
            assert validate_plan(a, b, plan)[0]


def test_optimal_matches_bfs_partial_goals_all_n3():
    # every consistent partial goal of 3 blocks: each entry in {-2,-1,0,1,2}
    states = enumerate_states(3)
    goals = []
    for g in product(range(-2, 3), repeat=3):
        try:
            goals.append(check_goal(list(g)))
        except ValueError:
            pass
    for a in states:
        for g in goals:
            plan = optimal_plan(a, g)
            assert len(plan) == bfs_length(a, g) and validate_plan(a, g, plan)[0], (a, g)


@pytest.mark.parametrize("n, count", [(5, 150), (6, 40)])
def test_optimal_matches_bfs_random(n, count):
    rng = np.random.default_rng(n)
    for i in range(count):
        a = random_state_k(n, int(rng.integers(1, n + 1)), rng)
        b = random_state(n, rng)
        if i % 3 == 0:
            b = _partial(b, rng)
        plan = optimal_plan(a, b)
        assert len(plan) == optimal_length(a, b) == bfs_length(a, b), (a, b)
        assert validate_plan(a, b, plan)[0]


def test_sussman_anomaly_and_forced_detour():
    # C on A, A and B on table; goal A on B on C: needs 3 moves
    a, b, c = 0, 1, 2
    ini = np.array([-1, -1, a])
    goal = np.array([b, c, -1])
    assert optimal_length(ini, goal) == 3
    # a block on its goal support that must move anyway (support misplaced):
    # 1 on 0 on table, goal 1 on 0 on 2 -> 1 away, 0 onto 2, 1 back = 3
    ini = np.array([-1, 0, -1])
    goal = np.array([2, 0, -1])
    assert deadlock_graph(ini, goal) == {1: {1}}
    assert optimal_length(ini, goal) == 3


def test_min_fvs_small_graphs():
    assert min_feedback_vertex_set({}) == []
    assert min_feedback_vertex_set({0: {1}, 1: {0}}) in ([0], [1])
    two_triangles = {0: {1}, 1: {2}, 2: {0, 3}, 3: {4}, 4: {2}}
    assert min_feedback_vertex_set(two_triangles) == [2]
    assert min_feedback_vertex_set({0: {0}, 1: {2}, 2: set()}) == [0]


def test_optimal_fast_on_paper_set():
    for p in load_problems(DATA / "paper_set.json"):
        assert optimal_length(p.initial, p.goal) == p.extra["optimal"]


# ---------------------------------------------------------------- baselines
def test_us_gn1_valid_and_ordered_seeded_batch():
    rng = np.random.default_rng(99)
    ratios_us, ratios_gn1 = [], []
    for _ in range(60):
        n = int(rng.integers(8, 26))
        a = random_state_k(n, int(rng.integers(1, 10)), rng)
        g = random_state(n, rng)
        if rng.random() < 0.3:
            g = _partial(g, rng, 0.3)
        opt = optimal_length(a, g)
        us, gn1 = us_plan(a, g), gn1_plan(a, g)
        first = gn1_plan(a, g, choice="first")
        for plan in (us, gn1, first):
            ok, why = validate_plan(a, g, plan)
            assert ok, why
        assert opt <= len(gn1) <= len(us) <= 2 * opt
        assert opt <= len(first) <= len(us)
        if opt:
            ratios_us.append(len(us) / opt)
            ratios_gn1.append(len(gn1) / opt)
    assert np.mean(ratios_gn1) < 1.03 and 1.05 < np.mean(ratios_us) < 1.4


def test_baselines_deterministic():
    rng = np.random.default_rng(3)
    a, g = random_state(20, rng), random_state(20, rng)
    assert gn1_plan(a, g) == gn1_plan(a.copy(), g.copy())
    assert us_plan(a, g) == us_plan(a.copy(), g.copy())
    assert optimal_plan(a, g) == optimal_plan(a.copy(), g.copy())


@pytest.mark.parametrize("name", ["unstack_set", "stack_set"])
def test_baselines_optimal_on_pure_sets(name):
    for p in load_problems(DATA / f"{name}.json"):
        assert len(us_plan(p.initial, p.goal)) == p.extra["optimal"]
        assert len(gn1_plan(p.initial, p.goal)) == p.extra["optimal"]


def test_constructive_moves():
    ini = np.array([-1, -1, 0])            # 2 on 0; 1 on table
    goal = np.array([-1, 0, 1])            # tower 0 < 1 < 2
    assert constructive_moves(ini, goal) == []   # 1 can't go onto 0 (2 is on it)
    assert constructive_moves(np.array([-1, -1, -1]), goal) == [(1, 0)]


def test_gn1_bad_choice():
    with pytest.raises(ValueError, match="choice"):
        gn1_plan([-1], [-1], choice="best")


# ---------------------------------------------------------------- validator
INI = [-1, 0, -1]      # 1 on 0; 2 on table
GOAL = [-1, 2, -1]     # 1 on 2


@pytest.mark.parametrize("plan, msg", [
    ([(0, 2)], "step 0: block 0 is not clear"),
    ([(2, -1)], "already on the table"),
    ([(1, 0)], "already on block 0"),
    ([(1, 1)], "onto itself"),
    ([(2, 1), (1, 2)], "step 1: block 1 is not clear"),
    ([(2, 0)], "destination 0 is not clear"),
    ([(5, -1)], "does not exist"),
    ([(1, 9)], "does not exist"),
    ([(1,)], "not a \\[block, destination\\] pair"),
    ([], "goal not reached: block 1 should be on block 2"),
    ([(1, -1)], "goal not reached"),
    (None, "no plan"),
])
def test_validator_rejects(plan, msg):
    ok, why = validate_plan(INI, GOAL, plan)
    assert not ok
    assert re.search(msg, why), why


def test_validator_accepts_and_partial():
    assert validate_plan(INI, GOAL, [(1, 2)]) == (True, "ok")
    assert validate_plan(INI, GOAL, [(1, -1), (1, 2)]) == (True, "ok")
    assert validate_plan(INI, [-2, -2, -2], []) == (True, "ok")
    assert validate_plan(INI, [-2, -2, 1], [(1, -1), (2, 1)]) == (True, "ok")
    assert not validate_plan([0, -1], [-1, -1], [])[0]        # size ok, 0 on 1 wrong
    assert not validate_plan([1, 0], [-1, -1], [])[0]         # invalid initial (cycle)
    assert not validate_plan([-1], [-1, -1], [])[0]           # size mismatch
