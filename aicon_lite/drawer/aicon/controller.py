"""The AICON loop for the drawer (paper §V): estimate from the observation, decide, descend.

One control tick is one compiled call (:meth:`Decider.step`):

1. **estimate**: one tick of the network in its estimation phase with the executed action
   and the world's measurements (only the :class:`~aicon_lite.drawer.observation.Observation`
   is read; ground truth never enters);
2. **decide**: every path gradient of the network unrolled over two ticks in its decision
   phase (predicted measurements), from rest, and the steepest candidate (eq. 4), or the
   sum of all enabled paths (the ablation);
3. **descend**: eq. 3 from rest, ``a = -k grad``, each action part (linear, angular, hand)
   capped at 1 (the speed caps). The gain is large, so the robot moves at the cap along
   the steepest gradient and slows only where the gradient vanishes (the paper's authors'
   robot also moves at constant speed). With ``step_adapt`` each part's step is then
   halved when the same path reverses it and grown back by 1.2 when it agrees (the sign
   rule of Rprop, Riedmiller & Braun 1993): at the cap a step cannot land closer to an
   optimum than one tick's motion, and the dither around the grasp pose would otherwise
   keep the hand's gradient from winning. This adaptation is ours, not the paper's; the
   ``-plain`` controllers leave it out.
4. **check**: a non-finite value or a diverging covariance stops the run with a reason.

The prior comes from the scenario (:func:`prior_belief`): the true closed handle position
and axis plus the scenario's stated offsets; after the reset no ground truth is used.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ...core.select import MODES
from . import adapters as A
from . import network as NW
from .params import DEFAULT, DrawerParams

#: the named AICON controllers and their settings (the ablations of fig. 6; ``-plain``: no step adaptation)
VARIANTS = {"aicon": {}, "aicon-sum": {"mode": "sum"}, "aicon-reduced": {"passive": NW.REDUCED},
            "aicon-plain": {"step_adapt": False}, "aicon-sum-plain": {"mode": "sum", "step_adapt": False}}
CONTROLLERS = tuple(VARIANTS)
STEP_DOWN, STEP_UP, STEP_MIN = 0.5, 1.2, 1.0 / 32  #: step-scale factors on a reversal / agreement, and the floor
GAIN = 1e10                                        #: eq. 3's gain: in practice "at the cap"
#: why a run stops (the controller's own checks), by code
STOPS = ("", "estimator diverged: a value is not finite", "estimator diverged: trace(Sigma_drawer) > 1 m^2",
         "estimator diverged: |q| > 2 m")
LOGGED = ("x_drawer", "Sigma_drawer", "p_visible", "p_grasped", "x_kin", "Sigma_kin", "x_hand", "w_det", "w_grasp")


def enable_compile_cache() -> None:
    """Persistent XLA cache so that worker processes and tests do not recompile (seconds each)."""
    path = os.environ.get("AICON_JAX_CACHE", os.path.expanduser("~/.cache/aicon_lite_jax"))
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


class StepState(NamedTuple):
    """Eq. 3's step adaptation: last winning path, its descent direction (7,), the scales of the three parts (3,)."""

    path: jax.Array
    direction: jax.Array
    scale: jax.Array


def step_scale(a: jax.Array, path: jax.Array, s: StepState) -> tuple[jax.Array, StepState]:
    """Scale each action part (linear, angular, hand) by sign agreement with the same path's last step.

    A part whose direction reverses while the same path wins halves its step (down to
    ``STEP_MIN``); an agreeing one grows it back by ``STEP_UP`` up to 1. Another path
    winning is another subgoal: it starts at the full step.
    """
    parts = (slice(0, 3), slice(3, 6), slice(6, 7))
    same = path == s.path
    dots = jnp.stack([a[p] @ s.direction[p] for p in parts])
    scale = jnp.where(dots < 0, jnp.maximum(STEP_MIN, s.scale * STEP_DOWN),
                      jnp.where(dots > 0, jnp.minimum(1.0, s.scale * STEP_UP), s.scale))
    scale = jnp.where(same, scale, jnp.ones(3))
    out = jnp.concatenate([a[p] * scale[k] for k, p in enumerate(parts)])
    return out, StepState(path, a, scale)


def _descend(g: jax.Array) -> jax.Array:
    """Eq. 3 from rest for one action part: ``-k g``, capped at norm 1."""
    n = jnp.sqrt(g @ g)
    return -g * jnp.minimum(GAIN, 1.0 / jnp.maximum(n, 1e-30))


