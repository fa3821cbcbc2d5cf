"""Planner baselines of paper §V-C: a state-space and a belief-space planner.

Both read only the :class:`~aicon_lite.drawer.observation.Observation` (and the same
prior as AICON) and execute their plan with the same speed caps as AICON (0.06 m/s,
0.15 rad/s, hand 2/s), tracking waypoints with a proportional law on the measured EE
pose (robot proprioception; a plan is still executed as planned: no re-planning, no
reaction to what the drawer does).

* ``state-space``: plans approach -> grasp -> pull *once*, from the prior estimate of
  the handle and the axis, and executes it.
* ``belief-space``: first refines the estimate, as the paper describes: **3 viewpoints**
  (the camera bearings of the handle from three EE positions, triangulated by least
  squares with the prior as a weak regulariser), then grasps and makes **2 kinematic
  explorations** (short pulls; the axis is the direction of the handle's motion, seen by
  the EE that holds it), then plans the remaining pull along the refined axis and
  executes it. Under a heavy disturbance (drawer taken out of the hand) it goes on
  with its plan: it does not re-plan (the paper: "struggled with large disturbances").

Deviation from the paper: their belief-space planner plans in a 67-D belief space in
the style of Garrett et al. (2020); ours is the scripted equivalent of the plan such a
planner finds (explore with 3 views + 2 pulls, then act), which is what the paper's
description fixes. Planning time is therefore not compared.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .aicon.params import DEFAULT as PAR
from .limits import CAPS, CONTROL_DT
from .kinematics import rot_exp, rot_log

BASELINES = ("state-space", "belief-space")
K_POS, K_ROT = 3.0, 2.0     #: 1/s, waypoint tracking gains
PRE = 0.10                  #: m, pre-grasp stand-off along the axis
EXPLORE = 0.03              #: m, length of each kinematic exploration pull


@dataclass
class PlanDecision:
    a_ee: np.ndarray
    a_hand: float
    path: int = -1
    group: int = -1
    norms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    values: dict = field(default_factory=dict)
    stop: str = ""
    extra: dict = field(default_factory=dict)


def _grasp_rotation(R0: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """EE rotation with the approach (z) along ``-axis``, fingers (y) horizontal across it."""
    z = -np.asarray(axis, float) / np.linalg.norm(axis)
    y = np.cross(z, [0.0, 0.0, 1.0])
    y = y / np.linalg.norm(y)
    if y @ R0[:, 1] < 0:
        y = -y
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=1)


class PlannerController:
    """Waypoint executor shared by both planners; subclasses build the plan."""

    name = "planner"

    def __init__(self, seed: int = 0, target: float = 0.20):
        self.seed, self.target = seed, float(target)

    def path_labels(self) -> list[str]:
        return []

    def reset(self, obs, prior) -> None:
        mean, cov, (phi, th), _, q0 = prior
        self.handle = np.asarray(mean, float)
        self.q0 = float(q0)
        self.axis = np.array([math.cos(th) * math.cos(phi), math.cos(th) * math.sin(phi), math.sin(th)])
        self.R0 = np.asarray(obs.ee_rot, float)
        self.plan: list = []
        self.k = 0
        self.seg_t = 0.0
        self.hand_cmd = obs.hand_command
        self.build_plan(obs)

    # -- plan pieces ---------------------------------------------------------
    def grasp_and_pull(self, pull: float) -> list:
        R = _grasp_rotation(self.R0, self.axis)
        grasp = self.handle - PAR.grasp_offset * self.axis
        return [("move", grasp + PRE * self.axis, R, 0.005), ("move", grasp, R, 0.003),
                ("hand", 0.0), ("wait", 0.3), ("pull", pull)]

    def build_plan(self, obs) -> None:
        raise NotImplementedError

    # -- execution -----------------------------------------------------------
    def step(self, obs) -> PlanDecision:
        dt = CONTROL_DT
        if self.k >= len(self.plan):
            return PlanDecision(np.zeros(6), 0.0, extra={"segment": "done"})
        seg = self.plan[self.k]
        kind = seg[0]
        a = np.zeros(6)
        a_hand = 0.0
        done = False
        if kind == "move":
            _, p, R, tol = seg
            e = p - obs.ee_pos
            w = rot_log(R @ np.asarray(obs.ee_rot).T)
            a[:3] = K_POS * e
            a[3:] = K_ROT * w
            done = np.linalg.norm(e) < tol and (np.linalg.norm(w) < 0.03 or self.seg_t > 3.0)
            if self.seg_t > 15.0:
                done = True  # unreachable: go on with the plan
        elif kind == "hand":
            a_hand = float(np.clip((seg[1] - obs.hand_command) / dt, -CAPS.hand, CAPS.hand))
            done = abs(obs.hand_command - seg[1]) < 1e-3
        elif kind == "wait":
            done = self.seg_t >= seg[1]
        elif kind == "pull":  # along the planned axis by the planned distance from where it starts
            if self.seg_t == 0.0:
                self.pull_goal = np.asarray(obs.ee_pos, float) + seg[1] * self.axis
            e = self.pull_goal - obs.ee_pos
            a[:3] = K_POS * e
            a[3:] = K_ROT * rot_log(_grasp_rotation(self.R0, self.axis) @ np.asarray(obs.ee_rot).T)
            done = np.linalg.norm(e) < 0.003 or self.seg_t > 10.0
        elif kind == "look":  # a viewpoint: collect bearings for a while
            self.observe(obs)
            done = self.seg_t >= seg[1]
        elif kind == "call":
            seg[1](obs)
            done = True
        n = np.linalg.norm(a[:3])
        if n > CAPS.v:
            a[:3] *= CAPS.v / n
        n = np.linalg.norm(a[3:])
        if n > CAPS.w:
            a[3:] *= CAPS.w / n
        self.seg_t += dt
        if done:
            self.k += 1
            self.seg_t = 0.0
        return PlanDecision(a, a_hand, extra={"segment": self.k})

    def observe(self, obs) -> None:
        pass


class StateSpacePlanner(PlannerController):
    name = "state-space"

    def build_plan(self, obs) -> None:
        self.plan = self.grasp_and_pull(self.target - self.q0)


class BeliefSpacePlanner(PlannerController):
    """3 viewpoints (triangulation), 2 kinematic explorations, then plan and execute."""

    name = "belief-space"

    def build_plan(self, obs) -> None:
        self.rays: list = []
        self.prior_handle = self.handle.copy()
        p0 = np.asarray(obs.ee_pos, float)
        R0 = self.R0
        views = [p0 + np.array([0.0, 0.10, 0.05]), p0 + np.array([0.0, -0.10, 0.05]),
                 p0 + np.array([0.05, 0.0, -0.06])]
        plan: list = []
        for v in views:
            plan += [("move", v, self._look_at(v, R0), 0.01), ("look", 0.4)]
        plan += [("call", self._triangulate), ("call", self._replan_grasp)]
        self.plan = plan

    def _look_at(self, p, R0):
        """Rotation that keeps the start orientation but turns the camera towards the prior handle."""
        d = self.handle - p
        d = d / np.linalg.norm(d)
        z0 = R0[:, 2]
        w = np.cross(z0, d)
        s = np.linalg.norm(w)
        ang = math.atan2(s, float(z0 @ d))
        return rot_exp(w / max(s, 1e-9) * ang * 0.8) @ R0

    def observe(self, obs) -> None:
        det = obs.detection
        if det is None or not det.detected or det.truncated:
            return
        pc, Rc = obs.camera_pose()
        r = np.asarray(Rc, float) @ np.asarray(det.ray, float)
        self.rays.append((np.asarray(pc, float), r / np.linalg.norm(r)))

    def _triangulate(self, obs) -> None:
        """Least-squares intersection of all rays, regularised by the prior (weight 1e-2)."""
        A = 1e-2 * np.eye(3)
        b = 1e-2 * self.prior_handle
        for c, r in self.rays:
            M = np.eye(3) - np.outer(r, r)
            A += M
            b += M @ c
        if len(self.rays) >= 2:
            self.handle = np.linalg.solve(A, b)

    def _replan_grasp(self, obs) -> None:
        R = _grasp_rotation(self.R0, self.axis)
        grasp = self.handle - PAR.grasp_offset * self.axis
        self.plan += [("move", grasp + PRE * self.axis, R, 0.005), ("move", grasp, R, 0.003),
                      ("hand", 0.0), ("wait", 0.3),
                      ("call", self._mark), ("pull", EXPLORE), ("call", self._explore),
                      ("pull", EXPLORE), ("call", self._explore), ("call", self._final_pull)]

    def _mark(self, obs) -> None:
        self.p_start = np.asarray(obs.ee_pos, float).copy()
        self.p_mark = self.p_start.copy()

    def _explore(self, obs) -> None:
        """The held handle moved with the EE: the axis is the direction of the motion so far."""
        d = np.asarray(obs.ee_pos, float) - self.p_start
        if np.linalg.norm(d) > 0.01:
            self.axis = d / np.linalg.norm(d)
        self.p_mark = np.asarray(obs.ee_pos, float).copy()

    def _final_pull(self, obs) -> None:
        done = float((np.asarray(obs.ee_pos, float) - self.p_start) @ self.axis)
        self.plan.append(("pull", self.target - self.q0 - done))


def make_baseline(name: str, seed: int = 0, target: float = 0.20):
    if name == "state-space":
        return StateSpacePlanner(seed, target)
    if name == "belief-space":
        return BeliefSpacePlanner(seed, target)
    raise ValueError(f"unknown baseline {name!r}; choose from {BASELINES}")
