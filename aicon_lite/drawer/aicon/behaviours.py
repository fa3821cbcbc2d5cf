"""The sub-behaviours of paper §V-B as paths of the drawer network, and what a run log says about them.

Nothing here takes part in control: it names what the controller did. A path of G(g, a)
(eq. 4) stands for one sub-behaviour, read from the quantities it passes in each
unrolled tick (:func:`behaviour`):

* **grasp**: the hand action (``a_hand -> x_hand -> p_grasped -> ...``);
* otherwise the first tick segment that passes ``p_visible`` (**visibility**: turn the
  camera towards the handle so that the next bearing counts), ``Sigma_drawer`` (**view
  change**: a new viewpoint shrinks the handle's covariance, which raises the expected
  grasp quality) or ``p_grasped`` (**approach**: move the EE to the grasp pose), in that
  order within the segment;
* a path through none of them moves the held handle, and so ``q``: **pull**.

Run-log helpers (:func:`tick_behaviours`, :func:`behaviour_timeline`,
:func:`segment_paths`, :func:`behaviour_shares`, :func:`describe_run`) read the winning
path of every logged tick. :func:`perception_metrics` measures, per trial, how much the
robot perceived *interactively* before it grasped: the share of pre-grasp ticks in which
a view-change or visibility path won, the angle between the camera rays of the handle
detections it used (a triangulation baseline), how far ``trace Sigma_drawer`` fell by the
first grasp, and, after a heavy disturbance, whether the handle was seen again before the
re-grasp. Ground truth (was the handle held, was a disturbance on) only marks *when*;
the perception itself is the robot's own.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ...core import PathInfo
from . import network as NW

#: the sub-behaviours of §V-B, in the order the paper tells them
BEHAVIOURS = ("pull", "approach", "grasp", "view change", "visibility")
#: one colour per behaviour (and one for the sum ablation's pseudo-path), used by every figure
BEHAVIOUR_COLORS = {"pull": "#2F9E44", "approach": "#1971C2", "grasp": "#F08C00",
                    "view change": "#AE3EC9", "visibility": "#E03131", "sum": "#495057"}
#: what each behaviour does, in one sentence
BEHAVIOUR_TEXT = {
    "pull": "moves the held handle along the estimated axis: a_ee changes x_kin directly, with the grasp of "
            "the tick before as its gain",
    "approach": "moves the EE towards the grasp pose: a_ee -> x_ee -> p_grasped -> w_grasp, and the next tick's "
                "pull moves q",
    "grasp": "closes (or re-opens) the hand: a_hand -> x_hand -> p_grasped -> w_grasp => ...",
    "view change": "moves the camera so that the next bearing shrinks Sigma_drawer (triangulation), which raises "
                   "the expected grasp quality",
    "visibility": "turns the camera towards the handle: a_ee -> x_ee -> p_visible -> w_cam -> Sigma_drawer -> ...",
}
#: the path of fig. 4 that stands for each behaviour, as its node names per unrolled tick
REPRESENTATIVE = {
    "pull": (("a_ee", "x_kin"), ("x_kin", "g")),
    "approach": (("a_ee", "x_ee", "p_grasped", "w_grasp"), ("x_kin", "g")),
    "grasp": (("a_hand", "x_hand", "p_grasped", "w_grasp"), ("x_kin", "g")),
    "view change": (("a_ee", "x_ee", "Sigma_drawer", "p_grasped", "w_grasp"), ("x_kin", "g")),
    "visibility": (("a_ee", "x_ee", "p_visible", "w_cam", "Sigma_drawer", "p_grasped", "w_grasp"), ("x_kin", "g")),
}
#: a view change or a visibility path: the robot moves to perceive
PERCEIVING = ("view change", "visibility")


# ------------------------------------------------------------------ paths -> behaviours
def segments(path: PathInfo) -> tuple[tuple[str, ...], ...]:
    """The node names of ``path`` grouped by unrolled tick: ``((a_ee, x_ee), (x_ee, p_visible, ...), ...)``."""
    out: list[tuple[int, list[str]]] = []
    for name, tick in path.nodes:
        if out and out[-1][0] == tick:
            out[-1][1].append(name)
        else:
            out.append((tick, [name]))
    return tuple(tuple(names) for _, names in out)


def behaviour(path: PathInfo) -> str:
    """The sub-behaviour a path stands for (see the module docstring), from its node names."""
    if path.action == "a_hand":
        return "grasp"
    for seg in segments(path):
        if "p_visible" in seg:
            return "visibility"
        if "Sigma_drawer" in seg:
            return "view change"
        if "p_grasped" in seg:
            return "approach"
    return "pull"


def _network(net):
    return NW.build() if net is None else net


def path_table(net=None) -> list[tuple[int, str, str]]:
    """(index, label, behaviour) of every path of ``net`` (default: the compiled network of the default parameters)."""
    return [(k, p.label(), behaviour(p)) for k, p in enumerate(_network(net).paths)]


def representative_paths(net=None) -> dict[str, int]:
    """behaviour -> index of its path in :data:`REPRESENTATIVE`, else of its shortest path (every behaviour with one)."""
    paths = _network(net).paths
    out = {}
    for b in BEHAVIOURS:
        mine = [k for k, p in enumerate(paths) if behaviour(p) == b]
        exact = [k for k in mine if segments(paths[k]) == REPRESENTATIVE[b]]
        if exact or mine:
            out[b] = exact[0] if exact else min(mine, key=lambda k: (len(paths[k].nodes), k))
    return out


def label_behaviours(labels, net=None) -> list[str]:
    """The behaviour of each path label of a run log, found among ``net``'s paths by label.

    A label the network does not have (a log of another network) is a ``ValueError`` that names it.
    """
    by_label = {p.label(): behaviour(p) for p in _network(net).paths}
    missing = [lab for lab in labels if lab not in by_label]
    if missing:
        raise ValueError(f"the run log names {len(missing)} path(s) this network does not have, e.g. "
                         f"{missing[0]!r}: it was logged with another network")
    return [by_label[lab] for lab in labels]


# ------------------------------------------------------------------ run logs
def tick_behaviours(log, net=None) -> list[str]:
    """The behaviour of the winning path in every logged tick (``"sum"``: the sum ablation; ``""``: no path)."""
    names = label_behaviours(log.path_labels, net) if log.path_labels else []
    out = []
    for t in log.ticks:
        p = t.get("path")
        if p is None or not names:
            out.append("")
        elif int(p) < 0:
            out.append("sum")
        else:
            out.append(names[int(p)])
    return out


def behaviour_timeline(log, min_ticks: int = 5, net=None) -> list[tuple[float, float, str]]:
    """(t_start, t_end, behaviour) segments of a run.

    Selection flickers between near-equal paths, so each tick first takes the most
    frequent behaviour in a window of ``2 min_ticks + 1`` ticks around it (its own on a
    tie), then runs shorter than ``min_ticks`` are merged into the segment before.
    """
    ts = [t["t"] for t in log.ticks]
    raw = tick_behaviours(log, net)
    smooth = []
    for i, b in enumerate(raw):
        win = raw[max(0, i - min_ticks):i + min_ticks + 1]
        best = max(win.count(x) for x in set(win))
        smooth.append(b if win.count(b) == best else max(sorted(set(win)), key=win.count))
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


def segment_paths(log, min_ticks: int = 5, net=None) -> list[tuple[float, float, str, int]]:
    """(t_start, t_end, behaviour, path) per :func:`behaviour_timeline` segment, with the path of that
    behaviour that won most often inside it (-1: the sum ablation): the network picture of each phase."""
    ts = np.array([t["t"] for t in log.ticks])
    ps = np.array([-1 if t.get("path") is None else int(t["path"]) for t in log.ticks])
    beh = np.array(tick_behaviours(log, net), dtype=object)
    out = []
    for t0, t1, b in behaviour_timeline(log, min_ticks, net):
        inside = (ts >= t0) & (ts <= t1)
        mine = ps[inside & (beh == b)]
        vals, counts = np.unique(mine if len(mine) else ps[inside], return_counts=True)
        out.append((t0, t1, b, int(vals[np.argmax(counts)])))
    return out


def behaviour_shares(log, net=None) -> dict[str, float]:
    """Fraction of logged ticks in which each behaviour's path was the steepest (behaviours that won at all)."""
    b = tick_behaviours(log, net)
    n = max(1, len(b))
    return {k: b.count(k) / n for k in (*BEHAVIOURS, "sum") if b.count(k)}


