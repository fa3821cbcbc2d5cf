"""Explaining the drawer AICON (paper §V, figs. 3-4) for the notebooks: what each path does,
``p_visible`` / ``p_grasped`` as curves, the camera's bearing, and run-log plots.

Everything here *reads* the library (:mod:`.network`, :mod:`.controller`,
:mod:`.experiments`, :mod:`.runlog`, :mod:`.potential`); nothing here takes part in
control. Ground truth appears only where a figure compares the estimate with it.

* :func:`behaviour` names the sub-behaviour a path stands for (approach, grasp, pull,
  view change, visibility) from the quantities it visits; :func:`path_table` lists all.
* :func:`draw_drawer_network` draws fig. 3 (:func:`aicon_lite.core.draw.draw_network`) in
  a fixed layout, with one path or one representative path per behaviour coloured.
* :func:`p_visible_curve` / :func:`p_grasped_curve` evaluate the network's own
  ``p_visible`` and expected grasp quality over the handle angle / the distance to the
  grasp pose (with ``Sigma_drawer``).
* :func:`draw_camera_view`: the in-hand image with the detector's pixel, and the ray it
  back-projects to (top view): a bearing, no depth.
* :func:`behaviour_timeline`, :func:`plot_run`: which path was steepest when, ``trace
  Sigma_drawer``, ``p_visible``, ``p_grasped``, ``q`` estimate vs true ``q``.
* :func:`potential_snapshots` / :func:`draw_potential`: fig. 4 at chosen moments of a
  run (grid of steepest directions from :func:`aicon_lite.drawer.potential.field_at`).
"""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import dataclass  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: sub-behaviours of §V-B, in the order the paper tells them
BEHAVIOURS = ("pull", "approach", "grasp", "view change", "visibility")
BEHAVIOUR_COLORS = {"pull": "#2F9E44", "approach": "#1971C2", "grasp": "#F08C00",
                    "view change": "#AE3EC9", "visibility": "#E03131", "sum": "#495057"}
BEHAVIOUR_TEXT = {
    "pull": "moves the grasped handle along the estimated axis: a_ee changes x_drawer / x_kin directly "
            "(gain = the grasp of the tick before)",
    "approach": "moves the EE towards the grasp pose: a_ee -> x_ee -> p_grasped -> w_grasp => the next "
                "tick's pull works",
    "grasp": "closes (or re-opens) the hand: a_hand -> x_hand -> p_grasped -> w_grasp => ...",
    "view change": "moves the camera so that the next bearing shrinks Sigma_drawer (triangulation), "
                   "which raises the expected grasp quality",
    "visibility": "turns the camera back to the handle: a_ee -> x_ee -> p_visible -> w_cam -> Sigma_drawer ...",
}
#: the path the paper's fig. 3 colours for each behaviour (if the network has it)
REPRESENTATIVE = {
    "pull": "a_ee → x_kin ⇒ x_kin → g",
    "approach": "a_ee → x_ee → p_grasped → w_grasp ⇒ x_kin → g",
    "grasp": "a_hand → x_hand → p_grasped → w_grasp ⇒ x_kin → g",
    "view change": "a_ee → x_ee → Sigma_drawer → p_grasped → w_grasp ⇒ x_kin → g",
    "visibility": "a_ee → x_ee → p_visible → w_cam → Sigma_drawer → p_grasped → w_grasp ⇒ x_kin → g",
}
#: sensed plumbing left out of the drawing (read by most nodes)
HIDDEN = ("calib", "real")


def _compiled(compiled=None):
    if compiled is not None:
        return compiled
    from .controller import decider

    return decider()[0]


# ------------------------------------------------------------------ paths -> behaviours
def behaviour(label: str) -> str:
    """The sub-behaviour of a path label (``a → b ⇒ c → g``).

    The hand action is *grasp*. Otherwise the first tick segment that passes through
    ``p_visible`` (visibility), ``Sigma_drawer`` (view change: the camera pose shapes the
    handle covariance) or ``p_grasped`` (approach) decides, in that priority; a path
    through none of them moves the handle (and so ``q``) directly: *pull*. ``"sum of all
    paths"`` (the ablation's pseudo-label) is ``"sum"``.
    """
    if label.startswith("sum"):
        return "sum"
    if label.startswith("a_hand"):
        return "grasp"
    for seg in label.split(" ⇒ "):
        q = seg.split(" → ")
        if "p_visible" in q:
            return "visibility"
        if "Sigma_drawer" in q:
            return "view change"
        if "p_grasped" in q:
            return "approach"
    return "pull"


