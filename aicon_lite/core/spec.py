"""The frozen declaration of an AICON network: quantities, the functions that compute them, and its checks.

An AICON network (Mengers & Brock 2025, §III) is a set of *components*, recursive
estimators ``x_t = f(x_{t-1}; c_1..c_N)`` (eq. 1), joined by *active
interconnections* ``c(x_1..x_M)`` (eq. 2) whose information exchange depends on
the system state (their *regime* inputs, e.g. ``p_visible``). A *goal* is a
differentiable scalar cost of some quantities, and *action signals* are the
inputs that gradient descent adjusts (eq. 3).

Two levels describe the same network:

- :class:`Quantity`: one node (a value with a fixed shape). Drawings, paths and
  path labels speak of quantities.
- :class:`Function`: one function evaluated once per tick. Usually it computes
  one quantity; a Gaussian estimator computes its mean and covariance together
  (one update, several outputs). Every output stays its own quantity with edges
  from every input of the function, so a path enters a function through one
  input and leaves it through one output.

Inputs are read in the same tick (``"x"``) or from the previous tick
(``prev("x")``). :meth:`Spec.graph` is the :class:`networkx.DiGraph` with
quantities as nodes and "is read by" edges (attribute ``lag`` = 0 or 1).
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import networkx as nx
import numpy as np

KINDS = ("action", "sensed", "component", "connection", "goal")


class NetworkError(ValueError):
    """A network declaration is invalid; the message names the culprit."""


class Prev(NamedTuple):
    """Reference to a quantity's value in the previous tick (``x_{t-1}`` in eq. 1)."""

    name: str


def prev(name: str) -> Prev:
    """Read ``name`` from the previous tick: ``prev("x")`` in a component's inputs is ``x_{t-1}``."""
    return Prev(name)


Input = str | Prev


def _input_name(i: Input) -> str:
    """The quantity an input reads, whether in this tick (``"x"``) or the previous one (``prev("x")``)."""
    return i.name if isinstance(i, Prev) else i


class Quantity(NamedTuple):
    """One node of the network.

    kind: ``"action"`` (signal adjusted by eq. 3), ``"sensed"`` (given by the world
    each tick, never differentiated), ``"component"`` (recursive estimator, eq. 1),
    ``"connection"`` (active interconnection, eq. 2) or ``"goal"`` (scalar cost).
    fn: this quantity's value as a function of ``inputs``. For one output of a
    function with several outputs it is that output alone (``joint(*args)[k]``);
    the network itself evaluates ``joint`` once per tick.
    outputs, joint: only for a function with several outputs: the names it
    computes, in order (this one among them), and the function returning one
    value per name.
    """

    name: str
    kind: str
    shape: tuple[int, ...]
    fn: Callable[..., jax.Array] | None = None
    inputs: tuple[Input, ...] = ()
    regime: tuple[str, ...] = ()  # inputs that set the function's regime (toggleable)
    passive: tuple[tuple[str, Any], ...] = ()  # regime input -> frozen value when passive
    groups: Any = "whole"  # action only: "whole", "each" or an int array of group ids
    nominal: Callable[..., jax.Array] | None = None  # action only: value in unrolled ticks > 0
    doc: str = ""
    outputs: tuple[str, ...] = ()
    joint: Callable[..., tuple] | None = None


class Function(NamedTuple):
    """A function of the network, evaluated once per tick: a component's update, a connection or the goal.

    name: the name it goes by in regimes and toggles (its first output).
    outputs: the quantities it computes, in order. Calling it returns a tuple with
    one value per output, whether it has one output or several.
    """

    name: str
    kind: str
    outputs: tuple[str, ...]
    fn: Callable[..., Any]
    inputs: tuple[Input, ...]
    regime: tuple[str, ...]
    passive: tuple[tuple[str, Any], ...]
    several: bool  # fn returns a tuple (declared with several output names)

    def __call__(self, *args: jax.Array) -> tuple[jax.Array, ...]:
        out = self.fn(*args)
        return tuple(out) if self.several else (out,)


def _output_of(joint: Callable[..., tuple], k: int) -> Callable[..., jax.Array]:
    """Output ``k`` of a function with several outputs, as a function of the same inputs."""
    def fn(*args):
        return joint(*args)[k]
    return fn


