"""The AICON loop for the drawer (paper §V): estimate from the Observation, decide, descend.

Each control tick (25 Hz):

1. **estimate** -- one tick of the network (:mod:`.network`) with ``real = 1``: the
   executed action, proprioception, the hand, the camera bearing. Only the
   :class:`~aicon_lite.drawer.observation.Observation` is read; ground truth (``Info``)
   never enters. NaN or a diverging covariance stops the run with a reason.
2. **decide** -- every path gradient of the unrolled network (``real = 0``: predicted
   measurements) and the steepest candidate, eq. (4) (or the sum / reduced ablations).
3. **descend** -- eq. (3) from rest, ``a = -k grad``, with the linear and angular parts
   capped separately at 1 (i.e. 0.06 m/s, 0.15 rad/s) and the hand at 1 (2/s). The
   gain is large, so in practice the EE moves at the cap along the steepest gradient and
   slows only where the gradient vanishes (the authors' code always moves at constant
   speed; ours is eq. 3 with a cap, see :func:`aicon_lite.core.select.descend`).
   The step of each action part (linear, angular, hand) is then scaled by
   :func:`step_scale`: halved when the same path reverses its direction (an overshoot of
   that path's optimum at the cap), grown back when it agrees. This adaptation is ours,
   not the paper's; the ``-plain`` controllers (``aicon-plain``, ``aicon-sum-plain``) leave
   it out and descend at the cap as the authors' code does, to show what it changes in
   the sum ablation (the sum's chatter, see :func:`~aicon_lite.drawer.runlog.motion_metrics`).

The prior belief comes from the scenario's :class:`~aicon_lite.drawer.scenario.Prior`,
which *defines* the prior as the true closed handle position / axis plus stated offsets;
:func:`prior_belief` is the one place that turns ``(scenario, info at reset)`` into
the estimator's initial mean and covariance. After that, no ground truth is used.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

from ..core.select import MODES, descend
from . import network as N
from .fastpaths import FastDecider

#: the named AICON controllers and their settings (the ablations of fig. 6; ``-plain``: no step adaptation)
VARIANTS = {"aicon": {}, "aicon-sum": {"mode": "sum"}, "aicon-reduced": {"passive": N.REDUCED},
            "aicon-plain": {"step_adapt": False}, "aicon-sum-plain": {"mode": "sum", "step_adapt": False}}
CONTROLLERS = tuple(VARIANTS)
NAME = {"steepest": "aicon", "sum": "aicon-sum"}


def enable_compile_cache() -> None:
    """Persistent XLA cache so that worker processes and tests do not recompile (seconds each)."""
    path = os.environ.get("AICON_JAX_CACHE", os.path.expanduser("~/.cache/aicon_lite_jax"))
    try:
        jax.config.update("jax_compilation_cache_dir", path)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    except Exception:  # noqa: BLE001 - an old jax without the option: just compile
        pass


_DECIDERS: dict = {}


def decider(par: N.NetParams = N.NetParams()):
    """(compiled network, fast decider), cached per process."""
    if par not in _DECIDERS:
        enable_compile_cache()
        c = N.build(par)
        _DECIDERS[par] = (c, FastDecider(c))
    return _DECIDERS[par]


def prior_belief(scenario, info0):
    """The estimator's prior as the scenario defines it (true handle/axis + offsets).

    Returns ``(handle mean, handle cov, (phi, theta), axis cov, q0)``: the handle where
    it is at reset (closed position + ``q0`` along the axis, plus the offset) and the
    opening ``q0`` the robot is told the drawer starts at (0 unless a closing task).
    """
    pr = scenario.prior
    q0 = float(scenario.drawer_q0)
    mean = np.asarray(info0.handle_closed_pos, float) + q0 * np.asarray(info0.drawer_axis, float) \
        + np.asarray(pr.handle_offset, float)
    phi, th = N.spherical(info0.drawer_axis)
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
    extra: dict = field(default_factory=dict)  #: logged per tick: ``align_sum`` (see :func:`align_sum`)


class AiconController:
    """The AICON drawer controller. ``mode``: steepest / sum; ``passive``: interconnections;
    ``step_adapt``: scale each action part's step by :func:`step_scale` (False: the plain
    control law, every step at the cap)."""

    name = "aicon"

    def __init__(self, mode: str = "steepest", passive=(), gain: float = 1e10, seed: int = 0,
                 par: N.NetParams = N.NetParams(), target: float = N.TARGET_Q, step_adapt: bool = True):
        self.step_adapt = bool(step_adapt)
        self.target = float(target)
        self.c, self.fd = decider(par)
        self.mode = MODES[mode]
        self.passive = tuple(passive)
        self.enabled = self.c.enabled(self.passive)
        self.gain = gain
        self.seed = seed

    @classmethod
    def named(cls, name: str, seed: int = 0, target: float = N.TARGET_Q) -> "AiconController":
        if name in VARIANTS:
            return cls(seed=seed, target=target, **VARIANTS[name])
        raise ValueError(f"unknown AICON controller {name!r}; choose from {CONTROLLERS}")

    def path_labels(self) -> list[str]:
        return self.c.path_labels()

    def reset(self, obs, prior) -> None:
        mean, cov, axis, axis_cov, q0 = prior
        self.R0 = np.asarray(obs.ee_rot, float)
        self.calib = N.calib_vector(self.R0, obs.camera)
        self.f_rest = obs.ft_world()[:3]  # the hand's weight, as the wrist sensor reads it at rest
        self.state = {k: jnp.asarray(v) for k, v in N.initial_state(obs, mean, cov, axis, axis_cov, q0).items()}
        self.action = {"a_ee": jnp.zeros(6), "a_hand": jnp.zeros(1)}
        self.zero = dict(self.action)
        self.key = jax.random.PRNGKey(self.seed)
        self.steps = (-1, np.zeros(7), np.ones(3))  # last path, its descent direction, step scales

    def step(self, obs) -> Decision:
        sensed = N.sensed_from_obs(obs, self.R0, self.calib, real=1.0, target=self.target, f_rest=self.f_rest)
        # estimate, then decide from rest (eq. 3 is applied from a = 0 each tick, so that is
        # the linearisation point): one compiled call
        self.state, vals, out, self.key = self.fd.step(self.state, self.action, sensed, self.zero,
                                                       enabled=self.enabled, mode=self.mode, key=self.key)
        vals_np = jax.device_get({k: v for k, v in vals.items() if k != "calib"})
        stop = _check(vals_np)
        if stop:
            return Decision(np.zeros(6), 0.0, -1, -1, np.zeros(len(self.c.paths)), vals_np, stop)
        sel = out.selection
        grad = out.total if self.mode == MODES["sum"] else sel.direction
        g_ee = np.asarray(grad["a_ee"], float)
        a_lin = np.asarray(descend(np.zeros(3), g_ee[:3], self.gain, 1.0))
        a_ang = np.asarray(descend(np.zeros(3), g_ee[3:], self.gain, 1.0))
        a_h = float(np.asarray(descend(np.zeros(1), np.asarray(grad["a_hand"], float), self.gain, 1.0))[0])
        # keep the hand command inside [0, 1]: no push against the end stops
        xh = float(vals_np["x_hand"][0])
        if (xh >= 1.0 and a_h > 0) or (xh <= 0.0 and a_h < 0):
            a_h = 0.0
        a7 = np.concatenate([a_lin, a_ang, [a_h]])
        if not np.all(np.isfinite(a7)):
            return Decision(np.zeros(6), 0.0, -1, -1, np.zeros(len(self.c.paths)), vals_np,
                            "non-finite gradient")
        # the sum ablation descends one function (the total goal): no path switches there
        path = -1 if self.mode == MODES["sum"] else int(sel.path)
        if self.step_adapt:
            a7, self.steps = step_scale(a7, path, *self.steps)
        a, a_h = a7[:6].astype(np.float32), float(a7[6])
        self.action = {"a_ee": jnp.asarray(a), "a_hand": jnp.asarray([a_h], jnp.float32)}
        twist = a * np.asarray(N.EE_CAPS)
        norms = np.asarray(sel.norms).max(axis=1)
        return Decision(twist, a_h * N.HAND_RATE, int(sel.path), int(sel.group), norms, vals_np,
                        extra={"align_sum": align_sum(out.grads, out.total, norms)})


STEP_DOWN, STEP_UP, STEP_MIN = 0.5, 1.2, 1.0 / 32  #: step-scale factors on a reversal / agreement, and the floor
_PARTS = (slice(0, 3), slice(3, 6), slice(6, 7))


def step_scale(a: np.ndarray, path: int, prev_path: int, prev: np.ndarray, scale: np.ndarray
               ) -> tuple[np.ndarray, tuple]:
    """Eq. 3's gain, adapted per action part (linear, angular, hand) by sign agreement.

    At the speed cap a descent step cannot land closer to an optimum than one step
    (2.4 mm, 6 mrad per tick): the EE then dithers around the grasp pose, and the gradient
    of that dither (the grasp kernel is ~1 cm wide) can beat the hand's every tick, so the
    hand never closes. A part whose direction reverses from one tick to the next halves its
    step; agreeing directions grow it back by 1.2 up to the cap (the rule of Rprop,
    Riedmiller & Braun 1993, on whole parts). Returns the scaled action and the new
    ``(path, direction, scale)``. Only a reversal *within* one path is an overshoot; another
    path winning is another subgoal, and starts at the full step.
    """
    if path != prev_path:
        return a.copy(), (path, a.copy(), np.ones(3))
    scale, out = scale.copy(), a.copy()
    for k, sl in enumerate(_PARTS):
        d = float(a[sl] @ prev[sl])
        if d < 0.0:
            scale[k] = max(STEP_MIN, scale[k] * STEP_DOWN)
        elif d > 0.0:
            scale[k] = min(1.0, scale[k] * STEP_UP)
        out[sl] = a[sl] * scale[k]
    return out, (path, a.copy(), scale)


def align_sum(grads: dict, total: dict, norms: np.ndarray) -> float:
    """Cosine between the steepest path's gradient and the sum of all (enabled) paths'
    gradients, over all action signals (in units of their caps). Near 1: summing changes
    nothing here (one path dominates the sum); low or negative: the paths conflict, the
    case in which the paper's sum ablation turns jerky (§III, "conflicting gradients")."""
    g = np.concatenate([np.asarray(grads[k], float).reshape(len(norms), -1) for k in sorted(grads)], axis=1)
    t = np.concatenate([np.asarray(total[k], float).ravel() for k in sorted(total)])
    best = g[int(np.argmax(norms))]
    den = float(np.linalg.norm(best) * np.linalg.norm(t))
    return float(best @ t / den) if den > 0 else 1.0


def _check(v: dict) -> str:
    for k, x in v.items():
        if not np.all(np.isfinite(x)):
            return f"estimator diverged: {k} is not finite"
    tr = float(np.trace(v["Sigma_drawer"]))
    if tr > 1.0:
        return f"estimator diverged: trace(Sigma_drawer) = {tr:.3g} m^2 > 1"
    if np.min(np.linalg.eigvalsh(v["Sigma_drawer"].astype(float))) < -1e-6:
        return "estimator diverged: Sigma_drawer not positive semi-definite"
    if abs(float(v["x_kin"][2])) > 2.0:
        return f"estimator diverged: q estimate {float(v['x_kin'][2]):.3g} m"
    return ""