def path_table(compiled=None) -> list[tuple[int, str, str]]:
    """(index, label, behaviour) of every path of the network."""
    return [(k, lab, behaviour(lab)) for k, lab in enumerate(_compiled(compiled).path_labels())]


def representative_paths(compiled=None) -> dict[str, int]:
    """behaviour -> index of its representative path (the one in :data:`REPRESENTATIVE`, else the shortest)."""
    table = path_table(compiled)
    out = {}
    for b in BEHAVIOURS:
        idx = [k for k, lab, bb in table if lab == REPRESENTATIVE[b]]
        if not idx:
            cand = [(len(lab), k) for k, lab, bb in table if bb == b]
            idx = [min(cand)[1]] if cand else []
        if idx:
            out[b] = idx[0]
    return out


# ------------------------------------------------------------------ fig. 3
LAYOUT = {  # fig. 3-like: actions left, EE/hand, the two likelihoods, handle, kinematics, goal
    "a_ee": (0.0, 1.2), "a_hand": (0.0, -2.0),
    "z_ee": (1.0, 3.0), "x_ee": (1.0, 1.2), "x_hand": (1.0, -2.0), "z_hand": (1.0, -3.3),
    "p_visible": (2.2, 2.6), "w_cam": (3.2, 2.6), "w_det": (2.2, 3.8), "z_cam": (3.6, 3.8),
    "p_grasped": (2.2, -0.8), "w_grasp": (3.2, -0.8), "z_grip": (2.2, -2.4), "z_block": (3.4, -2.4),
    "z_end": (4.4, 3.8), "end_side": (5.2, 3.8),
    "x_drawer": (4.4, 1.5), "Sigma_drawer": (4.4, 0.2),
    "x_kin": (5.6, 1.0), "Sigma_kin": (5.6, -0.6), "target": (5.6, -2.2), "g": (6.8, 0.2),
}


def display_spec(compiled=None, hide=HIDDEN):
    """A drawing copy of the network's spec without the sensed plumbing ``hide`` (edges too)."""
    from ..core.network import Spec, _input_name

    spec = _compiled(compiled).spec
    qs = tuple(q._replace(inputs=tuple(i for i in q.inputs if _input_name(i) not in hide))
               for q in spec.quantities if q.name not in hide)
    return Spec(qs)


def _layout(spec) -> dict:
    from ..core.draw import layered_layout

    names = [q.name for q in spec.quantities]
    if all(n in LAYOUT for n in names):
        return {n: LAYOUT[n] for n in names}
    return layered_layout(spec.graph())  # the network changed: fall back to the generic layout


def draw_drawer_network(path: int | None = None, compiled=None, passive=(), ax=None, title: str | None = None,
                        overlay: bool | None = None):
    """Fig. 3: the drawer network with ``path`` (an index) drawn thick in its behaviour's colour.

    ``path=None`` overlays one representative path per behaviour (fig. 3's coloured
    paths). ``calib`` and ``real`` are not drawn. Returns the Axes.
    """
    from ..core.draw import draw_network

    c = _compiled(compiled)
    spec = display_spec(c)
    pos = _layout(spec)
    if ax is None:
        _, ax = plt.subplots(figsize=(12, 6))
    labels = c.path_labels()
    if path is not None and path >= 0:
        b = behaviour(labels[path])
        draw_network(spec, path=list(c.paths[path].quantities), passive=passive, ax=ax, pos=pos,
                     color=BEHAVIOUR_COLORS[b], title=title or f"{b}: {labels[path]}")
        return ax
    draw_network(spec, passive=passive, ax=ax, pos=pos, title=title)
    import networkx as nx

    g = spec.graph()
    reps = representative_paths(c)
    for k, (b, p) in enumerate(reps.items()):
        q = c.paths[p].quantities
        edges = [(u, v) for u, v in zip(q[:-1], q[1:]) if g.has_edge(u, v)]
        rad = 0.06 * (k - (len(reps) - 1) / 2)
        for u, v in edges:
            lag = g.edges[u, v].get("lag", 0)
            nx.draw_networkx_edges(g, pos, edgelist=[(u, v)], ax=ax, width=3.0, edge_color=BEHAVIOUR_COLORS[b],
                                   alpha=0.85, arrowsize=12, node_size=900,
                                   connectionstyle=f"arc3,rad={rad + (0.25 if lag else 0.0):.3f}")
        ax.plot([], [], color=BEHAVIOUR_COLORS[b], lw=3, label=b)
    ax.legend(loc="upper right", fontsize=8, title="sub-behaviour (one path each)", title_fontsize=8)
    return ax