def describe_run(log, net=None) -> str:
    """One line: controller, scenario, seed, outcome, time, and the behaviour sequence."""
    seq = " → ".join(b for _, _, b in behaviour_timeline(log, net=net)) or "(no paths logged)"
    ok = "success" if log.success else "FAILED"
    return f"{log.controller} on {log.scenario} (seed {log.seed}): {ok} at t = {log.t_end:.1f} s; {seq}"


# ------------------------------------------------------------------ interactive perception
class PerceptionMetrics(NamedTuple):
    """How one trial perceived before it grasped (:func:`perception_metrics`); NaN / None where undefined."""

    pre_grasp_ticks: int          #: logged ticks before the first grasp (all ticks if there was none)
    view_change_share: float      #: share of those in which a view-change path won
    visibility_share: float       #: ... a visibility path
    perceiving_share: float       #: ... either of the two
    views: int                    #: handle detections (logged ticks) before the first grasp
    baseline_deg: float           #: largest angle between their camera rays (deg; 0 for fewer than two)
    trace_start: float            #: trace Sigma_drawer (m^2) in the first logged tick
    trace_at_grasp: float         #: ... in the tick of the first grasp (NaN: never grasped)
    trace_fall: float             #: trace_start / trace_at_grasp (NaN: never grasped)
    heavy: bool                   #: a heavy disturbance happened
    regrasped: bool | None        #: held again after the disturbance took it (None: no heavy one, or it took nothing)
    seen_before_regrasp: bool | None  #: a detection after the loss and before the re-grasp (or the run's end)


