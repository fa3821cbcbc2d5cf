"""One drawer episode: the bounded loop of observe -> decide -> act (paper §V-C).

``run_episode`` resets the world on the scenario its seed draws
(:func:`~aicon_lite.drawer.draw.draw`), hands the controller the first observation and
the prior, and then per tick calls ``controller.step(obs)`` and ``env.step``. It logs
every tick (:mod:`.runlog`) and stops for one of the reasons of :class:`Stop`: the time
limit, the controller giving up (NaN, a diverging estimator), or -- on the evaluation's
side, the controller is not told -- the true opening having settled at the scenario's
``target``. Success is the evaluation's rule: the true opening within ``SUCCESS_TOL`` of
the target at the end.

The log's ``meta['scenario']`` is the concrete scenario of the episode, so that a failed
trial can be rerun exactly (``python -m aicon_lite.drawer run --rerun LOG.json``).
"""
from __future__ import annotations

import enum
import math
import time

import numpy as np

from .aicon.controller import prior_belief
from .controllers import Controller, make_controller
from .env import DrawerEnv
from .render import VideoWriter, side_by_side, with_caption
from .runlog import SETTLE, SUCCESS_TOL, RunLog, motion_metrics
from .scenario import Scenario


class Stop(enum.Enum):
    """Why an episode ended."""

    TIME_LIMIT = "time_limit"      #: the scenario's (or the caller's) time limit
    SETTLED = "settled"            #: the true opening stayed within the tolerance for SETTLE s
    CONTROLLER = "controller"      #: the controller asked to stop (its reason in the log)