class Decider:
    """The compiled control tick (estimate, decide, descend, check) of one parameter set, cached per process."""

    _cache: dict = {}

    def __init__(self, par: DrawerParams):
        enable_compile_cache()
        self.par = par
        self.net = NW.build(par)
        self._step = jax.jit(self._impl)

    @classmethod
    def of(cls, par: DrawerParams = DEFAULT) -> "Decider":
        if par not in cls._cache:
            cls._cache[par] = cls(par)
        return cls._cache[par]

    def _impl(self, state, action, sensed, toggles, adapt, key, steps: StepState):
        zero = {k: jnp.zeros_like(v) for k, v in action.items()}
        state, vals, out, key = self.net.step_pure(state, action, sensed, zero, {}, toggles, key)
        sel, mode = out.selection, toggles.mode
        grad = jax.tree.map(lambda t, d: jnp.where(mode == MODES["sum"], t, d), out.total, sel.direction)
        g_ee, g_h = grad["a_ee"], grad["a_hand"]
        a7 = jnp.concatenate([_descend(g_ee[:3]), _descend(g_ee[3:]), _descend(g_h)])
        xh = vals["x_hand"][0]  # keep the hand command inside [0, 1]: no push against the end stops
        a7 = a7.at[6].set(jnp.where(((xh >= 1.0) & (a7[6] > 0)) | ((xh <= 0.0) & (a7[6] < 0)), 0.0, a7[6]))
        path = jnp.where(mode == MODES["sum"], -1, sel.path)
        scaled, new_steps = step_scale(a7, path, steps)
        a7 = jnp.where(adapt, scaled, a7)
        steps = jax.tree.map(lambda n, o: jnp.where(adapt, n, o), new_steps, steps)
        finite = jnp.all(jnp.stack([jnp.all(jnp.isfinite(v)) for v in jax.tree.leaves(vals)] + [jnp.all(jnp.isfinite(a7))]))
        stop = jnp.where(~finite, 1, jnp.where(jnp.trace(vals["Sigma_drawer"]) > 1.0, 2,
                                              jnp.where(jnp.abs(vals["x_kin"][2]) > 2.0, 3, 0)))
        a7 = jnp.where(stop > 0, 0.0, a7)
        report = {"a": a7, "path": sel.path, "group": sel.group, "norms": sel.norms.max(axis=1), "stop": stop,
                  **{k: vals[k] for k in LOGGED}}
        return state, {"a_ee": a7[:6], "a_hand": a7[6:]}, key, steps, report

    def step(self, state, action, sensed, toggles, adapt, key, steps):
        return self._step(state, action, sensed, toggles, jnp.asarray(adapt), key, steps)


def prior_belief(scenario, info0):
    """The estimator's prior as the scenario defines it (true handle and axis + stated offsets).

    Returns ``(handle mean, handle cov, (phi, theta), axis cov, q0)``: the handle where it is
    at reset (closed position + ``q0`` along the axis, plus the offset) and the opening
    ``q0`` the robot is told the drawer starts at.
    """
    pr = scenario.prior
    q0 = float(scenario.drawer_q0)
    mean = np.asarray(info0.handle_closed_pos, float) + q0 * np.asarray(info0.drawer_axis, float) \
        + np.asarray(pr.handle_offset, float)
    phi, th = A.spherical(info0.drawer_axis)
    phi += math.radians(pr.axis_offset_deg[0])
    th += math.radians(pr.axis_offset_deg[1])
    return mean, np.asarray(pr.handle_cov, float), (phi, th), np.asarray(pr.axis_cov, float), q0


@dataclass
class Decision:
    a_ee: np.ndarray          #: twist (m/s, rad/s) sent to the world
    a_hand: float             #: 1/s
    path: int                 #: winning path index (-1: sum)
    group: int
    norms: np.ndarray         #: Float[P] best group norm of every path
    values: dict              #: network values of the estimation tick (numpy)
    stop: str = ""            #: non-empty: the controller asks to stop (NaN, divergence)
    extra: dict = field(default_factory=dict)


class AiconController:
    """The AICON drawer controller. ``mode``: steepest / sum; ``passive``: interconnections made
    passive (their paths disabled); ``step_adapt``: eq. 3's step adaptation (False: every step at the cap)."""

    name = "aicon"

    def __init__(self, mode: str = "steepest", passive=(), seed: int = 0, par: DrawerParams = DEFAULT,
                 target: float = 0.20, step_adapt: bool = True):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
        self.d = Decider.of(par)
        self.par, self.mode, self.passive = par, MODES[mode], tuple(passive)
        self.toggles = self.d.net.toggles(self.passive, mode)
        self.step_adapt, self.target, self.seed = bool(step_adapt), float(target), int(seed)

    @classmethod
    def named(cls, name: str, seed: int = 0, target: float = 0.20) -> "AiconController":
        if name not in VARIANTS:
            raise ValueError(f"unknown AICON controller {name!r}; choose from {CONTROLLERS}")
        return cls(seed=seed, target=target, **VARIANTS[name])

    def path_labels(self) -> list[str]:
        return self.d.net.path_labels()

    def reset(self, obs, prior) -> None:
        mean, cov, axis, axis_cov, q0 = prior
        self.R0 = np.asarray(obs.ee_rot, float)
        self.calib = A.calib_vector(self.R0, obs.camera)
        self.f_rest = obs.ft_world()[:3]  # the hand's weight, as the wrist sensor reads it at rest
        self.state = {k: jnp.asarray(v) for k, v in A.initial_state(obs, mean, cov, axis, axis_cov, q0).items()}
        self.action = {"a_ee": jnp.zeros(6), "a_hand": jnp.zeros(1)}
        self.key = jax.random.PRNGKey(self.seed)
        self.steps = StepState(jnp.asarray(-2, jnp.int32), jnp.zeros(7), jnp.ones(3))  # typed as the step returns it: no retrace

    def step(self, obs) -> Decision:
        sensed = A.sensed_from_obs(obs, self.R0, self.calib, self.target, self.f_rest)
        self.state, self.action, self.key, self.steps, rep = self.d.step(
            self.state, self.action, sensed, self.toggles, self.step_adapt, self.key, self.steps)
        rep = jax.device_get(rep)
        values = {k: rep[k] for k in LOGGED}
        a = np.asarray(rep["a"], float)
        stop = STOPS[int(rep["stop"])]
        par = self.par
        twist = a[:6] * np.array([par.v_max] * 3 + [par.w_max] * 3)
        path = -1 if self.mode == MODES["sum"] else int(rep["path"])
        return Decision(twist, float(a[6]) * par.hand_rate, path, int(rep["group"]), np.asarray(rep["norms"]),
                        values, stop)