# ------------------------------------------------------------------ p_visible
def _identity_calib() -> np.ndarray:
    """EE = camera frame (OpenCV axes), start orientation = identity: bearings in the camera frame."""
    return np.concatenate([np.eye(3).ravel(), np.zeros(3), np.eye(3).ravel()]).astype(np.float32)


def p_visible_curve(angles, depth: float = 0.4, axis: str = "x", par=None, grad: bool = False):
    """The network's ``p_visible`` for a handle at ``depth`` (m) and ``angles`` (rad) from the
    optical axis, horizontally (``axis="x"``) or vertically (``"y"``). ``grad``: also
    ``d p_visible / d angle`` (what pulls the camera back towards the handle)."""
    import jax
    import jax.numpy as jnp

    from . import network as N

    par = par or N.NetParams()
    calib = jnp.asarray(_identity_calib())
    x_ee = jnp.zeros(6)

    def pv(a):
        s, c = jnp.sin(a), jnp.cos(a)
        x = depth * (jnp.stack([s, 0.0, c]) if axis == "x" else jnp.stack([0.0, s, c]))
        return N.f_p_visible(x, x_ee, calib, par)

    a = jnp.asarray(np.asarray(angles, np.float32))
    p = np.asarray(jax.vmap(pv)(a))
    if grad:
        return p, np.asarray(jax.vmap(jax.grad(pv))(a))
    return p


# ------------------------------------------------------------------ p_grasped
@dataclass
class GraspSetup:
    """The geometry of one scenario's start: EE start rotation, calibration, handle, axis (truth, for figures)."""

    R0: np.ndarray
    calib: np.ndarray
    handle: np.ndarray
    phi: float
    theta: float

    @property
    def axis(self) -> np.ndarray:
        from . import network as N

        return np.asarray(N.axis_of(self.phi, self.theta), float)

    @property
    def directions(self) -> dict[str, np.ndarray]:
        """Unit offsets from the grasp pose: along the drawer axis, along the bar, vertical."""
        a = self.axis
        bar = np.cross(a, [0.0, 0.0, 1.0])
        bar /= np.linalg.norm(bar)
        return {"along the axis": a, "along the bar": bar, "vertical": np.cross(bar, a)}


def grasp_setup(scenario=None, seed: int = 0) -> GraspSetup:
    """Reset the world once and read the start EE rotation, camera calibration, true closed handle and axis."""
    from . import network as N
    from .env import DrawerEnv
    from .experiments import condition

    sc = scenario if scenario is not None else condition("nominal")[0]
    env = DrawerEnv(sc, seed=seed)
    try:
        obs, info = env.reset(seed, sc)
        R0 = np.asarray(obs.ee_rot, float)
        phi, th = N.spherical(info.drawer_axis)
        return GraspSetup(R0, N.calib_vector(R0, obs.camera), np.asarray(info.handle_closed_pos, float), phi, th)
    finally:
        env.close()


