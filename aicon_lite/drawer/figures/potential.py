"""Fig. 3: the potential field of the drawer run, the steepest EE direction on an xz grid (paper §V-B).

At chosen moments of one run the controller's belief is frozen; the EE position is moved
over a grid in the world xz plane (y and orientation as at that moment) and at every grid
point the decision of eq. 4 is taken as the controller takes it (every path gradient at
the estimated state, predicted measurements, the steepest candidate). An arrow shows the
chosen EE direction restricted to xz, unit length, coloured by the winning path's
behaviour, its opacity the winning gradient's norm on a log scale (the field is much
steeper near the handle than far from it). Where the hand's path wins the arrow is a
dot: the EE would stand while the hand moves. Only the estimator's state is used; the
true handle is drawn for comparison.

The paper's fig. 3 shows seven such moments of a run with a heavy disturbance: view
change, back to visibility, approach and grasp, pull, the drawer taken out of the hand,
the handle found again, and the grasp anew (panels a-g).

``python -m aicon_lite.drawer.figures.potential OUT.png [condition] [seed] [t1 t2 ...]``
"""
from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path
from typing import NamedTuple

import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import to_rgba
from matplotlib.lines import Line2D

from ..aicon import adapters as A
from ..aicon import behaviours as B
from ..aicon.controller import AiconController, prior_belief
from ..conditions import condition as get_condition
from ..env import DrawerEnv

PANELS = "abcdefghijklmnopqrstuvwxyz"


class Snapshot(NamedTuple):
    """The field at one moment: grid ``xs`` (nx,), ``zs`` (nz,); per grid point (nz, nx) the winning
    path ``P``, its behaviour ``B``, the unit xz direction ``U``, ``W`` and the winning norm ``M``."""

    t: float
    xs: np.ndarray
    zs: np.ndarray
    P: np.ndarray
    B: np.ndarray
    U: np.ndarray
    W: np.ndarray
    M: np.ndarray
    handle_est: np.ndarray   #: (3,) the handle estimate at that moment
    true_handle: np.ndarray  #: (3,) truth, for the figure only
    ee: np.ndarray           #: (3,) the EE position at that moment
    trace: float             #: trace Sigma_drawer (m^2)


