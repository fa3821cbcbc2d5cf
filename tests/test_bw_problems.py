"""Blocks World states, generators and problem files."""
import json
from collections import Counter
from functools import lru_cache

import numpy as np
import pytest
from scipy.stats import chisquare

from aicon_lite import DATA_DIR

from aicon_lite.blocksworld.generate import (completions, count_states, enumerate_states, lah,
                                             random_state, random_state_k)
from aicon_lite.blocksworld.problems import (build_benchmark_sets, load_problems, loads_problems,
                                             parse_problems, save_problems)
from aicon_lite.blocksworld.state import (apply_move, check_goal, check_problem, check_state,
                                          clear_mask, from_towers, in_final_position, is_goal,
                                          legal_moves, n_towers, towers)


DATA = DATA_DIR / "blocksworld"


# ---------------------------------------------------------------- state.py
def test_towers_roundtrip_and_clear():
    u = np.array([-1, 0, -1, 2, 3])
    assert towers(u) == [[0, 1], [2, 3, 4]]
    assert n_towers(u) == 2
    assert clear_mask(u).tolist() == [False, True, False, False, True]
    assert from_towers(towers(u)).tolist() == u.tolist()


@pytest.mark.parametrize("bad, msg", [
    ([-1, 0, 0], "two blocks"),
    ([1, 2, 0], "cycle"),
    ([-1, 5], "out of range"),
    ([-1, -2], "out of range"),  # -2 is only allowed in goals
    ([0], "on itself"),
    ([-1, 0.5], "integer"),
    ([-1, True], "integer"),
    ("abc", "list"),
])
def test_check_state_rejects(bad, msg):
    with pytest.raises(ValueError, match=msg):
        check_state(bad)


def test_check_goal_partial_and_problem_errors():
    assert check_goal([-2, 0, -2]).tolist() == [-2, 0, -2]
    with pytest.raises(ValueError, match="two blocks"):
        check_goal([-2, 0, 0])
    with pytest.raises(ValueError, match="cycle"):
        check_goal([1, 0, -2])
    with pytest.raises(ValueError, match=r"problem 'p7'.*3 blocks but goal has 2"):
        check_problem([-1, -1, -1], [-1, -1], "p7")


def test_apply_move_strict():
    u = np.array([-1, 0, -1])
    assert apply_move(u, (1, 2)).tolist() == [-1, 2, -1]
    assert apply_move(u, (1, -1)).tolist() == [-1, -1, -1]
    assert u.tolist() == [-1, 0, -1]  # not mutated
    for mv, why in [((0, 2), "not clear"), ((2, -1), "already on the table"),
                    ((1, 0), "already on block 0"), ((2, 2), "itself"), ((2, 0), "not clear"),
                    ((3, -1), "out of range"), ((1, 7), "out of range")]:
        with pytest.raises(ValueError, match=why):
            apply_move(u, mv)


def test_legal_moves_count():
    # three singletons: each block to each other block -> 6 moves, no table moves
    assert len(legal_moves(np.array([-1, -1, -1]))) == 6
    # tower 0<1<2: only 2 can move, to the table
    assert legal_moves(np.array([-1, 0, 1])) == [(2, -1)]


def test_in_final_position_complete_and_partial():
    goal = np.array([-1, 0, 1])             # tower 0 < 1 < 2
    assert in_final_position([-1, 0, -1], goal).tolist() == [True, True, False]
    assert in_final_position([1, -1, 0], goal).tolist() == [False, False, False]
    # partial: 2 don't care sitting on 0, but 1 must go on 0 -> 2 misplaced
    g = np.array([-2, 0, -2])
    assert in_final_position([-1, -1, 0], g).tolist() == [True, False, False]
    # don't-care on an unclaimed well-placed block is well placed
    assert in_final_position([-1, 0, 1], np.array([-2, 0, -2])).tolist() == [True, True, True]
    # don't-care on top of a misplaced block must move too
    assert in_final_position([1, -1, 0], np.array([-1, -2, -2])).tolist() == [False, True, False]
    assert is_goal([-1, 0, 1], np.array([-2, 0, -2]))
    assert not is_goal([-1, -1, 0], np.array([-2, 0, -2]))


# ------------------------------------------------------------- generators
def test_counts_and_lah():
    assert [count_states(n) for n in range(8)] == [1, 1, 3, 13, 73, 501, 4051, 37633]
    for n in range(1, 12):
        assert sum(lah(n, k) for k in range(n + 1)) == count_states(n)
    for n in range(1, 7):
        by_k = Counter(n_towers(s) for s in enumerate_states(n))
        assert all(by_k[k] == lah(n, k) for k in range(1, n + 1))
        assert len({tuple(s) for s in enumerate_states(n)}) == count_states(n)


def test_completions_closed_form_matches_recurrence():
    @lru_cache(None)
    def g(m, k):
        return 1 if m == 0 else g(m - 1, k + 1) + (m - 1 + k) * g(m - 1, k)
    assert all(completions(m, k) == g(m, k) for m in range(30) for k in range(30))


