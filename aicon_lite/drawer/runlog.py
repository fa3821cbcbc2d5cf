"""Per-tick run log of a drawer episode, as JSON.

Every tick: time, the chosen path (node names), every path's norm, EE pose, the camera
position and the detection's ray in world axes (``cam_pos``, ``det_ray``), ``p_visible``,
``p_grasped``, ``trace Sigma_drawer``, ``Sigma_kin`` (diagonal), the ``q`` estimate, the
handle and axis estimates, the actions, and -- for evaluation only, never read by a
controller -- ground truth (true ``q``, handle, axis, grasp, visibility, disturbance).

Success (stated once, used everywhere): the true opening is within ``SUCCESS_TOL`` of the
scenario's ``target`` (``TARGET`` unless it says otherwise) at the end of the episode. The
episode ends at the scenario's time limit or earlier once the true opening has stayed
within the tolerance for ``SETTLE`` seconds (evaluation-side early stop; the controller is
not told), or when the controller stops (NaN / diverging estimator), always with a stated
reason (``RunLog.stop``: :class:`aicon_lite.drawer.episode.Stop`'s value, and ``reason``).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .limits import CAPS

TARGET = 0.20       #: m, the default target opening (the paper's 20 cm)
SUCCESS_TOL = 0.02  #: m, a run succeeds when the true opening ends this close to the target
SETTLE = 1.0        #: s within the tolerance after which an episode ends early


def _f(x, nd: int = 6):
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_f(v, nd) for v in np.asarray(x).tolist()] if np.ndim(x) else _f(float(x), nd)
    if isinstance(x, float):
        return float(f"{x:.{nd}g}") if np.isfinite(x) else None
    return x


def motion_metrics(t, ee_pos, a_ee, a_hand=None, path=None) -> dict:
    """EE path length (m), rms acceleration and jerk of the commanded EE velocity (m/s^2,
    m/s^3), from *every* control tick: ``t`` (T,), ``ee_pos`` (T, 3), ``a_ee`` (T, >= 3).
    (From a thinned log the differences would span several ticks and say little.) With
    the hand command ``a_hand`` (T,) and winning ``path`` (T,) also where the jerk comes
    from (:func:`jerk_sources`): its shares at the hand's starts and stops and at path
    switches, and the jerk rms off the hand's starts and stops.

    The robot's jerk is not only the EE's travel: with a 6-D twist and the hand also the
    jerk rms of the angular command (``jerk_rms_ang``, rad/s^3), of the hand command
    (``jerk_rms_hand``, 1/s^3) and of the whole action in units of its caps
    (``jerk_action``, 1/s^2: linear / 0.06 m/s, angular / 0.15 rad/s, hand / 2 /s), so that
    a hand or wrist chattering back and forth counts as the jerky behaviour it is."""
    p = np.asarray(ee_pos, float)
    a = np.asarray(a_ee, float) if len(a_ee) else np.zeros((0, 3))
    v = a[:, :3]
    dt = float(np.diff(t).mean()) if len(t) > 1 else 0.04
    out = {"path_length": float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0,
           "jerk_rms": 0.0, "accel_rms": 0.0}
    if len(v) > 2:
        rms = lambda x: float(np.sqrt(_jerk_sq(x, dt).mean()))  # noqa: E731
        out["jerk_rms"] = rms(v)
        out["accel_rms"] = float(np.sqrt(((np.diff(v, axis=0) / dt) ** 2).sum(axis=1).mean()))
        if a.shape[1] >= 6:
            out["jerk_rms_ang"] = rms(a[:, 3:6])
        if a_hand is not None:
            h = np.asarray(a_hand, float).reshape(-1, 1)
            out["jerk_rms_hand"] = rms(h)
            if "jerk_rms_ang" in out:
                out["jerk_action"] = rms(np.hstack([v / CAPS.v, a[:, 3:6] / CAPS.w, h / CAPS.hand]))
        if a_hand is not None and path is not None:
            js = jerk_sources(t, a_ee, a_hand, path)
            out.update(jerk_share_hand=js["share_hand_switch"], jerk_share_path=js["share_path_switch"],
                       jerk_rms_off_hand=_f(js["jerk_rms_off_hand"]))  # NaN (no such tick) -> None in JSON
    return out


def _jerk_sq(v: np.ndarray, dt: float) -> np.ndarray:
    """Squared jerk of a velocity command ``v`` (T, k) sampled every ``dt``: (T-2,), centred on ticks 1 .. T-2."""
    return ((np.diff(v, n=2, axis=0) / dt ** 2) ** 2).sum(axis=1)


def hand_moving(a_hand, hand_min: float | None = None) -> np.ndarray:
    """Per tick: does the hand move? ``|a_hand|`` (1/s) at ``hand_min`` or more, by default 10 %
    of the hand's rate cap (so that the sum's slow chatter of the hand does not count)."""
    if hand_min is None:
        hand_min = 0.1 * CAPS.hand
    return np.abs(np.asarray(a_hand, float).ravel()) >= hand_min


def jerk_sources(t, a_ee, a_hand, path, hand_min: float | None = None) -> dict:
    """Where the squared jerk of the commanded EE velocity comes from (a log of every tick).

    A *hand switch* is a tick at which the hand starts or stops moving (:func:`hand_moving`).
    Under eq. 4 with one
    candidate per tick, that is where the EE command stops or restarts: the hand and the
    EE twist are separate candidates. A *path switch* is a change of the winning path
    while the hand does not switch. A step of the command between ticks ``s`` and ``s+1``
    shows in the second differences centred on ``s`` and ``s+1``; those are the ticks
    charged to it.

    Returns the jerk rms (m/s^3); the shares of the squared jerk charged to hand switches,
    to path switches and to the rest (they sum to 1); the jerk rms over the ticks not
    charged to a hand switch (``jerk_rms_off_hand``: the fair comparison of the rules, as
    the sum, descending one function, has no path switches) and over the rest alone; the
    numbers of switches; and the share of ticks in each class. An rms over no ticks is NaN.
    """
    moving, p = hand_moving(a_hand, hand_min), np.asarray(path).ravel()
    lengths = (len(t), len(a_ee), len(moving), len(p))
    if lengths[0] < 3 or len(set(lengths)) > 1:
        raise ValueError(f"jerk_sources needs at least 3 ticks of t, a_ee, a_hand and path alike, got {lengths}")
    v = np.asarray(a_ee, float)
    if v.ndim != 2 or v.shape[1] < 3:
        raise ValueError(f"jerk_sources needs a_ee of shape (T, >= 3), got {v.shape}")
    v = v[:, :3]
    j2 = _jerk_sq(v, float(np.diff(np.asarray(t, float)).mean()))
    hand_sw = np.flatnonzero(moving[1:] != moving[:-1])             # between s and s+1
    path_sw = np.flatnonzero(p[1:] != p[:-1])
    charged = np.zeros((2, len(v)), bool)
    for row, sw in enumerate((hand_sw, path_sw)):
        charged[row, sw] = charged[row, sw + 1] = True
    charged = charged[:, 1:-1]                                      # align with j2's centres
    charged[1] &= ~charged[0]
    rest = ~(charged[0] | charged[1])
    total = float(j2.sum())
    share = [float(j2[c].sum()) / total if total > 0 else 0.0 for c in charged]
    rms = lambda m: float(np.sqrt(j2[m].mean())) if m.any() else float("nan")  # noqa: E731
    return {"jerk_rms": float(np.sqrt(j2.mean())), "jerk_rms_off_hand": rms(~charged[0]), "jerk_rms_rest": rms(rest),
            "share_hand_switch": share[0], "share_path_switch": share[1],
            "share_rest": max(0.0, 1.0 - share[0] - share[1]),
            "hand_switches": int(len(hand_sw)), "path_switches": int(len(np.setdiff1d(path_sw, hand_sw))),
            "ticks_hand_switch": float(charged[0].mean()), "ticks_path_switch": float(charged[1].mean())}


@dataclass
class RunLog:
    controller: str
    scenario: str
    seed: int
    success: bool = False
    reason: str = ""
    t_end: float = 0.0
    final_q: float = 0.0
    stop: str = ""              #: why the episode ended (an :class:`aicon_lite.drawer.episode.Stop` value)
    path_labels: list = field(default_factory=list)
    ticks: list = field(default_factory=list)  #: one dict per tick
    meta: dict = field(default_factory=dict)

    def add(self, **kw) -> None:
        self.ticks.append({k: _f(v) for k, v in kw.items()})

    def column(self, key: str) -> np.ndarray:
        return np.asarray([t.get(key) for t in self.ticks], dtype=float)

    def jerk_sources(self) -> dict:
        """:func:`jerk_sources` of this log (which must hold every tick: ``log_every=1``)."""
        return jerk_sources(*(self.column(k) for k in ("t", "a_ee", "a_hand", "path")))

    def to_dict(self) -> dict:
        return asdict(self)

    def save(self, path: str | Path) -> Path:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(self.to_dict()))
        return p

    @classmethod
    def load(cls, path: str | Path) -> "RunLog":
        return cls(**json.loads(Path(path).read_text()))

    def summary(self) -> dict:
        """Metrics of one run: success, time, EE path length and jerk (for the sum ablation).

        The motion metrics come from every tick (``meta['motion']``, written by the episode
        loop); a log without them falls back to its own (possibly thinned) ticks."""
        out = {"controller": self.controller, "scenario": self.scenario, "seed": self.seed,
               "success": self.success, "reason": self.reason, "t_end": self.t_end, "final_q": self.final_q}
        out.update(self.meta.get("gradients", {}))
        if "motion" in self.meta:
            out.update(self.meta["motion"])
        elif self.ticks and "ee" in self.ticks[0]:
            hand = [self.column(k) for k in ("a_hand", "path")] if {"a_hand", "path"} <= self.ticks[0].keys() \
                else [None, None]
            out.update(motion_metrics(self.column("t"), [t["ee"][:3] for t in self.ticks], self.column("a_ee"), *hand))
        return out