def field_at(ctrl: AiconController, obs, xs, zs) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(winning path, dx, dz, winning norm), each (nz, nx), of the decision at every grid point.

    ``ctrl`` has just stepped on ``obs``: its state is the estimate of this tick. Only the
    EE position of the state moves (x and z); the decision is the controller's own
    (its enabled paths, regime flags and mode), from rest as in eq. 3.
    """
    net, tg = ctrl.d.net, ctrl.toggles
    sensed = A.sensed_from_obs(obs, ctrl.R0, ctrl.calib, ctrl.target, ctrl.f_rest)
    zero = {"a_ee": jnp.zeros(6), "a_hand": jnp.zeros(1)}
    x_ee = np.asarray(ctrl.state["x_ee"], np.float32)
    shape = (len(zs), len(xs))
    P, U, W, M = np.zeros(shape, int), np.zeros(shape), np.zeros(shape), np.zeros(shape)
    for i, z in enumerate(zs):
        for j, x in enumerate(xs):
            xe = x_ee.copy()
            xe[0], xe[2] = x, z
            out = net.decide({**ctrl.state, "x_ee": jnp.asarray(xe)}, zero, sensed, enabled=tg.enabled,
                             flags=tg.flags, mode=ctrl.mode)
            sel = out.selection
            g = -np.asarray(sel.direction["a_ee"], float)
            n = np.hypot(g[0], g[2])
            P[i, j], M[i, j] = int(sel.path), float(sel.norm)
            U[i, j], W[i, j] = (g[0] / n, g[2] / n) if n > 0 else (0.0, 0.0)
    return P, U, W, M


def _check_moments(moments, limit: float) -> list[float]:
    m = [float(x) for x in moments]
    if not m or any(not 0.0 <= x <= limit for x in m) or m != sorted(set(m)):
        raise ValueError(f"moments must be strictly increasing times in [0, {limit:g}] s; got {m}")
    return m


def snapshots(condition: str = "heavy-disturbance", seed: int = 0, moments=(0.0, 2.0, 6.0), half: float = 0.25,
              n: int = 11, controller: AiconController | None = None) -> list[Snapshot]:
    """Run AICON on ``condition`` and take the field (:func:`field_at`) at the first tick at or after each moment.

    The run is the controller's own: one estimation tick per observation, and the decision
    taken at a moment is the one executed next, so the belief at each moment is the one a
    run log of the same seed holds. The grid spans ``2 half`` in z around the handle
    estimate and from ``2 half`` in front of it to ``0.3 half`` behind it in x, ``n`` points
    each way.
    """
    if n < 2:
        raise ValueError(f"n must be >= 2 grid points per axis, got {n}")
    sc, target = get_condition(condition)
    moments = _check_moments(moments, sc.time_limit)
    env = DrawerEnv(sc, seed=seed)
    out: list[Snapshot] = []
    try:
        obs, info = env.reset(seed, sc)
        ctrl = controller or AiconController(target=target, seed=seed)
        ctrl.reset(obs, prior_belief(env.scenario, info))
        net = ctrl.d.net
        names = [B.behaviour(p) for p in net.paths]
        for i, tm in enumerate(moments):
            while True:  # bounded: obs.t grows by one tick per pass and tm <= the time limit
                d = ctrl.step(obs)
                if d.stop:
                    raise RuntimeError(f"the controller stopped at t = {obs.t:.2f} s: {d.stop}")
                if obs.t >= tm - 1e-9:
                    break
                obs, info = env.step(d.a_ee, d.a_hand)
            c = np.asarray(ctrl.state["x_drawer"], float)
            xs = np.linspace(c[0] - 2 * half, c[0] + 0.3 * half, n)
            zs = np.linspace(c[2] - half, c[2] + half, n)
            P, U, W, M = field_at(ctrl, obs, xs, zs)
            beh = np.array([["sum" if p < 0 else names[p] for p in row] for row in P])
            out.append(Snapshot(float(obs.t), xs, zs, P, beh, U, W, M, c, np.asarray(info.handle_pos, float),
                                np.asarray(obs.ee_pos, float), float(np.trace(np.asarray(ctrl.state["Sigma_drawer"])))))
            if i + 1 < len(moments):  # the decision taken at this moment is executed next
                obs, info = env.step(d.a_ee, d.a_hand)
    finally:
        env.close()
    return out


def _alpha(M: np.ndarray) -> np.ndarray:
    """Opacity 0.2 .. 1 of each arrow: its norm on a log scale over the panel."""
    lg = np.log10(np.maximum(M, 1e-30))
    lo, hi = lg.min(), lg.max()
    return 0.2 + 0.8 * ((lg - lo) / (hi - lo) if hi > lo else np.ones_like(lg))


def draw_potential(snap: Snapshot, ax, panel: str = "", legend: bool = False):
    """One panel of fig. 3: unit arrows of the steepest EE direction in xz, coloured by behaviour, opacity by norm."""
    X, Z = np.meshgrid(snap.xs, snap.zs)
    alpha = _alpha(snap.M)
    step = min(np.diff(snap.xs).mean(), np.diff(snap.zs).mean())
    for b in (*B.BEHAVIOURS, "sum"):
        m = snap.B == b
        if not m.any():
            continue
        color = np.array([to_rgba(B.BEHAVIOUR_COLORS[b], a) for a in alpha[m]])
        moving = np.hypot(snap.U[m], snap.W[m]) > 0
        if moving.any():
            ax.quiver(X[m][moving], Z[m][moving], snap.U[m][moving], snap.W[m][moving], color=color[moving],
                      angles="xy", scale_units="xy", scale=1.0 / (0.8 * step), width=0.006, pivot="mid")
        if (~moving).any():
            ax.scatter(X[m][~moving], Z[m][~moving], s=14, c=color[~moving])
    ax.plot(*snap.handle_est[[0, 2]], "k*", ms=12)
    ax.plot(*snap.true_handle[[0, 2]], "x", color="#C92A2A", ms=9, mew=2)
    ax.plot(*snap.ee[[0, 2]], "o", mfc="none", mec="k", ms=9, mew=1.5)
    head = f"({panel}) " if panel else ""
    ax.set_title(f"{head}t = {snap.t:.1f} s, trace Σ = {snap.trace:.1e} m²", fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_aspect("equal")
    if legend:
        ax.legend(handles=legend_handles(), fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    return ax


def legend_handles(behaviours=(*B.BEHAVIOURS,)) -> list:
    """Legend entries of fig. 3: the behaviours' colours and the markers."""
    hs = [Line2D([], [], color=B.BEHAVIOUR_COLORS[b], lw=3, label=b) for b in behaviours]
    return hs + [Line2D([], [], ls="", marker="*", color="k", ms=10, label="handle estimate"),
                 Line2D([], [], ls="", marker="x", color="#C92A2A", ms=8, mew=2, label="true handle (truth)"),
                 Line2D([], [], ls="", marker="o", mfc="none", mec="k", ms=8, label="EE now"),
                 Line2D([], [], ls="", marker=".", color="0.4", ms=8, label="dot: the hand's path wins"),
                 Line2D([], [], color="0.4", alpha=0.3, lw=3, label="faint: a shallower gradient")]


def draw_snapshots(snaps, ncols: int | None = None, title: str | None = None):
    """All snapshots as panels (a), (b), ... with one legend for the figure; returns the figure."""
    if not snaps:
        raise ValueError("draw_snapshots needs at least one snapshot")
    ncols = ncols or min(4, len(snaps))
    nrows = -(-len(snaps) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.9 * ncols + 2.2, 3.9 * nrows), squeeze=False)
    for k, (ax, s) in enumerate(zip(axes.ravel(), snaps)):
        draw_potential(s, ax, panel=PANELS[k])
    for ax in axes.ravel()[len(snaps):]:
        ax.set_axis_off()
    fig.legend(handles=legend_handles(), fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def potential_figure(out_png: str, condition: str = "heavy-disturbance", seed: int = 0, moments=(0.0, 2.0, 6.0),
                     half: float = 0.25, n: int = 11) -> list[dict]:
    """:func:`snapshots` drawn by :func:`draw_snapshots` into ``out_png``; returns the behaviour counts per moment."""
    snaps = snapshots(condition, seed, moments, half, n)
    fig = draw_snapshots(snaps, title=f"steepest EE direction on an xz grid: {condition}, seed {seed}")
    Path(out_png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return [{"t": s.t, "behaviours": dict(Counter(s.B.ravel().tolist()))} for s in snaps]


def main(argv: list[str]) -> int:
    """The command line of the module docstring."""
    if argv and argv[0] in ("-h", "--help"):
        print(__doc__.strip().splitlines()[-1])
        return 0
    out = argv[0] if argv else "out/drawer_potential.png"
    cond = argv[1] if len(argv) > 1 else "heavy-disturbance"
    try:
        seed = int(argv[2]) if len(argv) > 2 else 0
        moments = tuple(float(x) for x in argv[3:]) or (0.0, 2.0, 6.0)
    except ValueError as e:
        print(f"error: seed must be an integer and moments numbers ({e})", file=sys.stderr)
        return 2
    try:
        counts = potential_figure(out, cond, seed, moments)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for r in counts:
        print(r)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