def p_grasped_curve(setup: GraspSetup, offsets, direction: str = "vertical", sigma: float = 0.0,
                    hand=1.0, z_hand: float = 1.0) -> np.ndarray:
    """The network's predicted ``p_grasped`` (expected grasp quality under N(handle, sigma^2 I), as in a
    decision tick) with the EE in the start orientation at the grasp pose + ``offsets`` (m) along
    ``direction`` (a key of :attr:`GraspSetup.directions`) and the candidate hand state ``hand``
    (0 closed .. 1 open). ``z_hand`` is the *measured* hand command: an open hand (1) can still
    enclose the bar. ``offsets`` and ``hand`` broadcast against each other."""
    import jax
    import jax.numpy as jnp

    from . import network as N

    d = jnp.asarray(setup.directions[direction], jnp.float32)
    grasp = setup.handle - N.GRASP_OFFSET * setup.axis
    S = jnp.asarray(max(sigma, 0.0) ** 2 * np.eye(3) + N.SIG_MIN * np.eye(3), jnp.float32)
    x_kin = jnp.asarray([setup.phi, setup.theta, 0.0, *setup.handle], jnp.float32)
    calib = jnp.asarray(setup.calib)
    xd = jnp.asarray(setup.handle, jnp.float32)
    enc = N.enclose_of(jnp.float32(z_hand), jnp.float32(0.0))

    def pg(o, h):
        x_ee = jnp.concatenate([jnp.asarray(grasp, jnp.float32) + o * d, jnp.zeros(3)])
        return N.grasp_quality(x_ee, h, xd, S, x_kin, calib, enc)

    o, h = np.broadcast_arrays(np.asarray(offsets, np.float32), np.asarray(hand, np.float32))
    shape = o.shape
    return np.asarray(jax.vmap(pg)(jnp.asarray(o.ravel()), jnp.asarray(h.ravel()))).reshape(shape)