class Spec(NamedTuple):
    """The frozen declaration: quantities in declaration order (outputs of one function side by side)."""

    quantities: tuple[Quantity, ...]

    @property
    def by_name(self) -> dict[str, Quantity]:
        return {q.name: q for q in self.quantities}

    def of_kind(self, *kinds: str) -> list[Quantity]:
        return [q for q in self.quantities if q.kind in kinds]

    @property
    def computed(self) -> list[Quantity]:
        return self.of_kind("component", "connection")

    @property
    def goal(self) -> Quantity:
        return self.of_kind("goal")[0]

    @property
    def state_names(self) -> list[str]:
        """Quantities read with ``prev``: the recursive state carried from tick to tick."""
        names = {i.name for q in self.quantities for i in q.inputs if isinstance(i, Prev)}
        return [q.name for q in self.quantities if q.name in names]

    def functions(self) -> list[Function]:
        """Every computed function and the goal, once each, in declaration order."""
        out: list[Function] = []
        seen: set[str] = set()
        for q in self.quantities:
            if q.kind not in ("component", "connection", "goal") or q.name in seen:
                continue
            if q.outputs:
                f = Function(q.outputs[0], q.kind, q.outputs, q.joint, q.inputs, q.regime, q.passive, True)
            else:
                f = Function(q.name, q.kind, (q.name,), q.fn, q.inputs, q.regime, q.passive, False)
            seen.update(f.outputs)
            out.append(f)
        return out

    def function_order(self) -> list[Function]:
        """Computed functions (not the goal) in within-tick dependency order, ties by declaration."""
        funcs = [f for f in self.functions() if f.kind != "goal"]
        owner = {o: f.name for f in funcs for o in f.outputs}
        names = [f.name for f in funcs]
        g = nx.DiGraph()
        g.add_nodes_from(names)
        for f in funcs:
            for i in f.inputs:
                if not isinstance(i, Prev) and i in owner:
                    g.add_edge(owner[i], f.name)
        by = {f.name: f for f in funcs}
        return [by[n] for n in nx.lexicographical_topological_sort(g, key=names.index)]

    def graph(self) -> nx.DiGraph:
        """Quantities as nodes (attrs ``kind``, ``shape``, ``function``), edges input -> reader (``lag``, ``regime``).

        A function with several outputs gives edges from each of its inputs to each
        of its outputs; ``function`` names the function that computes a node.
        """
        g = nx.DiGraph()
        for q in self.quantities:
            g.add_node(q.name, kind=q.kind, shape=q.shape, function=q.outputs[0] if q.outputs else q.name)
        for q in self.quantities:
            for i in q.inputs:
                src = _input_name(i)
                lag = int(isinstance(i, Prev))
                if g.has_edge(src, q.name):  # both x and prev(x): keep lag 0 for layout
                    g.edges[src, q.name]["lag"] = min(lag, g.edges[src, q.name]["lag"])
                    continue
                g.add_edge(src, q.name, lag=lag, regime=src in q.regime)
        return g

    # -- checks -------------------------------------------------------------
    def validate(self) -> None:
        """Raise :class:`NetworkError` naming the culprit for any malformed declaration."""
        by = self.by_name
        if len(by) != len(self.quantities):
            names = [q.name for q in self.quantities]
            dup = sorted({n for n in names if names.count(n) > 1})
            raise NetworkError(f"duplicate quantity names: {dup}")
        goals = self.of_kind("goal")
        if len(goals) != 1:
            raise NetworkError(f"a network needs exactly one goal, found {len(goals)}: {[q.name for q in goals]}")
        if not self.of_kind("action"):
            raise NetworkError("a network needs at least one action signal")
        for q in self.quantities:
            if q.kind not in KINDS:
                raise NetworkError(f"{q.name!r}: unknown kind {q.kind!r}; one of {KINDS}")
            if any(int(s) < 0 for s in q.shape):
                raise NetworkError(f"{q.name!r}: negative dimension in shape {q.shape}")
            self._check_siblings(q, by)
            for i in q.inputs:
                src = _input_name(i)
                if src not in by:
                    raise NetworkError(f"{q.name!r} reads unknown quantity {src!r}")
                if by[src].kind == "goal":
                    raise NetworkError(f"{q.name!r} reads the goal {src!r}; goals are sinks")
                if isinstance(i, Prev) and by[src].kind not in ("component", "connection"):
                    raise NetworkError(f"{q.name!r} reads prev({src!r}) but {src!r} is a {by[src].kind}; "
                                       "only estimated quantities have a previous value")
            names = [_input_name(i) + ("@prev" if isinstance(i, Prev) else "") for i in q.inputs]
            if len(set(names)) != len(names):
                raise NetworkError(f"{q.name!r} lists an input twice: {names}")
            for r in q.regime:
                if r not in [_input_name(i) for i in q.inputs]:
                    raise NetworkError(f"{q.kind} {q.name!r}: regime input {r!r} is not among its inputs")
            for r, _ in q.passive:
                if r not in q.regime:
                    raise NetworkError(f"{q.kind} {q.name!r}: passive value for {r!r}, which is not a regime input")
        # algebraic loops: same-tick reads must form a DAG (a loop between functions is one between quantities,
        # since every output of a function reads all of its inputs)
        g = nx.DiGraph()
        for q in self.quantities:
            for i in q.inputs:
                if not isinstance(i, Prev):
                    g.add_edge(i, q.name)
        try:
            cycle = nx.find_cycle(g)
        except nx.NetworkXNoCycle:
            cycle = None
        if cycle:
            loop = " -> ".join([e[0] for e in cycle] + [cycle[0][0]])
            raise NetworkError(f"algebraic loop within one tick: {loop} (read one of them with prev())")
        self._check_shapes()
        self._check_passive_values()
        # a goal must be reachable from some action (through any number of ticks)
        full = self.graph()
        goal = self.goal.name
        if not any(nx.has_path(full, a.name, goal) for a in self.of_kind("action")):
            raise NetworkError(f"goal {goal!r} has no path to any action signal "
                               f"(it reads {[_input_name(i) for i in self.goal.inputs]})")

    @staticmethod
    def _check_siblings(q: Quantity, by: dict[str, Quantity]) -> None:
        """The outputs of one function are all declared, with the same function, inputs and regime."""
        if not q.outputs:
            return
        if q.name not in q.outputs or q.joint is None:
            raise NetworkError(f"{q.name!r}: outputs {q.outputs} must include it and come with their joint function")
        for o in q.outputs:
            s = by.get(o)
            if s is None:
                raise NetworkError(f"{q.kind} {q.outputs}: output {o!r} is not declared")
            if (s.outputs, s.joint, s.inputs, s.regime, s.passive, s.kind) != \
                    (q.outputs, q.joint, q.inputs, q.regime, q.passive, q.kind):
                raise NetworkError(f"{q.kind} {q.outputs}: outputs {q.name!r} and {o!r} disagree on their "
                                   "function, inputs, kind or regime (declare them in one call)")

    def _check_shapes(self) -> None:
        by = self.by_name
        for f in self.functions():
            args = [jax.ShapeDtypeStruct(by[_input_name(i)].shape, jnp.float32) for i in f.inputs]
            label = f"{f.kind} {f.outputs if f.several else f.name!r}"
            try:
                out = jax.eval_shape(f.fn, *args)
            except Exception as e:  # noqa: BLE001 - re-raised with the culprit named
                shapes = {(_input_name(i)): by[_input_name(i)].shape for i in f.inputs}
                raise NetworkError(f"{label} fails on its declared input shapes {shapes}: {e}") from e
            if f.several:
                if not isinstance(out, (tuple, list)):
                    got = tuple(getattr(out, "shape", ()))
                    raise NetworkError(f"{label} must return a tuple of {len(f.outputs)} values, one per output, "
                                       f"got a single value of shape {got}")
                if len(out) != len(f.outputs):
                    raise NetworkError(f"{label} returns {len(out)} values, declared {len(f.outputs)} outputs")
                outs = list(out)
            else:
                outs = [out]
            for name, o in zip(f.outputs, outs):
                got = tuple(getattr(o, "shape", ()))
                if got != by[name].shape:
                    what = f"output {name!r} of {label}" if f.several else label
                    raise NetworkError(f"shape mismatch: {what} returns shape {got}, declared {by[name].shape}")
        for a in self.of_kind("action"):
            if not isinstance(a.groups, str):
                gid = np.asarray(a.groups)
                if gid.shape != a.shape or not np.issubdtype(gid.dtype, np.integer) or (gid.size and gid.min() < 0):
                    raise NetworkError(f"action {a.name!r}: groups must be non-negative ints of shape {a.shape}")
            elif a.groups not in ("whole", "each"):
                raise NetworkError(f"action {a.name!r}: groups must be 'whole', 'each' or an int array")

    def _check_passive_values(self) -> None:
        """A frozen value must broadcast to the shape of the input it replaces."""
        by = self.by_name
        for q in self.computed:
            for r, v in q.passive:
                shape = by[r].shape
                try:
                    np.broadcast_to(np.asarray(v, np.float32), shape)
                except (ValueError, TypeError) as e:
                    raise NetworkError(f"{q.kind} {q.name!r}: passive value for {r!r} has shape "
                                       f"{np.shape(v)}, which does not broadcast to {shape}") from e
