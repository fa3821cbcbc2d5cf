"""One concrete scenario per seed: :func:`draw`, the one place where a world's randomness enters.

A scenario file may describe a distribution (its ``randomize`` section, see
:class:`~aicon_lite.drawer.scenario.Randomization`). ``draw(scenario, seed)`` picks one
member: a :class:`~aicon_lite.drawer.scenario.Scenario` with every range replaced by a
value and ``randomize`` empty. It is pure (the same scenario and seed give the same
result), idempotent on concrete scenarios (``draw(s, k) is s`` when nothing is left to
draw), and the drawn scenario is what a trial log records, so that a failure can be rerun
as it was (``python -m aicon_lite.drawer run --rerun LOG.json``).

Each group of quantities takes its numbers from its own stream (seeded by the seed and a
group number), so that widening one range does not change what the others draw; the
cabinet pose and the axis tilt come first from the stream that earlier versions of the
world used for them.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .scenario import Disturbance, Noise, Prior, Randomization, Scenario

_STREAM = 0xD7A3


def _rng(seed: int, group: int | None = None) -> np.random.Generator:
    key = [int(seed), _STREAM] if group is None else [int(seed), _STREAM, group]
    return np.random.default_rng(key)


def _pick(u: float, r, value: float) -> float:
    """``u`` in [-1, 1] to a value of the range ``r`` (or ``value`` when there is no range)."""
    if r is None:
        return float(value)
    # rounded to 12 decimals: a range written in decimals ([0.71, 0.79]) gets the midpoint and
    # half-width those decimals mean (0.75, 0.04), not their binary rounding errors
    mid, half = round(0.5 * (r[0] + r[1]), 12), round(0.5 * (r[1] - r[0]), 12)
    return float(mid + u * half)


def _unit(u: float, r) -> float:
    """``u`` in [0, 1] to a value of the range ``r``."""
    return float(r[0] + u * (r[1] - r[0]))


def _scaled_prior(pr: Prior, scale: float, drawn: bool, rng: np.random.Generator) -> Prior:
    """The prior with its standard deviations times ``scale``; its offsets drawn from its
    own covariance if ``drawn`` (the mean's error is then one sample of the belief)."""
    z_h, z_a = rng.standard_normal(3), rng.standard_normal(2)
    hc = np.asarray(pr.handle_cov, float) * scale ** 2
    ac = np.asarray(pr.axis_cov, float) * scale ** 2
    off_h, off_a = pr.handle_offset, pr.axis_offset_deg
    if drawn:
        off_h = tuple(float(v) for v in _sqrt_psd(hc) @ z_h)
        off_a = tuple(float(math.degrees(v)) for v in _sqrt_psd(ac) @ z_a)
    if scale == 1.0:
        hc_t, ac_t = pr.handle_cov, pr.axis_cov
    else:
        hc_t = tuple(tuple(float(v) for v in row) for row in hc)
        ac_t = tuple(tuple(float(v) for v in row) for row in ac)
    return Prior(handle_offset=off_h, handle_cov=hc_t, axis_offset_deg=off_a, axis_cov=ac_t)


def _sqrt_psd(c: np.ndarray) -> np.ndarray:
    """A matrix square root ``L`` with ``L L^T = c`` of a symmetric PSD ``c`` (eigen-decomposition)."""
    w, v = np.linalg.eigh(c)
    return v * np.sqrt(np.clip(w, 0.0, None))


def draw(scenario: Scenario, seed: int) -> Scenario:
    """The concrete scenario that ``seed`` picks from the distribution ``scenario`` describes."""
    r = scenario.randomize
    if r.empty:
        return scenario
    sc = scenario
    # cabinet pose and axis tilt (the order of earlier versions)
    u = _rng(seed).uniform(-1.0, 1.0, size=5)
    x = _pick(u[0], r.cabinet_x, sc.cabinet_pos[0])
    y = _pick(u[1], r.cabinet_y, sc.cabinet_pos[1])
    yaw = _pick(u[2], r.cabinet_yaw_deg, sc.cabinet_yaw_deg)
    axis = sc.drawer_axis
    if r.axis_tilt_deg > 0:
        ax = np.asarray(axis, float)
        ax = ax / np.linalg.norm(ax)
        az = math.atan2(ax[1], ax[0]) + math.radians(u[3] * r.axis_tilt_deg)
        el = math.asin(float(np.clip(ax[2], -1, 1))) + math.radians(u[4] * r.axis_tilt_deg)
        axis = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
    # the drawer
    u = _rng(seed, 1).uniform(-1.0, 1.0, size=3)
    height = _pick(u[0], r.handle_height, sc.handle_height)
    damping = _pick(u[1], r.drawer_damping, sc.drawer_damping)
    friction = _pick(u[2], r.drawer_friction, sc.drawer_friction)
    # the prior
    g = _rng(seed, 2)
    s = _pick(g.uniform(-1.0, 1.0), r.prior_scale, 1.0)
    prior = sc.prior if (r.prior_scale is None and r.prior_offset == "fixed") else \
        _scaled_prior(sc.prior, s, r.prior_offset == "drawn", g)
    # the sensors
    s = _pick(_rng(seed, 3).uniform(-1.0, 1.0), r.noise_scale, 1.0)
    noise = sc.noise if r.noise_scale is None else \
        Noise(**{f.name: float(getattr(sc.noise, f.name) * s) for f in dataclasses.fields(Noise)})
    # disturbances
    dist = list(sc.disturbances)
    v = _rng(seed, 4).uniform(0.0, 1.0, size=7)     # share, t, length, direction, angle, sense, duration
    if r.light is not None and v[0] < r.light.share:
        L = r.light
        d, phi = _unit(v[2], L.shift), 2 * math.pi * v[3]
        sense = 1.0 if v[5] < 0.5 else -1.0
        dist.append(Disturbance(kind="light", t=_unit(v[1], L.t), shift=(d * math.cos(phi), d * math.sin(phi)),
                                rotate_deg=sense * _unit(v[4], L.rotate_deg), duration=_unit(v[6], L.duration)))
    v = _rng(seed, 5).uniform(0.0, 1.0, size=5)     # share, delay, opening, force, duration
    if r.heavy is not None and v[0] < r.heavy.share:
        H = r.heavy
        dist.append(Disturbance(kind="heavy", delay=_unit(v[1], H.delay), min_opening=_unit(v[2], H.min_opening),
                                push_force=_unit(v[3], H.push_force), duration=_unit(v[4], H.duration)))
    return dataclasses.replace(
        sc, cabinet_pos=(x, y), cabinet_yaw_deg=yaw, drawer_axis=tuple(float(a) for a in axis),
        handle_height=height, drawer_damping=damping, drawer_friction=friction, prior=prior, noise=noise,
        disturbances=tuple(dist), randomize=Randomization())