# ------------------------------------------------------------------ the camera
def draw_camera_view(obs, info=None, prior=None, axes=None, reach: float = 1.0):
    """Left: the in-hand image with the detector's pixel (and the true projection, if ``info``).
    Right: top view (world x, y) of the camera, the back-projected ray, the prior mean with its
    2-sigma ellipse (``prior = (mean, cov)``) and the true handle. Returns the figure."""
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [1, 1.3]})
    fig = axes[0].figure
    ax = axes[0]
    ax.imshow(obs.image, extent=(0, obs.image.shape[1], obs.image.shape[0], 0))
    det = obs.detection
    if det is not None and det.detected:
        ax.plot(*det.pixel, "c+", ms=14, mew=2, label=f"detector centroid ({det.pixel[0]:.1f}, {det.pixel[1]:.1f})")
    if info is not None and info.handle_pixel is not None:
        ax.plot(*info.handle_pixel, "wx", ms=8, label="true projection (truth)")
    ax.set_title(f"in-hand camera {obs.image.shape[1]}x{obs.image.shape[0]}", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    ax = axes[1]
    pc, Rc = obs.camera_pose()
    ax.plot(pc[0], pc[1], "ks", label="camera")
    ax.arrow(pc[0], pc[1], 0.08 * Rc[0, 2], 0.08 * Rc[1, 2], width=0.003, color="k")
    if det is not None and det.detected:
        r = Rc @ np.asarray(det.ray, float)
        ax.plot([pc[0], pc[0] + reach * r[0]], [pc[1], pc[1] + reach * r[1]], "c-", lw=2,
                label="bearing ray (depth unknown)")
    if prior is not None:
        m, C = np.asarray(prior[0], float), np.asarray(prior[1], float)
        w, V = np.linalg.eigh(C[:2, :2])
        t = np.linspace(0, 2 * np.pi, 100)
        e = m[:2, None] + V @ (2 * np.sqrt(np.maximum(w, 0))[:, None] * np.stack([np.cos(t), np.sin(t)]))
        ax.plot(*e, color="#AE3EC9", lw=1.5, label="prior 2σ (x, y)")
        ax.plot(m[0], m[1], "*", color="#AE3EC9", ms=12, label="prior mean")
    if info is not None:
        ax.plot(info.handle_pos[0], info.handle_pos[1], "rx", ms=10, mew=2, label="true handle (truth)")
    ax.set_xlabel("world x (m)")
    ax.set_ylabel("world y (m)")
    ax.set_aspect("equal")
    ax.set_title("top view: one bearing = one ray", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ run logs
def tick_behaviours(log) -> list[str]:
    """The behaviour of the steepest path in every logged tick (``"sum"`` in the sum ablation, ``""`` without a path)."""
    out = []
    for t in log.ticks:
        p = t.get("path")
        if p is None or not log.path_labels:
            out.append("")
        elif p < 0:
            out.append("sum")
        else:
            out.append(behaviour(log.path_labels[int(p)]))
    return out


def behaviour_timeline(log, min_ticks: int = 5) -> list[tuple[float, float, str]]:
    """(t_start, t_end, behaviour) segments of a run. Selection flickers between near-equal paths, so
    each tick first takes the most frequent behaviour in a window of ``2 min_ticks + 1`` ticks around
    it (its own on a tie), then runs shorter than ``min_ticks`` are merged into the segment before."""
    ts = [t["t"] for t in log.ticks]
    raw = tick_behaviours(log)
    smooth = []
    for i, b in enumerate(raw):
        win = raw[max(0, i - min_ticks):i + min_ticks + 1]
        best = max(win.count(x) for x in set(win))
        smooth.append(b if win.count(b) == best else max(set(win), key=lambda x: (win.count(x), x)))
    segs: list = []
    for t, b in zip(ts, smooth):
        if segs and segs[-1][2] == b:
            segs[-1][1] = t
            segs[-1][3] += 1
        else:
            segs.append([t, t, b, 1])
    out: list = []
    for s in segs:
        if out and (s[3] < min_ticks or out[-1][2] == s[2]):
            out[-1][1] = s[1]
        else:
            out.append(list(s[:3]))
    return [tuple(s) for s in out]


def segment_paths(log, min_ticks: int = 5) -> list[tuple[float, float, str, int]]:
    """(t_start, t_end, behaviour, path) per :func:`behaviour_timeline` segment, with the path index that
    won most often inside it (-1: the sum ablation): the network picture of each phase."""
    ts = np.array([t["t"] for t in log.ticks])
    ps = np.array([-1 if t.get("path") is None else int(t["path"]) for t in log.ticks])
    out = []
    for t0, t1, b in behaviour_timeline(log, min_ticks):
        seg = ps[(ts >= t0) & (ts <= t1)]
        mine = [p for p in seg if (p < 0 and b == "sum") or (p >= 0 and behaviour(log.path_labels[p]) == b)]
        vals, counts = np.unique(mine or seg, return_counts=True)
        out.append((t0, t1, b, int(vals[np.argmax(counts)])))
    return out


def behaviour_shares(log) -> dict[str, float]:
    """Fraction of ticks each behaviour's path was the steepest."""
    b = tick_behaviours(log)
    n = max(1, len(b))
    return {k: b.count(k) / n for k in (*BEHAVIOURS, "sum") if b.count(k)}


def describe_run(log) -> str:
    """One line: controller, scenario, seed, outcome, time, and the behaviour sequence."""
    seq = " → ".join(b for _, _, b in behaviour_timeline(log)) or "(no paths logged)"
    ok = "success" if log.success else "FAILED"
    return f"{log.controller} on {log.scenario} (seed {log.seed}): {ok} at t = {log.t_end:.1f} s; {seq}"


def plot_path_timeline(log, ax, rows: str = "behaviour"):
    """Steepest path per tick: one row per behaviour (``rows="behaviour"``) or per path (``"path"``)."""
    t = np.array([x["t"] for x in log.ticks])
    beh = tick_behaviours(log)
    if rows == "path":
        ps = np.array([x.get("path", -1) for x in log.ticks], int)
        used = sorted(set(ps.tolist()))
        names = [("sum of all paths" if p < 0 else log.path_labels[p]) for p in used]
        y = [used.index(p) for p in ps]
        ax.scatter(t, y, s=6, c=[BEHAVIOUR_COLORS.get(b, "k") for b in beh])
        ax.set_yticks(range(len(used)), names, fontsize=6)
        ax.set_ylim(-0.5, len(used) - 0.5)
    else:
        order = [b for b in (*BEHAVIOURS, "sum") if b in beh]
        for b in order:
            m = np.array([x == b for x in beh])
            ax.scatter(t[m], np.full(m.sum(), order.index(b)), s=6, c=BEHAVIOUR_COLORS[b])
        ax.set_yticks(range(len(order)), order, fontsize=8)
        ax.set_ylim(-0.5, len(order) - 0.5)
    ax.set_title("steepest path (eq. 4) per tick", fontsize=9)
    return ax


def _shade(ax, log, key, color, label):
    t = np.array([x["t"] for x in log.ticks])
    v = np.array([bool(x.get(key)) for x in log.ticks])
    if v.any():
        ax.fill_between(t, 0, 1, where=v, transform=ax.get_xaxis_transform(), color=color, alpha=0.12,
                        step="mid", label=label)


def plot_run(log, axes=None, title: str | None = None, rows: str = "behaviour"):
    """Four rows: steepest path timeline; true vs estimated ``q`` (target dotted); ``trace Sigma_drawer``;
    ``p_visible`` and ``p_grasped`` (shaded: truly grasped / disturbance). Returns the figure."""
    from .runlog import SUCCESS_TOL

    if axes is None:
        fig, axes = plt.subplots(4, 1, figsize=(9, 8), sharex=True,
                                 gridspec_kw={"height_ratios": [1.3, 1.2, 1, 1]})
    fig = axes[0].figure
    t = log.column("t")
    plot_path_timeline(log, axes[0], rows=rows)
    ax = axes[1]
    target = log.meta.get("target", 0.20)
    ax.plot(t, log.column("true_q"), "k", lw=2, label="true q (truth)")
    if "q_est" in (log.ticks[0] if log.ticks else {}):
        ax.plot(t, log.column("q_est"), "C1--", label="q estimate")
    ax.axhspan(target - SUCCESS_TOL, target + SUCCESS_TOL, color="g", alpha=0.12, label="success band")
    ax.set_ylabel("q (m)")
    ax.legend(fontsize=7, loc="upper left")
    ax = axes[2]
    if "tr_sigma_drawer" in (log.ticks[0] if log.ticks else {}):
        ax.semilogy(t, log.column("tr_sigma_drawer"), "C4")
    ax.set_ylabel("trace Σ_drawer (m²)")
    ax = axes[3]
    if "p_visible" in (log.ticks[0] if log.ticks else {}):
        ax.plot(t, log.column("p_visible"), "C3", label="p_visible")
        ax.plot(t, log.column("p_grasped"), "C0", label="p_grasped")
    _shade(ax, log, "grasped", "C0", "truly grasped")
    _shade(ax, log, "disturbance", "k", "disturbance")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("t (s)")
    ax.legend(fontsize=7, loc="center left")
    axes[0].set_title(title if title is not None else describe_run(log), fontsize=9)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ fig. 4
def potential_snapshots(condition: str = "uncertain", seed: int = 0, moments=(0.0, 2.0, 6.0),
                        half: float = 0.25, n: int = 11, controller=None) -> list[dict]:
    """Fig. 4's snapshots: :func:`aicon_lite.drawer.potential.snapshots` (the same arguments)."""
    from .potential import snapshots

    return snapshots(condition, seed, moments, half, n, controller)


def grid_behaviours(P: np.ndarray, labels) -> np.ndarray:
    """The behaviour of each grid point's winning path (``P``: path indices, -1 = the sum ablation)."""
    return np.array([["sum" if p < 0 else behaviour(labels[p]) for p in row] for row in np.atleast_2d(P)])


def draw_potential(snap: dict, labels, ax, legend: bool = True):
    """One fig. 4 panel: arrows of the steepest EE direction in xz, coloured by the winning path's behaviour."""
    X, Z = np.meshgrid(snap["xs"], snap["zs"])
    beh = grid_behaviours(snap["P"], labels)
    for b in (*BEHAVIOURS, "sum"):
        m = beh == b
        if m.any():
            ax.quiver(X[m], Z[m], snap["U"][m], snap["W"][m], color=BEHAVIOUR_COLORS[b], scale=25, width=0.006,
                      label=b)
    ax.plot(*snap["handle_est"][[0, 2]], "k*", ms=13, label="handle estimate")
    ax.plot(*snap["true_handle"][[0, 2]], "rx", ms=9, mew=2, label="true handle (truth)")
    ax.plot(*snap["ee"][[0, 2]], "o", color="#1971C2", ms=7, label="EE now")
    ax.set_title(f"t = {snap['t']:.1f} s, trace Σ = {snap['trace']:.1e} m²", fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_aspect("equal")
    if legend:
        ax.legend(fontsize=6, loc="lower left")
    return ax


# ------------------------------------------------------------------ experiments (figs. 5c/5d, 6)
def run_evaluation(controllers, conditions, trials: int, seed: int = 0, out=None, workers: int | None = None,
                   log_every: int = 5):
    """:func:`aicon_lite.drawer.experiments.evaluate` for a notebook: into a temporary folder unless ``out``
    is given, and with the caller's matplotlib backend restored afterwards (``evaluate`` switches to Agg to
    write its plots, which would silence a notebook's inline figures). Returns ``(rows, out_dir)``."""
    import tempfile
    from pathlib import Path

    import matplotlib

    from .experiments import evaluate

    backend = matplotlib.get_backend()
    out = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="aicon_eval_"))
    try:
        rows = evaluate(list(controllers), list(conditions), trials, seed, out, workers, log_every)
    finally:
        if matplotlib.get_backend() != backend:
            _restore_backend(backend)
    return rows, out


def _restore_backend(backend: str) -> None:
    """Back to ``backend``; IPython's inline backend needs its magic (its display hooks go with Agg)."""
    ip = None
    try:
        from IPython import get_ipython

        ip = get_ipython()
    except ImportError:
        pass
    if ip is not None and "inline" in backend:
        ip.run_line_magic("matplotlib", "inline")
    else:
        plt.switch_backend(backend)


def load_results(path) -> list[dict]:
    """Rows of a finished evaluation (its ``results.json``, or the folder that holds it)."""
    import json
    from pathlib import Path

    p = Path(path)
    return json.loads((p / "results.json" if p.is_dir() else p).read_text())


def success_counts(rows) -> dict[tuple[str, str], tuple[int, int]]:
    """(controller, condition) -> (successes, trials)."""
    out: dict = {}
    for r in rows:
        k, n = out.get((r["controller"], r["condition"]), (0, 0))
        out[(r["controller"], r["condition"])] = (k + bool(r["success"]), n + 1)
    return out


def _grouped_axes(rows, conditions, controllers, ax):
    """(conditions, controllers, axes, bar width) for bars grouped by condition, one per controller."""
    conds = list(conditions or dict.fromkeys(r["condition"] for r in rows))
    ctrls = list(controllers or dict.fromkeys(r["controller"] for r in rows))
    if ax is None:
        _, ax = plt.subplots(figsize=(1.8 + 1.6 * len(conds), 3.4))
    return conds, ctrls, ax, 0.8 / max(1, len(ctrls))


def plot_success(rows, ax=None, conditions=None, controllers=None, title: str = ""):
    """Bars of the success rate per condition and controller with 95 % Wilson intervals (figs. 5c, 6)."""
    from .experiments import wilson

    counts = success_counts(rows)
    conds, ctrls, ax, w = _grouped_axes(rows, conditions, controllers, ax)
    for i, c in enumerate(ctrls):
        kn = [counts.get((c, cd), (0, 0)) for cd in conds]
        p = np.array([k / n if n else np.nan for k, n in kn])
        ci = np.array([wilson(k, n) for k, n in kn])
        err = np.abs(np.stack([p - ci[:, 0], ci[:, 1] - p]))
        ax.bar(np.arange(len(conds)) + (i - (len(ctrls) - 1) / 2) * w, p, w, yerr=err, capsize=2, label=c)
    ax.set_xticks(range(len(conds)), conds, rotation=15, fontsize=8)
    ax.set_ylim(0, 1.3)
    ax.set_yticks(np.linspace(0, 1, 6))
    ax.set_ylabel("success rate (95% Wilson CI)")
    ax.legend(fontsize=7, loc="upper center", ncol=len(ctrls))
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_metric(rows, key: str, ax=None, conditions=None, controllers=None, ylabel: str | None = None,
                title: str = "", only_success: bool = False):
    """Mean of a per-trial metric (``t_end``, ``path_length``, ``jerk_rms``) per condition and controller,
    with the trials as dots."""
    conds, ctrls, ax, w = _grouped_axes(rows, conditions, controllers, ax)
    for i, c in enumerate(ctrls):
        xs = np.arange(len(conds)) + (i - (len(ctrls) - 1) / 2) * w
        vals = [[r.get(key, np.nan) for r in rows if r["controller"] == c and r["condition"] == cd
                 and (r["success"] or not only_success)] for cd in conds]
        ax.bar(xs, [np.nanmean(v) if v else np.nan for v in vals], w, alpha=0.6, label=c)
        for x, v in zip(xs, vals):
            ax.plot(np.full(len(v), x), v, "k.", ms=3)
    ax.set_xticks(range(len(conds)), conds, rotation=15, fontsize=8)
    ax.set_ylabel(ylabel or key)
    ax.set_ylim(0, ax.get_ylim()[1] * 1.25)
    ax.legend(fontsize=7, loc="upper center", ncol=len(ctrls))
    if title:
        ax.set_title(title, fontsize=9)
    return ax
