"""A compiled network: the estimation tick, every path gradient of G(g, a) and the selection of eq. (4).

:func:`compile` turns a validated :class:`~aicon_lite.core.spec.Spec` into a
:class:`Compiled` network unrolled over ``horizon`` ticks. Its path gradients come
from one of two exact backends that give the same numbers:

- ``"gated"`` (:mod:`aicon_lite.core.gated`): one gated backward pass per path
  under ``vmap``; for any network, also with large quantities (Blocks World);
- ``"jacobian"`` (:mod:`aicon_lite.core.jacobian`): products of local Jacobians
  after one forward pass; much faster for small dense quantities (the drawer's
  EKFs), where a backward pass per path repeats the same work.

Both feed :meth:`Compiled.select_from_gradients` (sum, candidate norms, eq. 4 or
the sum ablation). The jitted entry points take every toggle (which paths are
enabled, which regime inputs are frozen, steepest vs sum, the PRNG key) as an
*array input*, so switching an interconnection to passive or the mode to ``sum``
never retraces; ``trace_count`` counts traces.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .gated import GatedGradients
from .jacobian import JacobianGradients
from .select import MODES, Selection, group_norms, select
from .spec import NetworkError, Spec
from .unroll import PathInfo, UnrolledNetwork

__all__ = ["BACKENDS", "Compiled", "PathGradients", "PathInfo", "Toggles", "compile"]

BACKENDS = {"gated": GatedGradients, "jacobian": JacobianGradients}


class PathGradients(NamedTuple):
    """One decision: every path's gradient, their sum over enabled paths, and the selection.

    grads: dict action -> ``Float[P, *shape]`` (path p's gradient; zero for paths of other actions);
    total: dict action -> ``Float[*shape]``, the sum over enabled paths;
    selection: the chosen candidate (:class:`~aicon_lite.core.select.Selection`).
    """

    grads: dict
    total: dict
    selection: Selection


class Toggles(NamedTuple):
    """The switches of a decision as arrays: Bool[P] enabled paths, Float[R] regime flags, int32 mode."""

    enabled: jax.Array
    flags: jax.Array
    mode: jax.Array


def _mode(mode) -> int:
    if isinstance(mode, str):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
        return MODES[mode]
    if mode not in (0, 1):
        raise ValueError(f"mode must be 0 (steepest) or 1 (sum), got {mode!r}")
    return int(mode)


def _passive_key(passive) -> frozenset:
    if isinstance(passive, str):
        passive = (passive,)
    return frozenset(p if isinstance(p, str) else tuple(p) for p in passive)


class Compiled(UnrolledNetwork):
    """A validated network unrolled over ``horizon`` ticks, with compiled tick, decision and fused step.

    Build it with :func:`compile` (or :meth:`Network.build`). Structure (paths,
    toggles, the unrolled graph) is that of :class:`UnrolledNetwork`; ``backend``
    names how path gradients are computed (:data:`BACKENDS`).
    """

    def __init__(self, spec: Spec, horizon: int = 1, max_paths: int = 4096, backend: str = "gated"):
        if backend not in BACKENDS:
            raise NetworkError(f"backend must be one of {sorted(BACKENDS)}, got {backend!r}")
        super().__init__(spec, horizon, max_paths)
        self.backend = backend
        self._gradients = BACKENDS[backend](self)
        self._build_groups()
        self._toggle_cache: dict = {}
        self.trace_count = 0
        self._tick = jax.jit(self._tick_impl)
        self._decide = jax.jit(self._decide_impl)
        self._step = jax.jit(self._step_impl)

    def _build_groups(self) -> None:
        self.group_ids, self.group_offset, self.n_groups = {}, {}, {}
        off = 0
        for a in self.actions:
            size = int(np.prod(a.shape, dtype=int))
            if isinstance(a.groups, str):
                ids = np.zeros(size, np.int32) if a.groups == "whole" else np.arange(size, dtype=np.int32)
            else:
                ids = np.asarray(a.groups, np.int32).ravel()
            self.group_ids[a.name] = ids
            self.n_groups[a.name] = int(ids.max()) + 1 if size else 0
            self.group_offset[a.name] = off
            off += self.n_groups[a.name]

    # -- toggles --------------------------------------------------------------
    def toggles(self, passive=(), mode="steepest") -> Toggles:
        """Device arrays of :meth:`enabled`, :meth:`flags` and the mode, cached per (passive, mode)."""
        key = (_passive_key(passive), _mode(mode))
        if key not in self._toggle_cache:
            self._toggle_cache[key] = Toggles(jnp.asarray(self.enabled(passive)), jnp.asarray(self.flags(passive)),
                                              jnp.asarray(key[1], jnp.int32))
        return self._toggle_cache[key]

    # -- the estimation tick --------------------------------------------------
    def _tick_impl(self, state, action, sensed, flags):
        self.trace_count += 1
        self.check_inputs(state, action, sensed)
        cur = self.forward(action, state, sensed, flags, horizon=1, estimating=True)
        return {n: cur[n] for n in self.state_names}, cur

    def tick(self, state: dict, action: dict, sensed: dict, passive=()) -> tuple[dict, dict]:
        """One estimation tick (eq. 1-2) with the executed action.

        Returns (next state: the quantities read with ``prev``, every value of the
        tick: actions, sensed, computed quantities and the goal).
        """
        return self._tick(state, action, sensed, self.toggles(passive).flags)

    def unrolled_goal(self, action: dict, state: dict, sensed: dict, passive=()) -> jax.Array:
        """g after ``horizon`` ticks as a plain function of the action (``jax.grad`` of it sums all paths)."""
        self.check_inputs(state, action, sensed)
        return self.forward(action, state, sensed, jnp.asarray(self.flags(passive)))[self.goal_fn.name]

    # -- path gradients and selection -------------------------------------------
    def gradients_pure(self, state: dict, action: dict, sensed: dict, flags: jax.Array) -> dict:
        """Every path's gradient, dict action -> ``Float[P, *shape]``, with this network's backend.

        Pure, for use inside a caller's own jit; ``flags``: Float[R] regime flags.
        """
        return self._gradients(state, action, sensed, flags)

    def select_from_gradients(self, grads: dict, enabled: jax.Array, mode: jax.Array, key: jax.Array
                              ) -> PathGradients:
        """Sum, candidate norms and the selection of eq. (4) (or the sum ablation) from per-path gradients.

        grads: dict action -> ``Float[P, *shape]``; enabled: Bool[P]; mode: 0 steepest,
        1 sum; key: PRNG key for exact ties. Pure; shared by both backends.
        """
        en = enabled.astype(jnp.float32)
        total = {k: jnp.tensordot(en, v, axes=1) for k, v in grads.items()}
        norms, sums = [], []
        for a in self.actions:
            ids, G = jnp.asarray(self.group_ids[a.name]), self.n_groups[a.name]
            flat = grads[a.name].reshape(len(self.paths), -1)
            if isinstance(a.groups, str) and a.groups == "each":  # one element per group: |g|, no scatter
                norms.append(jnp.abs(flat))
                sums.append(jnp.abs(total[a.name].ravel()))
            else:
                norms.append(jax.vmap(lambda f: group_norms(f, ids, G))(flat))
                sums.append(group_norms(total[a.name].ravel(), ids, G))
        norms = jnp.concatenate(norms, axis=1) * en[:, None]
        sum_norms = jnp.concatenate(sums)
        path, group, norm = select(norms, sum_norms, enabled, mode, key)
        direction = {}
        for a in self.actions:
            ids = jnp.asarray(self.group_ids[a.name]) + self.group_offset[a.name]
            chosen = jnp.where(path >= 0, grads[a.name][jnp.maximum(path, 0)], total[a.name])
            direction[a.name] = jnp.where((ids == group).reshape(a.shape), chosen, 0.0)
        return PathGradients(grads, total, Selection(path, group, norm, norms, sum_norms, direction))

    def _decide_impl(self, state, action, sensed, enabled, flags, mode, key):
        self.trace_count += 1
        self.check_inputs(state, action, sensed)
        grads = self.gradients_pure(state, action, sensed, flags)
        return self.select_from_gradients(grads, enabled, mode, key)

    def decide(self, state: dict, action: dict, sensed: dict, *, mode=0, key=None, passive=(), enabled=None,
               flags=None) -> PathGradients:
        """All path gradients at ``state`` and ``action`` and the selected candidate (eq. 4 or the sum ablation).

        mode: ``"steepest"``/0 or ``"sum"``/1; passive: interconnections made passive
        (see :meth:`flags`); ``enabled``/``flags`` may be passed precomputed (from
        :meth:`enabled` / :meth:`flags`); key: PRNG key for exact ties (default key 0).
        """
        key = jax.random.PRNGKey(0) if key is None else key
        t = self.toggles(passive, mode)
        en = t.enabled if enabled is None else jnp.asarray(enabled)
        fl = t.flags if flags is None else jnp.asarray(flags)
        return self._decide(state, action, sensed, en, fl, t.mode, key)

    # -- one control tick in one call -------------------------------------------
    def _step_impl(self, state, action, sensed, decide_action, decide_sensed, toggles, key):
        self.trace_count += 1
        self.check_inputs(state, action, sensed)
        unknown = sorted(set(decide_sensed) - {s.name for s in self.sensed})
        if unknown:
            raise NetworkError(f"decide_sensed overrides {unknown}, which are not sensed quantities")
        cur = self.forward(action, state, sensed, jnp.zeros(len(self.regimes), jnp.float32), horizon=1,
                           estimating=True)
        nxt = {n: cur[n] for n in self.state_names}
        seen = {**sensed, **{k: jnp.asarray(v, jnp.result_type(sensed[k])) for k, v in decide_sensed.items()}}
        self.check_inputs(nxt, decide_action, seen)
        next_key, sub = jax.random.split(key)
        grads = self.gradients_pure(nxt, decide_action, seen, toggles.flags)
        out = self.select_from_gradients(grads, toggles.enabled, toggles.mode, sub)
        return nxt, cur, out, next_key

    def step_pure(self, state: dict, action: dict, sensed: dict, decide_action: dict, decide_sensed: dict,
                  toggles: Toggles, key: jax.Array) -> tuple[dict, dict, PathGradients, jax.Array]:
        """:meth:`step` as a pure function, for use inside a caller's own jit (e.g. with a control law)."""
        return self._step_impl(state, action, sensed, decide_action, decide_sensed, toggles, key)

    def step(self, state: dict, action: dict, sensed: dict, decide_action: dict, *, key: jax.Array,
             decide_sensed: dict | None = None, mode=0, passive=(), toggles: Toggles | None = None
             ) -> tuple[dict, dict, PathGradients, jax.Array]:
        """One control tick in one compiled call: estimate with the executed action, then decide (eq. 1-4).

        Runs the estimation tick with ``action`` and the world's ``sensed`` values
        (as :meth:`tick`; the estimator itself is never ablated), splits ``key`` into
        ``(next_key, sub)`` and decides at the new state from ``decide_action`` (e.g.
        all zeros: eq. 3 from rest), with ``sensed`` updated by ``decide_sensed`` (e.g.
        ``{"real": 0.0}``: predicted measurements), ``passive``/``mode`` (or
        precomputed ``toggles``) and ``sub``. The same numbers as ``tick`` followed by
        ``decide(next_state, decide_action, sensed | decide_sensed, key=sub)``, up to
        XLA's rounding, in one dispatch.

        Returns (next state, every value of the estimation tick, the decision's
        :class:`PathGradients`, next_key).
        """
        t = self.toggles(passive, mode) if toggles is None else toggles
        return self._step(state, action, sensed, decide_action, decide_sensed or {}, t, key)


def compile(spec: Spec, horizon: int = 1, max_paths: int = 4096, backend: str = "gated") -> Compiled:
    """Validate ``spec`` and unroll it over ``horizon`` ticks into a :class:`Compiled` network.

    max_paths: bound on the number of paths (a :class:`NetworkError` beyond it);
    backend: ``"gated"`` or ``"jacobian"`` (see the module docstring).
    """
    spec.validate()
    return Compiled(spec, horizon=horizon, max_paths=max_paths, backend=backend)
