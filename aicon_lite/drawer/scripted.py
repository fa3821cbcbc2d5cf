"""A scripted drawer opener that cheats with ground truth (a test of the world).

Approach -> grasp -> move the drawer to the scenario's ``target`` opening (pull it
open, or push an open drawer shut), using the *true* handle pose and drawer axis
from ``Info``.  It is not the paper's method (§V uses no ground truth and no
phases); it checks that the world is solvable -- reachable, graspable, and
that the grasp holds against damping and friction -- and it defines the
feasible workspace (:mod:`.workspace`): where it succeeds.  Every phase has a
time budget; failures carry a reason.  Success is the evaluation's rule: the
true opening within :data:`~aicon_lite.drawer.runlog.SUCCESS_TOL` of the target.

The policy is a pure function ``opener_policy(state, obs, info) -> (a_ee,
a_hand, state)``; ``run_scripted`` is the bounded loop around it.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .kinematics import clip_twist, rot_log
from .observation import Info, Observation
from .runlog import SUCCESS_TOL

PREGRASP_DIST = 0.10     # m in front of the handle, along the axis
GRASP_OFFSET = 0.013     # m: TCP this far past the bar centre (into the drawer) so the pads centre on it
PULL_SPEED = 0.10        # m/s
PULL_GAIN = 2.0          # 1/s: the pull slows down over the last 5 cm
AT_TARGET = 0.004        # m: close enough to the target to stop and hold
#: m: off the approach line by more than this, the opener starts again from the pre-grasp pose (the
#: handle moved). Below it the servo corrects: the open fingers clear the bar by 2.9 cm, and near
#: the shoulder singularity the arm drifts up to 1.3 cm off the line while it reaches in.
APPROACH_LATERAL = 0.02
MAX_REGRASPS = 2
BUDGET = {"pregrasp": 8.0, "approach": 5.0, "grasp": 2.0, "pull": 8.0, "hold": 0.4}


def grasp_rotation(axis) -> np.ndarray:
    """EE orientation for a grasp: approach (z) into the drawer, finger axis (y) ~ world up."""
    z = -np.asarray(axis, float)
    z /= np.linalg.norm(z)
    y = np.array([0.0, 0.0, 1.0]) - z * z[2]
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


def servo_twist(p, R, p_t, R_t, v_max: float, k_p: float = 3.0, k_r: float = 3.0) -> np.ndarray:
    """Proportional pose servo, capped."""
    return clip_twist(np.concatenate([k_p * (p_t - p), k_r * rot_log(R_t @ R.T)]), v_max, 1.0)


@dataclass(frozen=True)
class OpenerState:
    target: float = 0.20          #: m, the opening to reach
    phase: str = "pregrasp"
    t_phase: float = 0.0          #: time the phase started
    reason: str = ""              #: set when phase == 'failed'
    ungrasped_since: float | None = None
    regrasps: int = 0             #: times the grasp was lost and re-attempted


@dataclass(frozen=True)
class ScriptedResult:
    success: bool
    reason: str
    drawer_q: float
    t: float
    steps: int
    phases: tuple[tuple[str, float], ...] = field(default_factory=tuple)  #: (phase, start time)


def _next(s: OpenerState, phase: str, t: float, reason: str = "") -> OpenerState:
    return replace(s, phase=phase, t_phase=t, reason=reason, ungrasped_since=None)


def _lateral(p, target, axis) -> float:
    """Distance of ``p`` from the line through ``target`` along ``axis``."""
    d = np.asarray(p) - target
    return float(np.linalg.norm(d - (d @ axis) * axis))


def opener_policy(s: OpenerState, obs: Observation, info: Info):
    """One tick of the scripted opener: returns (a_ee, a_hand, new state)."""
    t, p, R = obs.t, obs.ee_pos, obs.ee_rot
    axis = info.drawer_axis
    R_t = grasp_rotation(axis)
    grasp_p = info.handle_pos - GRASP_OFFSET * axis
    zero = np.zeros(6)
    if s.phase in BUDGET and t - s.t_phase > BUDGET[s.phase]:
        return zero, 0.0, _next(s, "failed", t, f"timeout in phase '{s.phase}' "
                                f"(q={info.drawer_q:.3f} m, grasped={info.grasped})")
    if s.phase == "pregrasp":
        tgt = grasp_p + PREGRASP_DIST * axis
        a = servo_twist(p, R, tgt, R_t, 0.25)
        if np.linalg.norm(tgt - p) < 0.005 and np.linalg.norm(rot_log(R_t @ R.T)) < 0.03:
            s = _next(s, "approach", t)
        return a, 3.0, s
    if s.phase == "approach":
        if _lateral(p, grasp_p, axis) > APPROACH_LATERAL:   # the handle moved (light disturbance)
            return zero, 3.0, _next(s, "pregrasp", t)
        a = servo_twist(p, R, grasp_p, R_t, 0.08)
        if np.linalg.norm(grasp_p - p) < 0.003:
            s = _next(s, "grasp", t)
        return a, 3.0, s
    if s.phase == "grasp":
        a = servo_twist(p, R, grasp_p, R_t, 0.05)
        if info.grasped and t - s.t_phase > 0.6:
            s = _next(s, "pull", t)
        return a, -3.0, s
    if s.phase == "pull":
        err = s.target - info.drawer_q
        if abs(err) <= AT_TARGET:
            return zero, -3.0, _next(s, "hold", t)
        # follow the true axis (out or in); pull the TCP back onto the line through the handle
        # (across the axis only: along it, the hand follows the pull, not the handle)
        speed = float(np.clip(PULL_GAIN * err, -PULL_SPEED, PULL_SPEED))
        back = servo_twist(p, R, grasp_p, R_t, 0.05)
        back[:3] -= (back[:3] @ axis) * axis
        a = speed * np.concatenate([axis, np.zeros(3)]) + back
        since = s.ungrasped_since
        if not info.grasped:
            since = t if since is None else since
            if t - since > 0.4:
                if s.regrasps >= MAX_REGRASPS:
                    return zero, 0.0, _next(s, "failed", t, f"lost the grasp while pulling at "
                                            f"q={info.drawer_q:.3f} m ({s.regrasps} re-grasps)")
                return zero, 3.0, replace(_next(s, "pregrasp", t), regrasps=s.regrasps + 1)
        else:
            since = None
        return a, -3.0, replace(s, ungrasped_since=since)
    if s.phase == "hold":
        if t - s.t_phase > 0.3:
            return zero, -3.0, _next(s, "done", t)
        return zero, -3.0, s
    return zero, 0.0, s


def run_scripted(env, seed: int = 0, scenario=None, *, video: str | None = None,
                 max_time: float = 25.0, frame_every: int = 1) -> ScriptedResult:
    """Reset ``env`` (on the scenario ``seed`` draws from ``scenario``) and run the opener until
    done, failed, or ``max_time`` (s)."""
    obs, info = env.reset(seed, scenario)
    s = OpenerState(target=env.scenario.target, t_phase=obs.t)
    phases = [(s.phase, obs.t)]
    writer = None
    if video:
        from .render import VideoWriter, side_by_side

        writer = VideoWriter(video, fps=1.0 / (env.dt * frame_every))
    steps = 0
    try:
        for steps in range(1, int(max_time / env.dt) + 1):
            a_ee, a_hand, s2 = opener_policy(s, obs, info)
            if s2.phase != s.phase:
                phases.append((s2.phase, obs.t))
            s = s2
            if s.phase in ("done", "failed"):
                break
            obs, info = env.step(a_ee, a_hand)
            if writer is not None and steps % frame_every == 0:
                frame = env.render_overview(640, 480)
                writer.append(side_by_side(frame, obs.image) if obs.image is not None else frame)
    finally:
        if writer is not None:
            writer.close()
    q = info.drawer_q
    if s.phase == "done":
        ok = abs(q - s.target) <= SUCCESS_TOL
        reason = "" if ok else f"finished but q={q:.3f} m is not within {SUCCESS_TOL} m of {s.target} m"
    elif s.phase == "failed":
        ok, reason = False, s.reason
    else:
        ok, reason = False, f"time limit {max_time} s reached in phase '{s.phase}' (q={q:.3f} m)"
    return ScriptedResult(ok, reason, q, obs.t, steps, tuple(phases))
