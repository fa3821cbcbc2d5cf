"""Declaring an AICON network: actions, sensed values, components, active interconnections, a goal.

:class:`Network` is the mutable builder users write to (paper §III: components,
eq. 1; active interconnections, eq. 2; the goal and the action signals of eq. 3).
It checks each declaration as it comes and :meth:`Network.build` freezes it into
a :class:`~aicon_lite.core.spec.Spec` and compiles it
(:func:`aicon_lite.core.paths.compile`). The declaration types live in
:mod:`aicon_lite.core.spec` and are re-exported here.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import jax

from .paths import BACKENDS, Compiled, compile
from .spec import Function, Input, NetworkError, Prev, Quantity, Spec, _input_name, _output_of, prev

__all__ = ["BACKENDS", "Compiled", "Function", "Input", "Network", "NetworkError", "Prev", "Quantity", "Spec",
           "_input_name", "compile", "prev"]


def _is_shape(s: Any) -> bool:
    try:
        return all(isinstance(int(d), int) for d in s) and not isinstance(s, str)
    except (TypeError, ValueError):
        return False


class Network:
    """Mutable builder for an AICON network; ``build()`` freezes, validates and compiles it.

    Example (the 1-D toy of :mod:`aicon_lite.core.toy`)::

        net = Network()
        net.action("v", ())
        net.component("x", lambda x, v, p: x + 0.1 * v * p, inputs=(prev("x"), "v", "passable"), shape=())
        net.connection("passable", passable, inputs=(prev("x"), "door"), shape=(), regime=("door",))
        ...
        net.goal("g", lambda x: (x - 1.0) ** 2, inputs=("x",))

    A Gaussian estimator updates its mean and covariance in one function with two
    outputs (evaluated once per tick; each output is its own quantity)::

        net.component(("x_h", "Sigma_h"), update, inputs=(prev("x_h"), prev("Sigma_h"), "z"),
                      shape=((3,), (3, 3)))
    """

    def __init__(self) -> None:
        self._q: dict[str, Quantity] = {}

    # -- declarations -------------------------------------------------------
    def _add(self, q: Quantity) -> Quantity:
        if not isinstance(q.name, str) or not q.name:
            raise NetworkError(f"quantity name must be a non-empty string, got {q.name!r}")
        if q.name in self._q:
            raise NetworkError(f"duplicate name {q.name!r}: already declared as a {self._q[q.name].kind}")
        self._q[q.name] = q
        return q

    def action(self, name: str, shape: Sequence[int], *, groups: Any = "whole",
               nominal: Callable[..., jax.Array] | None = None, doc: str = "") -> Quantity:
        """An action signal ``a`` (eq. 3).

        groups: how candidates are formed (eq. 4 picks the steepest *candidate*):
        ``"whole"`` (the whole vector is one candidate, e.g. a 6-D twist), ``"each"``
        (every element is its own candidate, e.g. one Blocks World move each) or an
        int array of group ids with the action's shape.
        nominal: ``f(known: dict) -> value`` used for this action in unrolled ticks
        after the first (not differentiated), where ``known`` holds the current
        state and sensed values; default: the current action value.
        """
        return self._add(Quantity(name, "action", self._shape(name, shape), groups=groups, nominal=nominal,
                                  doc=doc))

    def sensed(self, name: str, shape: Sequence[int], doc: str = "") -> Quantity:
        """A sensor value given by the world each tick (held fixed in unrolled ticks)."""
        return self._add(Quantity(name, "sensed", self._shape(name, shape), doc=doc))

    def component(self, name: str | Sequence[str], fn: Callable[..., Any], inputs: Sequence[Input],
                  shape: Sequence[int] | Sequence[Sequence[int]], *, regime: Sequence[str] = (),
                  passive: dict[str, Any] | None = None, doc: str | Sequence[str] = "", phased: bool = False
                  ) -> Quantity | tuple[Quantity, ...]:
        """A recursive estimator ``x_t = f(x_{t-1}; c...)`` (eq. 1); usually reads ``prev(name)``.

        name: one name, or a tuple of names for an update with several outputs
        (e.g. ``("x_h", "Sigma_h")`` for a Gaussian's mean and covariance); then
        ``fn`` returns a tuple with one value per name, ``shape`` is a tuple of
        shapes (``((3,), (3, 3))``) and ``doc`` one string or one per name.
        ``fn`` is evaluated once per tick for all its outputs.
        ``regime``/``passive`` as for :meth:`connection`: an estimator whose update
        is switched by another quantity (e.g. a measurement weighted by
        ``p_visible``) is itself an active interconnection of the two.
        phased: ``fn`` takes a keyword ``estimating`` (a Python bool): ``True`` in the
        estimation tick, ``False`` in decisions, where measurements are predicted (an
        update that only real evidence triggers then exists in the tick alone).
        Returns the new quantity, or the tuple of them for several outputs.
        """
        return self._computed("component", name, fn, inputs, shape, regime, passive, doc, phased)

    def connection(self, name: str | Sequence[str], fn: Callable[..., Any], inputs: Sequence[Input],
                   shape: Sequence[int] | Sequence[Sequence[int]], *, regime: Sequence[str] = (),
                   passive: dict[str, Any] | None = None, doc: str | Sequence[str] = "", phased: bool = False
                   ) -> Quantity | tuple[Quantity, ...]:
        """An active interconnection ``c(x_1..x_M)`` (eq. 2).

        regime: names of inputs whose value switches how information flows (e.g.
        ``p_visible``); making the connection *passive* freezes them: their value is
        replaced by ``passive[input]`` if given (else kept, without gradient) and no
        gradient path runs through them. For a function with several outputs the
        regime belongs to the function: freezing an input freezes it for every
        output. ``name``/``shape``/``doc``/``phased`` as for :meth:`component`.
        """
        return self._computed("connection", name, fn, inputs, shape, regime, passive, doc, phased)

    def goal(self, name: str, fn: Callable[..., jax.Array], inputs: Sequence[Input], doc: str = "") -> Quantity:
        """A goal: differentiable scalar cost of quantities at the last unrolled tick."""
        if not isinstance(name, str):
            raise NetworkError(f"a goal has one name and one scalar output, got name {name!r}")
        return self._add(Quantity(name, "goal", (), fn, tuple(inputs), doc=doc))

    def _computed(self, kind, name, fn, inputs, shape, regime, passive, doc, phased=False):
        if not callable(fn):
            raise NetworkError(f"{kind} {name!r}: fn must be callable, got {type(fn).__name__}")
        regime = (regime,) if isinstance(regime, str) else tuple(regime)
        passive = tuple((passive or {}).items())
        if isinstance(name, str):
            return self._add(Quantity(name, kind, self._shape(name, shape), fn, tuple(inputs), regime, passive,
                                      doc=doc, phased=bool(phased)))
        names = tuple(name)
        if not names:
            raise NetworkError(f"{kind}: the tuple of output names is empty")
        bad = [n for n in names if not isinstance(n, str) or not n]
        if bad:
            raise NetworkError(f"{kind} {names}: output names must be non-empty strings, got {bad}")
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise NetworkError(f"{kind} {names}: output {dup[0]!r} is listed twice")
        for n in names:
            if n in self._q:
                raise NetworkError(f"duplicate name {n!r}: already declared as a {self._q[n].kind}")
        shapes = tuple(shape) if not isinstance(shape, str) else ()
        if _is_shape(shapes) or len(shapes) != len(names) or not all(_is_shape(s) for s in shapes):
            raise NetworkError(f"{kind} {names}: give one shape per output, e.g. shape=((3,), (3, 3)); "
                               f"got shape={shape!r} for {len(names)} outputs")
        docs = (doc,) * len(names) if isinstance(doc, str) else tuple(doc)
        if len(docs) != len(names):
            raise NetworkError(f"{kind} {names}: doc must be one string or one per output, got {len(docs)}")
        out = tuple(Quantity(n, kind, self._shape(n, s), _output_of(fn, k), tuple(inputs), regime, passive,
                             doc=d, outputs=names, joint=fn, phased=bool(phased))
                    for k, (n, s, d) in enumerate(zip(names, shapes, docs)))
        for q in out:
            self._add(q)
        return out

    @staticmethod
    def _shape(name: str, shape: Any) -> tuple[int, ...]:
        if not _is_shape(shape):
            raise NetworkError(f"{name!r}: shape must be a tuple of ints, got {shape!r}")
        return tuple(int(s) for s in shape)

    # -- freezing -----------------------------------------------------------
    def spec(self) -> Spec:
        """The declaration so far as a frozen :class:`Spec` (not yet validated)."""
        return Spec(tuple(self._q.values()))

    def build(self, horizon: int = 1, max_paths: int = 4096, backend: str = "gated") -> Compiled:
        """Validate the declaration and compile it over ``horizon`` ticks (see :func:`aicon_lite.core.paths.compile`).

        backend: how the path gradients are computed, ``"gated"`` (edge gating, for
        any network, also with large quantities) or ``"jacobian"`` (products of local
        Jacobians, faster for small dense quantities); both give the same numbers.
        """
        return compile(self.spec(), horizon=horizon, max_paths=max_paths, backend=backend)