def _first(mask) -> int | None:
    idx = np.flatnonzero(np.asarray(mask, bool))
    return int(idx[0]) if len(idx) else None


def max_ray_angle(rays) -> float:
    """Largest angle (rad) between any two of the directions ``rays`` (N, 3); 0 for fewer than two."""
    r = np.asarray(rays, float).reshape(-1, 3)
    if len(r) < 2:
        return 0.0
    r = r / np.linalg.norm(r, axis=1, keepdims=True)
    return float(np.arccos(np.clip(r @ r.T, -1.0, 1.0)).max())


def perception_metrics(log, net=None) -> PerceptionMetrics:
    """The interactive-perception metrics of one trial's run log.

    Read per logged tick: the winning path (its behaviour), ``detected`` and ``det_ray``
    (the detection's camera ray in world axes, logged by the episode loop), ``tr_sigma_drawer``,
    and, as markers of *when*, the true grasp ``grasped`` and the active ``disturbance``.
    The first grasp is the first tick the hand truly holds the handle. The baseline angle is
    the largest angle between the camera rays of the detections before it: two bearings
    that differ by a wide angle fix the handle's depth (triangulation), one ray (or rays
    from one viewpoint) does not. After a heavy disturbance the loss is the first tick from
    its onset with the handle not held, the re-grasp the next tick it is held.
    Exact with a log of every tick (``log_every=1``); a thinned log gives the same
    quantities over its logged ticks.
    """
    ticks = log.ticks
    if not ticks:
        raise ValueError("perception_metrics: the run log has no ticks")
    need = {"grasped", "detected", "tr_sigma_drawer"} - set(ticks[0])
    if need:
        raise ValueError(f"perception_metrics: the run log lacks {sorted(need)} (not an AICON run log?)")
    grasped = np.array([bool(t.get("grasped")) for t in ticks])
    detected = np.array([(t.get("detected") or 0.0) > 0.5 for t in ticks])
    beh = tick_behaviours(log, net)
    kg = _first(grasped)
    pre = slice(0, len(ticks) if kg is None else kg)
    pre_beh = beh[pre]
    n = len(pre_beh)
    share = {b: (pre_beh.count(b) / n if n else float("nan")) for b in PERCEIVING}
    rays = [t["det_ray"] for t, d in zip(ticks[pre], detected[pre]) if d and t.get("det_ray") is not None]
    tr = np.array([t["tr_sigma_drawer"] if t.get("tr_sigma_drawer") is not None else np.nan for t in ticks], float)
    tr_g = float(tr[kg]) if kg is not None else float("nan")
    heavy_on = np.array([t.get("disturbance") == "heavy" for t in ticks])
    kh = _first(heavy_on)
    regrasped = seen = None
    if kh is not None:
        kl = _first(~grasped[kh:])
        if kl is not None:                  # else the hand never let go: nothing to find again
            kl += kh
            kr = _first(grasped[kl:])
            end = len(ticks) if kr is None else kl + kr
            regrasped, seen = kr is not None, bool(detected[kl:end].any())
    return PerceptionMetrics(
        pre_grasp_ticks=n, view_change_share=share["view change"], visibility_share=share["visibility"],
        perceiving_share=share["view change"] + share["visibility"], views=len(rays),
        baseline_deg=math.degrees(max_ray_angle(rays)), trace_start=float(tr[0]), trace_at_grasp=tr_g,
        trace_fall=float(tr[0] / tr_g) if kg is not None and tr_g > 0 else float("nan"),
        heavy=kh is not None, regrasped=regrasped, seen_before_regrasp=seen)


#: the :class:`PerceptionMetrics` fields an evaluation row carries (prefixed ``ip_``)
ROW_METRICS = ("pre_grasp_ticks", "view_change_share", "visibility_share", "views", "baseline_deg", "trace_fall")


def perception_row(log, net=None) -> dict:
    """:func:`perception_metrics` of an AICON run log as flat ``ip_*`` fields of its evaluation row;
    ``{}`` for a log without the estimator's fields (a planner's) or with paths of another network."""
    try:
        m = perception_metrics(log, net)
    except ValueError:
        return {}
    return {f"ip_{k}": getattr(m, k) for k in ROW_METRICS}

