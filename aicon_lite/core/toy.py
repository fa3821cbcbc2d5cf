"""A toy AICON network: reach a target behind a door.

One dimension. An agent at ``x`` (starting at 0) must reach the target at
``x = 1``; a closed door at ``x = 0.5`` blocks the corridor, and the agent can
push it open only while it is within reach of the door. Quantities (paper §III):

- actions ``v`` (walking velocity) and ``push`` (pushing the door), adjusted by eq. 3;
- component ``x``: position, ``x_t = x_{t-1} + dt v_t passable_t`` (eq. 1);
- component ``door``: openness in [0, 1], ``door_t = door_{t-1} + dt push_t reach_t``;
- connection ``reach(x_{t-1})``: can the agent touch the door from here?
- active connection ``passable(x_{t-1}, door_t)``: 1 in front of the door, the
  door's openness beyond it (eq. 2). Its *regime* input is ``door``.
- goal ``g = (x - 1)^2``.

Within two ticks three paths reach the actions: ``v → x → g`` ("walk to the
target", which vanishes at the closed door), ``v → x → passable → x → g`` ("don't
press into the wall", the opposite sign) and ``push → door → passable → x → g``
("open the door", a subgoal through the regime of ``passable``, non-zero only
within reach). Steepest descent (eq. 4) walks, then pushes, then walks again;
the sum adds the two opposing walking paths, which partly cancel. Making
``passable`` passive (``door`` frozen: its value still flows, its gradient does
not) deletes the subgoal path and the agent waits at the door. The toy's world
is the network itself, so ablations change only the decisions, not the physics.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .network import Network
from .select import MODES, descend
from .spec import prev

TARGET, DOOR = 1.0, 0.5
DT = 0.1
NOMINAL = {"v": 1.0, "push": 1.0}  # probe actions in the unrolled tick ("if I walked / pushed")


def _passable(x, door):
    beyond = jax.nn.sigmoid((x - (DOOR - 0.05)) / 0.02)  # ~1 once the agent reaches the door
    return 1.0 - beyond * (1.0 - door)


@lru_cache(maxsize=None)
def toy_network(horizon: int = 2):
    """Declare and compile the toy network (see the module docstring); cached, it is immutable."""
    net = Network()
    net.action("v", (), nominal=lambda s: jnp.asarray(NOMINAL["v"]), doc="walking velocity")
    net.action("push", (), nominal=lambda s: jnp.asarray(NOMINAL["push"]), doc="push the door")
    net.connection("reach", lambda x: jnp.exp(-((x - DOOR) / 0.15) ** 2), inputs=(prev("x"),), shape=(),
                   doc="door within reach")
    net.component("door", lambda d, u, r: jnp.clip(d + DT * u * r, 0.0, 1.0),
                  inputs=(prev("door"), "push", "reach"), shape=(), doc="door openness")
    net.connection("passable", _passable, inputs=(prev("x"), "door"), shape=(), regime=("door",),
                   doc="can the agent move here?")
    net.component("x", lambda x, v, p: x + DT * v * p, inputs=(prev("x"), "v", "passable"), shape=(),
                  doc="agent position")
    net.goal("g", lambda x: (x - TARGET) ** 2, inputs=("x",), doc="reach the target")
    return net.build(horizon=horizon)


def initial_state(x: float = 0.0, door: float = 0.0) -> dict:
    return {"x": jnp.asarray(x, jnp.float32), "door": jnp.asarray(door, jnp.float32)}


class ToyLog(NamedTuple):
    """One run of the toy: per tick position, door, winning path (-1 = sum), every path's norm."""

    x: np.ndarray
    door: np.ndarray
    v: np.ndarray
    path: np.ndarray
    norms: np.ndarray
    reason: str


def run_toy(mode: str = "steepest", passive=(), steps: int = 200, gain: float = 20.0, max_step: float = 0.5,
            seed: int = 0, x0: float = 0.0, door0: float = 0.0, tol: float = 0.02) -> ToyLog:
    """Drive the agent with eq. (3)-(4) for at most ``steps`` ticks; stops early at the target.

    steepest: only the winning (path, action) candidate moves its action;
    sum: every action descends the sum of all its path gradients.
    """
    net = toy_network()
    state = initial_state(x0, door0)
    act = {"v": jnp.asarray(0.0), "push": jnp.asarray(0.0)}
    key = jax.random.PRNGKey(seed)
    en, fl = net.enabled(passive), net.flags(passive)
    xs, ds, vs, ps, ns = [], [], [], [], []
    reason = f"step bound {steps} reached"
    for _ in range(steps):
        key, sub = jax.random.split(key)
        out = net.decide(state, act, {}, mode=MODES[mode], key=sub, enabled=en, flags=fl)
        grad = out.total if mode == "sum" else out.selection.direction
        act = {k: jnp.clip(descend(act[k], grad[k], gain, max_step), -1.0, 1.0) for k in act}
        state, _ = net.tick(state, act, {})  # the world itself is not ablated
        xs.append(float(state["x"])), ds.append(float(state["door"])), vs.append(float(act["v"]))
        ps.append(int(out.selection.path)), ns.append(np.asarray(out.selection.norms).max(axis=1))
        if abs(xs[-1] - TARGET) < tol:
            reason = "goal reached"
            break
    return ToyLog(np.array(xs), np.array(ds), np.array(vs), np.array(ps), np.array(ns), reason)
