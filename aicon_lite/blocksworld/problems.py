"""Problem files (JSON) and the fixed benchmark sets.

File contract::

    {"problems": [{"id": str, "initial": [...], "goal": [...], ...}, ...]}

``initial[i]`` / ``goal[i]`` is the block directly under block ``i`` or -1
for the table; goals may use -2 for "don't care".  Unknown extra keys are
kept in :attr:`Problem.extra` and otherwise ignored.  Every error is a
``ValueError`` naming the source and the problem id (or index).

Benchmark sets (:func:`build_benchmark_sets`, seeded, written to
``aicon_lite/data/blocksworld/``):

* ``paper_set.json`` -- 130 problems, 10-30 blocks, initial states uniform
  among those with ``k`` towers, ``k`` cycling through 1..15 (capped at
  ``n``), goals uniform random states (Slaney & Thiebaux 2001).  The paper's
  "0 to 15 towers" is read as 1..15: a state always has at least one tower.
* ``unstack_set.json`` -- 40 problems whose goal is reachable by moves to
  the table only: each initial tower is cut at a random height and every
  block above the cut goes to the table (every other problem: everything
  goes to the table).  Optimal length = number of blocks to move.
* ``stack_set.json`` -- 40 problems, initial all on the table, goals uniform
  among states with ``k < n`` towers, ``k`` cycling 1..15.  Optimal = n - k.

Each problem also records ``n``, ``initial_towers``, ``goal_towers``,
``kind`` and ``optimal`` (exact optimal length from :mod:`.optimal`).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import numpy as np

from .generate import random_state, random_state_k
from .optimal import optimal_length
from .state import TABLE, check_problem, n_towers, towers

__all__ = ["Problem", "parse_problems", "loads_problems", "load_problems",
           "dumps_problems", "save_problems", "paper_set", "unstack_set",
           "stack_set", "build_benchmark_sets"]


@dataclass
class Problem:
    """One Blocks World problem; ``extra`` holds the file's other keys."""
    id: str
    initial: np.ndarray
    goal: np.ndarray
    extra: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.initial.shape[0])

    def to_json(self) -> dict:
        d = {"id": self.id, "initial": [int(v) for v in self.initial],
             "goal": [int(v) for v in self.goal]}
        d.update({k: v for k, v in self.extra.items() if k not in d})
        return d


def parse_problems(obj, source: str = "<input>") -> list[Problem]:
    """Validate an already-decoded JSON object; return the problems."""
    if not isinstance(obj, dict) or "problems" not in obj:
        raise ValueError(f"{source}: expected an object with a 'problems' list")
    items = obj["problems"]
    if not isinstance(items, list):
        raise ValueError(f"{source}: 'problems' must be a list")
    if not items:
        raise ValueError(f"{source}: the problem list is empty")
    out, seen = [], set()
    for k, it in enumerate(items):
        label = f"#{k}"
        if not isinstance(it, dict):
            raise ValueError(f"{source}: problem {label} is not an object")
        if "id" not in it:
            raise ValueError(f"{source}: problem {label} has no 'id'")
        pid = it["id"]
        if not isinstance(pid, str):
            raise ValueError(f"{source}: problem {label}: 'id' must be a string, got {pid!r}")
        for key in ("initial", "goal"):
            if key not in it:
                raise ValueError(f"{source}: problem {pid!r} has no {key!r}")
        if pid in seen:
            raise ValueError(f"{source}: duplicate problem id {pid!r}")
        seen.add(pid)
        try:
            ini, goal = check_problem(it["initial"], it["goal"], pid)
        except ValueError as e:
            raise ValueError(f"{source}: {e}") from None
        extra = {a: b for a, b in it.items() if a not in ("id", "initial", "goal")}
        out.append(Problem(pid, ini, goal, extra))
    return out


def loads_problems(text: str, source: str = "<string>") -> list[Problem]:
    """Parse problems from a JSON string."""
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{source}: malformed JSON: {e}") from None
    return parse_problems(obj, source)


def load_problems(path) -> list[Problem]:
    """Read and validate a problem file."""
    with open(path, encoding="utf-8") as f:
        return loads_problems(f.read(), str(path))