@pytest.mark.parametrize("n, draws", [(3, 6500), (4, 14600)])
def test_uniform_generator_chisquare(n, draws):
    rng = np.random.default_rng(1234 + n)
    states = [tuple(s) for s in enumerate_states(n)]
    cnt = Counter(tuple(random_state(n, rng)) for _ in range(draws))
    assert set(cnt) <= set(states)
    obs = np.array([cnt[s] for s in states])
    assert chisquare(obs).pvalue > 0.001


@pytest.mark.parametrize("n, k", [(4, 1), (4, 2), (4, 3), (5, 2), (5, 4)])
def test_stratified_generator(n, k):
    rng = np.random.default_rng(10 * n + k)
    states = [tuple(s) for s in enumerate_states(n) if n_towers(s) == k]
    draws = 60 * len(states)
    samples = [random_state_k(n, k, rng) for _ in range(draws)]
    assert all(n_towers(s) == k for s in samples)
    for s in samples[:50]:
        check_state(s)
    cnt = Counter(tuple(s) for s in samples)
    assert chisquare(np.array([cnt[s] for s in states])).pvalue > 0.001


def test_generators_large_and_seeded():
    a = random_state(200, np.random.default_rng(7))
    b = random_state(200, np.random.default_rng(7))
    assert np.array_equal(a, b)
    check_state(a)
    assert n_towers(random_state_k(30, 15, np.random.default_rng(0))) == 15


# ------------------------------------------------------------- JSON files
def _doc(*probs):
    return json.dumps({"problems": list(probs)})


GOOD = {"id": "a", "initial": [-1, 0], "goal": [1, -1], "note": "extra keys are fine"}


def test_load_good_and_extra_keys(tmp_path):
    ps = loads_problems(_doc(GOOD, {"id": "b", "initial": [-1], "goal": [-2]}))
    assert [p.id for p in ps] == ["a", "b"]
    assert ps[0].extra == {"note": "extra keys are fine"}
    save_problems(ps, tmp_path / "x.json")
    again = load_problems(tmp_path / "x.json")
    assert [p.to_json() for p in again] == [p.to_json() for p in ps]


@pytest.mark.parametrize("text, msg", [
    ('{"problems": [', "malformed JSON"),
    ('[1, 2]', "'problems' list"),
    ('{"problems": []}', "empty"),
    ('{"problems": {}}', "must be a list"),
    (_doc({"initial": [-1], "goal": [-1]}), "no 'id'"),
    (_doc({"id": 3, "initial": [-1], "goal": [-1]}), "string"),
    (_doc({"id": "q", "goal": [-1]}), "'q' has no 'initial'"),
    (_doc({"id": "q", "initial": [-1]}), "'q' has no 'goal'"),
    (_doc(GOOD, GOOD), "duplicate problem id 'a'"),
    (_doc({"id": "two", "initial": [-1, 0, 0], "goal": [-1, -1, -1]}), "'two'.*two blocks"),
    (_doc({"id": "cyc", "initial": [1, 0], "goal": [-1, -1]}), "'cyc'.*cycle"),
    (_doc({"id": "rng", "initial": [-1, 4], "goal": [-1, -1]}), "'rng'.*out of range"),
    (_doc({"id": "size", "initial": [-1, -1], "goal": [-1]}), "'size'.*2 blocks but goal has 1"),
    (_doc({"id": "g2", "initial": [-1, -1, -1], "goal": [-1, 0, 0]}), "'g2'.*goal.*two blocks"),
    (_doc({"id": "typ", "initial": [-1, "0"], "goal": [-1, -1]}), "'typ'.*integer"),
    (_doc({"id": "nul", "initial": [], "goal": []}), "'nul'.*no blocks"),
])
def test_load_errors(text, msg):
    with pytest.raises(ValueError, match=msg):
        loads_problems(text)


def test_parse_problems_names_source():
    with pytest.raises(ValueError, match="myfile"):
        parse_problems({"problems": []}, "myfile")


# ------------------------------------------------------------- benchmark sets
def test_benchmark_sets_reproducible_and_committed(tmp_path):
    paths = build_benchmark_sets(tmp_path, seed=2025)
    for name, path in paths.items():
        with open(path) as f, open(DATA / f"{name}.json") as g:
            assert f.read() == g.read(), f"{name} differs from the committed file"
    paper = load_problems(paths["paper_set"])
    assert len(paper) == 130
    assert all(10 <= p.n <= 30 for p in paper)
    assert {p.extra["initial_towers"] for p in paper} == set(range(1, 16))
    stack = load_problems(paths["stack_set"])
    assert all(np.all(p.initial == -1) and p.extra["optimal"] == p.n - p.extra["goal_towers"]
               for p in stack)
    for p in load_problems(paths["unstack_set"]):
        moved = p.goal != p.initial
        assert np.all(p.goal[moved] == -1) and p.extra["optimal"] == int(moved.sum()) > 0