def run_episode(controller: str | Controller, scenario: Scenario, seed: int = 0, *, video: str | None = None,
                time_limit: float | None = None, target: float | None = None, log_every: int = 1,
                render_every: int = 2, env: DrawerEnv | None = None) -> RunLog:
    """One bounded episode; returns the run log (success, reason, stop, per-tick records).

    ``controller``: a name (:data:`~aicon_lite.drawer.controllers.CONTROLLER_NAMES`) or a
    :class:`~aicon_lite.drawer.controllers.Controller`. ``target`` overrides the scenario's
    target opening. ``env``: a world to reuse (it is reset, not closed); by default a fresh
    one is made and closed.
    """
    if target is not None:
        scenario = scenario.replace(target=float(target))
    own_env = env is None
    if own_env:
        env = DrawerEnv(scenario, seed=seed)
    obs, info = env.reset(seed, scenario)
    sc = env.scenario                       # the concrete draw of this seed
    target = sc.target
    ctrl = make_controller(controller, seed, target) if isinstance(controller, str) else controller
    cname = controller if isinstance(controller, str) else getattr(controller, "name", "custom")
    ctrl.reset(obs, prior_belief(sc, info))
    limit = float(time_limit if time_limit is not None else sc.time_limit)
    log = RunLog(cname, scenario.name, int(seed), path_labels=list(ctrl.path_labels()))
    writer = VideoWriter(video, fps=1.0 / (env.dt * render_every)) if video else None
    caption = path_caption(ctrl) if video else None
    settled_since = None
    stop, reason = Stop.TIME_LIMIT, f"time limit {limit:.0f} s reached"
    t0 = time.perf_counter()
    motion = ([], [], [], [], [])  # every tick's t, EE position, EE and hand command, path (for the metrics;
    # the log may be thinned)
    align = []             # every tick's cos(steepest, sum) (AICON controllers)
    try:
        for k in range(int(round(limit / env.dt))):
            d = ctrl.step(obs)
            if d.stop:
                stop, reason = Stop.CONTROLLER, d.stop
                break
            for m, x in zip(motion, (obs.t, obs.ee_pos, d.a_ee, d.a_hand, d.path)):
                m.append(np.array(x, float))
            if "align_sum" in (getattr(d, "extra", None) or {}):
                align.append(d.extra["align_sum"])
            if k % log_every == 0:
                v = d.values
                cam_pos, cam_rot = obs.camera_pose()
                det = obs.detection
                rec = dict(t=obs.t, path=d.path, a_ee=d.a_ee, a_hand=d.a_hand, ee=np.concatenate([obs.ee_pos, obs.ee_quat]),
                           cam_pos=cam_pos,  # the detection's world ray (None: not detected), for viewpoint metrics
                           det_ray=cam_rot @ np.asarray(det.ray) if det is not None and det.detected else None,
                           true_q=info.drawer_q, true_handle=info.handle_pos, true_axis=info.drawer_axis,
                           grasped=info.grasped, visible=info.handle_visible, disturbance=info.disturbance)
                if "Sigma_drawer" in v:
                    rec.update(norms=d.norms, p_visible=float(v["p_visible"]), p_grasped=float(v["p_grasped"]),
                               tr_sigma_drawer=float(np.trace(v["Sigma_drawer"])),
                               sigma_kin=np.diag(v["Sigma_kin"]), q_est=float(v["x_kin"][2]),
                               handle_est=v["x_drawer"], axis_est=_axis(v["x_kin"]),
                               hand=float(v["x_hand"][0]), detected=float(v["w_det"]))
                rec.update(getattr(d, "extra", {}) or {})
                log.add(**rec)
            obs, info = env.step(d.a_ee, d.a_hand)
            if writer is not None and k % render_every == 0:
                frame = env.render_overview(480, 360)
                frame = side_by_side(frame, obs.image) if obs.image is not None else frame
                writer.append(with_caption(frame, *caption(d.path)))
            if abs(info.drawer_q - target) <= SUCCESS_TOL:
                settled_since = obs.t if settled_since is None else settled_since
                if obs.t - settled_since >= SETTLE:
                    stop, reason = Stop.SETTLED, f"opening settled within {SUCCESS_TOL * 100:.0f} cm of target"
                    break
            else:
                settled_since = None
    finally:
        if writer is not None:
            writer.close()
        if own_env:
            env.close()
    log.t_end = float(obs.t)
    log.final_q = float(info.drawer_q)
    # a controller that gave up (a diverging estimator) has failed, wherever the drawer ended
    log.success = bool(stop is not Stop.CONTROLLER and abs(info.drawer_q - target) <= SUCCESS_TOL)
    log.stop = stop.value
    log.reason = reason if log.success else f"failed: {reason} (true q = {info.drawer_q:.3f} m)"
    log.meta = {"wall_s": time.perf_counter() - t0, "dt": env.dt, "target": target, "time_limit": limit,
                "scenario": sc.to_dict(), "motion": motion_metrics(*motion)}
    if align:
        log.meta["gradients"] = {"align_sum_median": float(np.median(align)),
                                 "align_sum_below_0.9": float(np.mean(np.asarray(align) < 0.9))}
    return log


def path_caption(ctrl):
    """``path -> (text, colour)`` for the video's caption: the winning path's sub-behaviour for an
    AICON controller (its colour as in the figures), else the controller's own step label."""
    labels = list(ctrl.path_labels())
    net = getattr(getattr(ctrl, "d", None), "net", None)
    if net is not None:
        from .aicon.behaviours import BEHAVIOUR_COLORS, label_behaviours
        names = label_behaviours(labels, net)

        def caption(path: int) -> tuple[str, str]:
            b = "sum" if path < 0 else names[path]
            return (f"{ctrl.name}: steepest path = {b}" if b != "sum" else f"{ctrl.name}: sum of all paths",
                    BEHAVIOUR_COLORS.get(b, "#868E96"))
    else:
        def caption(path: int) -> tuple[str, str]:
            return (f"{getattr(ctrl, 'name', 'controller')}: {labels[path] if 0 <= path < len(labels) else ''}",
                    "#868E96")
    return caption


def _axis(x_kin) -> list:
    phi, th = float(x_kin[0]), float(x_kin[1])
    return [math.cos(th) * math.cos(phi), math.cos(th) * math.sin(phi), math.sin(th)]
