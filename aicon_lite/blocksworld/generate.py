"""Random Blocks World states: exact uniform and stratified by tower count.

Uniform states (Slaney & Thiebaux 2001, "Blocks World revisited", AIJ 125,
section 2): start from ``n`` loose one-block towers ("ungrounded") and no
grounded towers.  Repeatedly take the first ungrounded tower and either put
it on the table (it becomes grounded) or put it on top of one of the other
``m - 1 + k`` towers (``m`` ungrounded, ``k`` grounded).  Every state is
produced by exactly one sequence of choices, so choosing with probabilities
proportional to the number of completions gives the uniform distribution.
The number of completions ``g(m, k)`` obeys

    g(0, k) = 1,    g(m, k) = g(m - 1, k + 1) + (m - 1 + k) * g(m - 1, k),

and ``g(n, 0)`` is the number of states of ``n`` labelled blocks
(1, 3, 13, 73, 501, 4051, ...).  The counts grow faster than ``n!``, so they
are Python integers and the random draw is an exact big integer
(:func:`randbelow`), not a float ratio.

Stratified states: the number of states with exactly ``k`` towers is the Lah
number ``L(n, k) = C(n-1, k-1) n! / k!`` (order the blocks, cut the sequence
into ``k`` non-empty runs, forget the order of the runs: each state arises
from exactly ``k!`` (permutation, cut) pairs).  A uniform permutation plus
uniform cut points is therefore uniform among the states with ``k`` towers.
Uniform 30-block states have about 5 towers, so the paper's "0 to 15
towers" needs this stratification.
"""
from __future__ import annotations

from functools import lru_cache
from math import comb, factorial

import numpy as np

from .state import from_towers

__all__ = ["count_states", "completions", "lah", "randbelow", "random_state",
           "random_state_k", "enumerate_states", "tower_count_distribution"]


_A: list[int] = [1, 1]  # a(n) = number of states of n blocks (OEIS A000262)


def count_states(n: int) -> int:
    """Number of Blocks World states of ``n`` labelled blocks (OEIS A000262).

    Uses ``a(n) = (2n-1) a(n-1) - (n-1)(n-2) a(n-2)``; equals ``g(n, 0)``.
    """
    while len(_A) <= n:
        m = len(_A)
        _A.append((2 * m - 1) * _A[m - 1] - (m - 1) * (m - 2) * _A[m - 2])
    return _A[n]


@lru_cache(maxsize=4096)
def completions(m: int, k: int) -> int:
    """``g(m, k)``: completions of ``m`` loose towers given ``k`` grounded ones.

    Closed form of the recurrence in the module docstring (no deep recursion,
    no ``O(n^2)`` table): the ``s`` loose blocks that end up on the grounded
    towers form ``k`` possibly-empty ordered runs (rising factorial
    ``k (k+1) ... (k+s-1)`` arrangements), the other ``m - s`` blocks form a
    state of their own: ``g(m, k) = sum_s C(m, s) k^(s) a(m - s)``.
    """
    count_states(m)
    total, binom, rising = 0, 1, 1
    for s in range(m + 1):
        total += binom * rising * _A[m - s]
        binom = binom * (m - s) // (s + 1)
        rising *= k + s
        if rising == 0:
            break
    return total


def lah(n: int, k: int) -> int:
    """Number of states of ``n`` labelled blocks with exactly ``k`` towers."""
    if n == 0:
        return 1 if k == 0 else 0
    if not 1 <= k <= n:
        return 0
    return comb(n - 1, k - 1) * factorial(n) // factorial(k)


def tower_count_distribution(n: int) -> np.ndarray:
    """P(k towers) for a uniform random state of ``n`` blocks, k = 0..n."""
    tot = count_states(n)
    return np.array([lah(n, k) / tot for k in range(n + 1)])


def randbelow(rng: np.random.Generator, bound: int) -> int:
    """Exact uniform integer in ``[0, bound)`` for arbitrarily large ``bound``.

    Draws ``bit_length`` random bits from ``rng`` in 32-bit words and rejects
    values ``>= bound`` (each draw is kept with probability > 1/2).
    """
    if bound <= 0:
        raise ValueError("randbelow: bound must be positive")
    if bound <= 2 ** 62:
        return int(rng.integers(0, bound))
    bits = (bound - 1).bit_length()
    words = (bits + 31) // 32
    while True:
        w = rng.integers(0, 2 ** 32, size=words, dtype=np.uint64)
        r = 0
        for x in w:
            r = (r << 32) | int(x)
        r >>= words * 32 - bits
        if r < bound:
            return r


def random_state(n: int, rng: np.random.Generator) -> np.ndarray:
    """A uniformly random state of ``n`` blocks (Slaney & Thiebaux 2001)."""
    loose: list[list[int]] = [[b] for b in range(n)]
    grounded: list[list[int]] = []
    while loose:
        m, k = len(loose), len(grounded)
        t = loose.pop(0)
        table, stay = completions(m - 1, k + 1), completions(m - 1, k)
        r = randbelow(rng, table + (m - 1 + k) * stay)  # = g(m, k)
        if r < table:
            grounded.append(t)
        else:
            j = (r - table) // stay
            target = loose[j] if j < len(loose) else grounded[j - len(loose)]
            target.extend(t)  # t goes on top of target
    return from_towers(grounded, n)


def random_state_k(n: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """A state drawn uniformly among those with exactly ``k`` towers."""
    if not 1 <= k <= n:
        raise ValueError(f"random_state_k: need 1 <= k <= n, got n={n}, k={k}")
    perm = rng.permutation(n)
    cuts = np.sort(rng.choice(n - 1, size=k - 1, replace=False)) + 1 if k > 1 else []
    parts = np.split(perm, cuts)
    return from_towers([[int(b) for b in p] for p in parts], n)


def enumerate_states(n: int) -> list[np.ndarray]:
    """All states of ``n`` blocks (for tests and BFS; ``n <= 7`` is sensible).

    Built by inserting block ``b`` into every arrangement of blocks
    ``0..b-1``: as a new tower or at any height of an existing tower.
    """
    arrs: list[list[list[int]]] = [[]]
    for b in range(n):
        nxt = []
        for tw in arrs:
            nxt.append(tw + [[b]])
            for ti, t in enumerate(tw):
                for pos in range(len(t) + 1):
                    new = [list(x) for x in tw]
                    new[ti].insert(pos, b)
                    nxt.append(new)
        arrs = nxt
    return [from_towers(tw, n) for tw in arrs]
