"""Potential-field pictures of paper fig. 4: the steepest gradient on an xz grid.

At chosen moments of a run the controller's belief is frozen; the EE position is moved
over a grid in the world xz plane (y and orientation as at that moment) and at each
grid point the decision of eq. 4 is computed (all path gradients, steepest selection,
predicted measurements as in :mod:`.network`). Arrows show the chosen EE direction
restricted to xz, coloured by the winning path's behaviour. Only the estimator state is
used.

``python -m aicon_lite.drawer.potential OUT.png [condition] [seed] [t1 t2 ...]``
"""
from __future__ import annotations

import os
import sys
from collections import Counter

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402


def field_at(ctrl, obs, xs, zs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(path index [nz, nx], dx, dz) of the steepest descent at every grid point."""
    import jax.numpy as jnp

    from . import network as N

    sensed = N.sensed_from_obs(obs, ctrl.R0, ctrl.calib, real=0.0, target=ctrl.target)
    P = np.zeros((len(zs), len(xs)), int)
    U = np.zeros(P.shape)
    W = np.zeros(P.shape)
    for i, z in enumerate(zs):
        for j, x in enumerate(xs):
            st = dict(ctrl.state)
            xe = np.asarray(st["x_ee"]).copy()
            xe[0], xe[2] = x, z
            st["x_ee"] = jnp.asarray(xe)
            s = dict(sensed)
            ze = np.asarray(s["z_ee"]).copy()
            ze[0], ze[2] = x, z
            s["z_ee"] = ze.astype(np.float32)
            out = ctrl.fd.decide(st, ctrl.zero, s, enabled=ctrl.enabled, mode=ctrl.mode)
            g = -np.asarray(out.selection.direction["a_ee"], float)
            n = np.hypot(g[0], g[2])
            P[i, j] = int(out.selection.path)
            U[i, j], W[i, j] = (g[0] / n, g[2] / n) if n > 0 else (0.0, 0.0)
    return P, U, W


def snapshots(condition: str = "uncertain", seed: int = 0, moments=(0.0, 2.0, 6.0),
              half: float = 0.25, n: int = 11, controller=None) -> list[dict]:
    """Run AICON and, at each moment (s), sample the steepest descent direction on an xz grid
    around the handle estimate (:func:`field_at`), at the first control tick at or after
    each moment. The run is the controller's own: one estimation tick per observation, and
    the decision taken at a moment is the one executed next. Each snapshot: ``t``, grid
    ``xs``, ``zs``, winning path ``P``, unit direction ``U``, ``W``, ``handle_est``,
    ``true_handle`` (for the figure only), ``ee``, ``trace``."""
    from .controller import AiconController, prior_belief
    from .env import DrawerEnv
    from .experiments import condition as get_condition

    sc, target = get_condition(condition)
    moments = [float(m) for m in moments]
    if not moments or any(not 0.0 <= m <= sc.time_limit for m in moments) or moments != sorted(set(moments)):
        raise ValueError(f"moments must be strictly increasing times in [0, {sc.time_limit:g}] s; got {moments}")
    env = DrawerEnv(sc, seed=seed)
    obs, info = env.reset(seed, sc)
    ctrl = controller or AiconController(target=target)
    ctrl.reset(obs, prior_belief(sc, info))
    out = []
    try:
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
            P, U, W = field_at(ctrl, obs, xs, zs)
            out.append(dict(t=float(obs.t), xs=xs, zs=zs, P=P, U=U, W=W, handle_est=c,
                            true_handle=np.asarray(info.handle_pos, float), ee=np.asarray(obs.ee_pos, float),
                            trace=float(np.trace(np.asarray(ctrl.state["Sigma_drawer"])))))
            if i + 1 < len(moments):  # the decision at this moment is executed next
                obs, info = env.step(d.a_ee, d.a_hand)
    finally:
        env.close()
    return out


def potential_figure(out_png: str, condition: str = "uncertain", seed: int = 0, moments=(0.0, 2.0, 6.0),
                     half: float = 0.25, n: int = 11) -> list[dict]:
    """:func:`snapshots` drawn as one panel per moment (:func:`~aicon_lite.drawer.explain.draw_potential`,
    arrows coloured by the winning path's behaviour); returns the path counts per moment."""
    import matplotlib.pyplot as plt  # no backend switch: callers (CLI, notebooks) choose it

    from .controller import decider
    from .explain import draw_potential, grid_behaviours

    labels = decider()[0].path_labels()
    snaps = snapshots(condition, seed, moments, half, n)
    fig, axes = plt.subplots(1, len(snaps), figsize=(5.2 * len(snaps), 5), squeeze=False)
    for i, (ax, s) in enumerate(zip(axes[0], snaps)):
        draw_potential(s, labels, ax, legend=(i == 0))
    fig.tight_layout()
    fig.savefig(out_png, dpi=90)
    plt.close(fig)
    return [{"t": s["t"], "behaviours": dict(Counter(grid_behaviours(s["P"], labels).ravel().tolist()))}
            for s in snaps]


if __name__ == "__main__":
    a = sys.argv[1:]
    out = a[0] if a else "out/drawer_potential.png"
    cond = a[1] if len(a) > 1 else "uncertain"
    seed = int(a[2]) if len(a) > 2 else 0
    moments = tuple(float(x) for x in a[3:]) or (0.0, 2.0, 6.0)
    for r in potential_figure(out, cond, seed, moments):
        print(r)