def read_problems(path) -> list[dict]:
    """Read and validate a problem file (:func:`load_problems`) as plain dicts (``id``, ``initial``,
    ``goal``); an unreadable file is a ``ValueError`` naming it, like every other problem."""
    try:
        probs = load_problems(path)
    except OSError as e:
        raise ValueError(f"{path}: cannot read: {e.strerror}") from None
    return [{"id": p.id, "initial": p.initial, "goal": p.goal} for p in probs]


def dumps_problems(problems) -> str:
    """JSON text with one problem per line (diff-friendly, compact)."""
    lines = [json.dumps(p.to_json() if isinstance(p, Problem) else p, separators=(", ", ": "))
             for p in problems]
    return '{"problems": [\n' + ",\n".join(lines) + "\n]}\n"


def save_problems(problems, path) -> None:
    """Write problems (``Problem`` objects or dicts) to ``path``."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(dumps_problems(problems))


def _make(pid, kind, ini, goal) -> Problem:
    extra = {"n": int(ini.shape[0]), "kind": kind, "initial_towers": n_towers(ini),
             "goal_towers": n_towers(goal), "optimal": optimal_length(ini, goal)}
    return Problem(pid, ini, goal, extra)


def paper_set(rng: np.random.Generator, count: int = 130, n_range=(10, 30),
              max_towers: int = 15) -> list[Problem]:
    """Mixed problems: stratified initial towers, uniform random goals."""
    out = []
    for i in range(count):
        k = i % max_towers + 1
        n = int(rng.integers(max(n_range[0], k), n_range[1] + 1))
        ini = random_state_k(n, k, rng)
        goal = random_state(n, rng)
        out.append(_make(f"paper-{i:03d}", "mixed", ini, goal))
    return out


def _unstack_goal(ini, rng, flatten: bool) -> np.ndarray:
    """Cut each tower at a random height; blocks above the cut to the table."""
    goal = ini.copy()
    for t in towers(ini):
        cut = 1 if flatten else int(rng.integers(1, len(t) + 1))
        for b in t[cut:]:
            goal[b] = TABLE
    return goal


def unstack_set(rng: np.random.Generator, count: int = 40, n_range=(10, 30),
                max_towers: int = 15) -> list[Problem]:
    """Problems solvable with moves to the table only (see module docstring)."""
    out = []
    for i in range(count):
        k = i % max_towers + 1
        n = int(rng.integers(max(n_range[0], k + 1), n_range[1] + 1))  # k < n
        while True:  # resample until at least one block has to move
            ini = random_state_k(n, k, rng)
            goal = _unstack_goal(ini, rng, flatten=(i % 2 == 0))
            if np.any(goal != ini):
                break
        out.append(_make(f"unstack-{i:03d}", "unstack", ini, goal))
    return out


def stack_set(rng: np.random.Generator, count: int = 40, n_range=(10, 30),
              max_towers: int = 15) -> list[Problem]:
    """Problems with every block initially on the table."""
    out = []
    for i in range(count):
        k = i % max_towers + 1
        n = int(rng.integers(max(n_range[0], k + 1), n_range[1] + 1))  # k < n
        ini = np.full(n, TABLE, dtype=np.int64)
        goal = random_state_k(n, k, rng)
        out.append(_make(f"stack-{i:03d}", "stack", ini, goal))
    return out


def build_benchmark_sets(out_dir, seed: int = 2025) -> dict[str, str]:
    """Write the three fixed sets into ``out_dir``; return ``{name: path}``.

    Each set has its own child generator of ``SeedSequence(seed)``, so the
    sets do not depend on each other's sizes.
    """
    os.makedirs(out_dir, exist_ok=True)
    ss = np.random.SeedSequence(seed).spawn(3)
    builders = {"paper_set": paper_set, "unstack_set": unstack_set, "stack_set": stack_set}
    paths = {}
    for (name, fn), child in zip(builders.items(), ss):
        path = os.path.join(out_dir, f"{name}.json")
        save_problems(fn(np.random.default_rng(child)), path)
        paths[name] = path
    return paths
