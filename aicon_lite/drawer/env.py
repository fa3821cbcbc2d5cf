"""The drawer world as a thin stateful wrapper around MuJoCo (paper §V-A).

``DrawerEnv.step(a_ee, a_hand)`` runs one control tick (default 25 Hz, 20
physics substeps of 2 ms):

1. ``a_ee`` -- a 6-D twist of the tool centre point in world axes (linear
   m/s, angular rad/s), capped at 0.5 m/s and 1.5 rad/s -- advances a reference
   pose; one damped-least-squares IK step (``kinematics.py``, lambda 0.01, more
   near a singularity) moves the joint targets towards it, clamped inside the
   joint limits.
   Joint position servos with velocity feed-forward track the targets,
   interpolated over the substeps, like the robot's own joint controller.
2. ``a_hand`` -- the rate (1/s) of the gripper opening command, integrated and
   clamped to [0, 1] (0 closed, 1 open = 8 cm), matching the paper's
   velocity-like hand action ``a_hand``.
3. Disturbances are applied, the physics runs, the wrist FT sensor is averaged
   over all substeps (no aliasing), the in-hand camera is rendered and the
   handle detector runs on that image.

It returns ``(Observation, Info)``: what the robot senses, and ground truth.

``reset(seed, scenario)`` draws the episode's concrete scenario from ``scenario``
(:func:`~aicon_lite.drawer.draw.draw`; ``env.scenario`` is that draw) and moves the
drawer to its handle height without compiling another model.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from . import disturbance as dist
from .draw import draw
from .kinematics import clip_twist, dls_velocity, limit_step, mat_to_quat, pose_error, rot_exp
from .observation import Contact, Info, Observation, frozen_array
from .perception import MJ_TO_CV, NOT_DETECTED, CameraModel, detect_handle
from .render import CameraRenderer, OverviewRenderer
from .scenario import Scenario
from .scene import ARM_KP, ARM_KV, MAX_OPENING, TIMESTEP, build_model, cabinet_quat, set_handle_height

V_MAX, W_MAX = 0.5, 1.5          # twist caps (m/s, rad/s)
IK_DAMPING = 0.01
IK_SIGMA_EPS, IK_DAMPING_MAX = 0.04, 0.08  # singularity-robust damping (kinematics.dls_velocity)
NULL_GAIN = 0.5                  # 1/s, pull towards the start posture in the null space
JOINT_MARGIN = 0.03              # rad kept from every joint limit
QDOT_MAX = 2.0                   # rad/s
TRACK_WINDUP = 0.15              # rad, max |target - actual| per joint
REF_RESET = (0.02, 0.1)          # m, rad: reference pose re-anchored when unreachable
HAND_RATE_MAX = 3.0              # 1/s


class DrawerEnv:
    """Panda + in-hand camera + wrist FT in front of a cabinet.  See module docstring.

    >>> env = DrawerEnv(Scenario())
    >>> obs, info = env.reset(seed=0)
    >>> obs, info = env.step(np.zeros(6), 0.0)
    """

    def __init__(self, scenario: Scenario | None = None, *, render: bool = True,
                 control_hz: float = 25.0, seed: int = 0):
        if not 20.0 <= control_hz <= 30.0:
            raise ValueError(f"control_hz: must be in [20, 30] Hz (got {control_hz})")
        self.n_substeps = int(round(1.0 / (control_hz * TIMESTEP)))
        self.dt = self.n_substeps * TIMESTEP
        self.render_images = render
        self._key = None
        self._renderer = None
        self._overview = None
        self._overview_key = None
        self._last_image = None
        self._probe = None
        self.last_ft_samples = None
        self.reset(seed, scenario or Scenario())

    # ------------------------------------------------------------------ build
    def _build(self, sc: Scenario) -> None:
        key = (sc.drawer_travel, sc.camera_fovy_deg, sc.camera_width, sc.camera_height)
        if key == self._key:
            return
        self.close()
        self.model, self.ids = build_model(sc)
        self.data = mujoco.MjData(self.model)
        self._ref = mujoco.MjData(self.model)
        m, ids = self.model, self.ids
        jnt = [m.dof_jntid[i] for i in ids.arm_dof]
        self.q_lo, self.q_hi = m.jnt_range[jnt, 0].copy(), m.jnt_range[jnt, 1].copy()
        self._geom_names = tuple(m.geom(i).name for i in range(m.ngeom))
        self._kv_over_kp = np.asarray(ARM_KV) / np.asarray(ARM_KP)
        # the handle's collision flags, switched off while a heavy disturbance takes the
        # drawer out of the hand (an open hand whose fingers reach past the bar would
        # otherwise keep hooking it, and a planner that keeps pulling would never notice)
        self._handle_contact = (int(m.geom_contype[ids.handle_geom]), int(m.geom_conaffinity[ids.handle_geom]))
        mujoco.mj_forward(m, self.data)
        self.camera = self._camera_model(sc)
        if self.render_images:
            self._renderer = CameraRenderer(m, ids.hand_cam, sc.camera_width, sc.camera_height)
        self._key = key

    def _camera_model(self, sc: Scenario) -> CameraModel:
        d, ids = self.data, self.ids
        Rt = d.site_xmat[ids.tcp_site].reshape(3, 3)
        pt = d.site_xpos[ids.tcp_site]
        Rc = d.cam_xmat[ids.hand_cam].reshape(3, 3) @ MJ_TO_CV
        pc = d.cam_xpos[ids.hand_cam]
        rel = Rt.T @ Rc
        self._ft_in_ee = frozen_array(Rt.T @ (d.site_xpos[ids.ft_site] - pt))
        return CameraModel(sc.camera_width, sc.camera_height, sc.camera_fovy_deg,
                           tuple(float(x) for x in Rt.T @ (pc - pt)),
                           tuple(tuple(float(x) for x in row) for row in rel))

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int = 0, scenario: Scenario | None = None) -> tuple[Observation, Info]:
        """Start an episode on the scenario that ``seed`` draws from ``scenario`` (default: the
        last one given); ``self.scenario`` is that concrete draw, ``self.drawn_from`` its source."""
        src = scenario if scenario is not None else self.drawn_from
        sc = draw(src, seed)
        self.drawn_from, self.scenario = src, sc
        self._build(sc)
        self.seed = int(seed)
        self._axis = np.asarray(sc.drawer_axis, float) / np.linalg.norm(sc.drawer_axis)
        self._rng = np.random.default_rng([self.seed, 0x5E45])
        m, d, ids = self.model, self.data, self.ids
        set_handle_height(m, sc.handle_height)
        m.jnt_axis[ids.drawer_jnt] = self._axis
        m.dof_damping[ids.drawer_dof] = sc.drawer_damping
        m.dof_frictionloss[ids.drawer_dof] = sc.drawer_friction
        mujoco.mj_resetData(m, d)
        self._set_handle_contact(True)
        q0 = np.asarray(sc.robot_q0, float)
        d.qpos[list(ids.arm_qpos)] = q0
        d.qpos[list(ids.finger_qpos)] = MAX_OPENING / 2
        d.ctrl[list(ids.arm_act)] = q0
        d.ctrl[ids.grip_act] = 1.0
        d.qpos[ids.drawer_qpos] = sc.drawer_q0
        self.t = 0.0
        self._heavy = dist.heavy_init(sc.disturbances)
        self._set_cabinet(0.0)
        self._q_des = q0.copy()
        self._q_rest = q0.copy()
        self._hand_cmd = 1.0
        mujoco.mj_forward(m, d)
        self._p_ref, self._R_ref = self._fk(q0)
        ft = self._ft_sample()
        return self._observe(ft), self._info()

    def _set_cabinet(self, t: float) -> None:
        sc = self.scenario
        x, y, yaw = dist.cabinet_pose_at(t, sc.cabinet_pos, math.radians(sc.cabinet_yaw_deg), sc.disturbances)
        self.data.mocap_pos[self.ids.cabinet_mocap] = (x, y, 0.0)
        self.data.mocap_quat[self.ids.cabinet_mocap] = cabinet_quat(yaw)
        self._cab_yaw = yaw

    # ------------------------------------------------------------------ kinematics
    def _fk(self, q, jac: bool = False):
        r, ids = self._ref, self.ids
        r.qpos[list(ids.arm_qpos)] = q
        mujoco.mj_kinematics(self.model, r)
        p = r.site_xpos[ids.tcp_site].copy()
        R = r.site_xmat[ids.tcp_site].reshape(3, 3).copy()
        if not jac:
            return p, R
        mujoco.mj_comPos(self.model, r)
        jp, jr = np.zeros((3, self.model.nv)), np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, r, jp, jr, ids.tcp_site)
        return p, R, np.vstack([jp, jr])[:, list(ids.arm_dof)]

    # ------------------------------------------------------------------ step
    def step(self, a_ee, a_hand: float = 0.0) -> tuple[Observation, Info]:
        """One control tick.  ``a_ee``: (6,) twist (m/s, rad/s, world); ``a_hand``: 1/s."""
        a_ee = np.asarray(a_ee, float).reshape(6)
        a_hand = float(a_hand)
        if not (np.all(np.isfinite(a_ee)) and math.isfinite(a_hand)):
            raise ValueError(f"step: non-finite action a_ee={a_ee}, a_hand={a_hand}")
        m, d, ids, dt = self.model, self.data, self.ids, self.dt
        v = clip_twist(a_ee, V_MAX, W_MAX)
        # reference pose and one DLS step of the joint targets towards it
        self._p_ref = self._p_ref + v[:3] * dt
        self._R_ref = rot_exp(v[3:] * dt) @ self._R_ref
        p, R, J = self._fk(self._q_des, jac=True)
        qdot = dls_velocity(J, pose_error(self._p_ref, self._R_ref, p, R) / dt, IK_DAMPING,
                            self._q_des, self._q_rest, NULL_GAIN, IK_SIGMA_EPS, IK_DAMPING_MAX)
        q_old = self._q_des
        q_act = d.qpos[list(ids.arm_qpos)]
        q_new = limit_step(q_old, qdot, dt, self.q_lo, self.q_hi, JOINT_MARGIN, QDOT_MAX,
                           q_actual=q_act)
        q_new = np.clip(q_new, q_act - TRACK_WINDUP, q_act + TRACK_WINDUP)
        q_new = np.clip(q_new, self.q_lo + JOINT_MARGIN, self.q_hi - JOINT_MARGIN)
        p_new, R_new = self._fk(q_new)
        e = pose_error(self._p_ref, self._R_ref, p_new, R_new)
        if np.linalg.norm(e[:3]) > REF_RESET[0] or np.linalg.norm(e[3:]) > REF_RESET[1]:
            self._p_ref, self._R_ref = p_new, R_new           # unreachable: re-anchor, no windup
        self._q_des = q_new
        self._hand_cmd = float(np.clip(self._hand_cmd + np.clip(a_hand, -HAND_RATE_MAX,
                                                                HAND_RATE_MAX) * dt, 0.0, 1.0))
        # physics substeps
        ff = self._kv_over_kp * (q_new - q_old) / dt
        ft_samples = np.zeros((self.n_substeps, 6))
        sc = self.scenario
        for k in range(self.n_substeps):
            ts = self.t + k * TIMESTEP
            self._set_cabinet(ts)
            q = float(d.qpos[ids.drawer_qpos])
            open_hand, f = dist.heavy_effect(self._heavy, ts, q, float(d.qvel[ids.drawer_dof]),
                                             sc.disturbances)
            if open_hand:
                self._hand_cmd = 1.0
            self._set_handle_contact(not open_hand)
            d.qfrc_applied[ids.drawer_dof] = f
            d.ctrl[list(ids.arm_act)] = q_old + (k + 1) / self.n_substeps * (q_new - q_old) + ff
            d.ctrl[ids.grip_act] = self._hand_cmd
            mujoco.mj_step(m, d)
            ft_samples[k] = self._ft_sample()
        self.t = round(self.t + dt, 9)
        mujoco.mj_forward(m, d)     # sensors/contacts consistent with the final state
        info = self._info()
        self._heavy = dist.heavy_update(self._heavy, self.t, info.grasped, info.drawer_q,
                                        sc.disturbances)
        self.last_ft_samples = ft_samples      # for tests of the averaging; not an observation
        return self._observe(ft_samples.mean(axis=0)), info

    def _set_handle_contact(self, on: bool) -> None:
        m, g = self.model, self.ids.handle_geom
        ct, ca = self._handle_contact if on else (0, 0)
        m.geom_contype[g], m.geom_conaffinity[g] = ct, ca

    def _ft_sample(self) -> np.ndarray:
        """Wrench of the hand on the flange, sensor frame (MuJoCo reports the reverse)."""
        s, ids = self.data.sensordata, self.ids
        return -np.concatenate([s[ids.ft_force_adr:ids.ft_force_adr + 3],
                                s[ids.ft_torque_adr:ids.ft_torque_adr + 3]])

    # ------------------------------------------------------------------ sensing
    def _observe(self, ft: np.ndarray) -> Observation:
        d, ids, sc, rng = self.data, self.ids, self.scenario, self._rng
        nz = sc.noise
        R = d.site_xmat[ids.tcp_site].reshape(3, 3)
        q = d.qpos[list(ids.arm_qpos)].copy()
        if nz.joint_pos_std > 0:
            q = q + rng.normal(0.0, nz.joint_pos_std, 7)
        ft = np.array(ft, float)
        if nz.ft_force_std > 0 or nz.ft_torque_std > 0:
            ft += np.concatenate([rng.normal(0, nz.ft_force_std, 3), rng.normal(0, nz.ft_torque_std, 3)])
        image, det = None, None
        if self._renderer is not None:
            img = self._renderer.render(d)
            if nz.image_std > 0:
                img = np.clip(img + rng.normal(0, nz.image_std, img.shape), 0, 255).astype(np.uint8)
            image = frozen_array(img, np.uint8)
            self._last_image = image
            det = detect_handle(image, self.camera, pixel_noise_std=nz.pixel_std, rng=rng, mode=sc.perception)
        opening = float(d.qpos[ids.finger_qpos[0]] + d.qpos[ids.finger_qpos[1]])
        return Observation(
            t=self.t, ee_pos=frozen_array(d.site_xpos[ids.tcp_site]),
            ee_quat=frozen_array(mat_to_quat(R)), ee_rot=frozen_array(R), joint_pos=frozen_array(q),
            gripper_opening=opening, hand_state=float(np.clip(opening / MAX_OPENING, 0, 1)),
            hand_command=self._hand_cmd, ft=frozen_array(ft), image=image,
            detection=det if det is not None else (NOT_DETECTED if image is not None else None),
            camera=self.camera, ft_pos_in_ee=self._ft_in_ee)

    def _info(self) -> Info:
        m, d, ids = self.model, self.data, self.ids
        hp = d.site_xpos[ids.handle_site].copy()
        hR = d.site_xmat[ids.handle_site].reshape(3, 3).copy()
        axis = hR @ m.jnt_axis[ids.drawer_jnt]
        q = float(d.qpos[ids.drawer_qpos])
        contacts, touch = [], [False, False]
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            mujoco.mj_contactForce(m, d, i, f6)
            contacts.append(Contact(self._geom_names[g1], self._geom_names[g2], float(f6[0])))
            for k, fg in enumerate(ids.finger_geoms):
                if {g1, g2} == {fg, ids.handle_geom}:
                    touch[k] = True
        pix, visible = self._handle_projection(hp)
        return Info(
            t=self.t, drawer_q=q, drawer_qvel=float(d.qvel[ids.drawer_dof]),
            handle_pos=frozen_array(hp), handle_rot=frozen_array(hR),
            handle_closed_pos=frozen_array(hp - q * axis), drawer_axis=frozen_array(axis),
            cabinet_pos=frozen_array(d.mocap_pos[ids.cabinet_mocap]), cabinet_yaw=self._cab_yaw,
            grasped=all(touch), finger_contacts=(touch[0], touch[1]), handle_visible=visible,
            handle_pixel=None if pix is None else frozen_array(pix), contacts=tuple(contacts),
            disturbance=dist.active_kind(self._heavy, self.t, self.scenario.disturbances),
            joint_pos=frozen_array(d.qpos[list(ids.arm_qpos)]))

    def _handle_projection(self, hp, cam: int | None = None):
        """True pixel of the handle centre and whether it is in view and unoccluded."""
        d, ids = self.data, self.ids
        cam = ids.hand_cam if cam is None else cam
        pc = d.cam_xpos[cam].copy()
        Rc = d.cam_xmat[cam].reshape(3, 3) @ MJ_TO_CV
        uv = self.camera.project(Rc.T @ (hp - pc))
        if not self.camera.in_image(uv):
            return uv, False
        geomid = np.array([-1], dtype=np.int32)
        groups = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)      # world geoms only
        mujoco.mj_ray(self.model, d, pc, hp - pc, groups, 1, -1, geomid)
        return uv, int(geomid[0]) == ids.handle_geom

    # ------------------------------------------------------------------ people
    def render_overview(self, width: int = 640, height: int = 480, *,
                        quality: bool = False) -> np.ndarray:
        """Frame from the fixed overview camera (robot visible; ``quality``: shadows, MSAA)."""
        key = (width, height, quality)
        if self._overview is None or self._overview_key != key:
            if self._overview is not None:
                self._overview.close()
            self._overview = OverviewRenderer(self.model, width, height, quality=quality)
            self._overview_key = key
        return self._overview.render(self.data)

    def render_probe(self, cam_pos, cam_rot) -> tuple[np.ndarray, np.ndarray | None, bool]:
        """Render the sensor view from an arbitrary camera pose (tests, figures).

        ``cam_rot`` has the OpenCV camera axes as columns (world frame).  Returns
        (image, true handle pixel or None, handle truly visible).
        """
        if self._probe is None:
            sc = self.scenario
            self._probe = CameraRenderer(self.model, self.ids.probe_cam, sc.camera_width,
                                         sc.camera_height)
        R_mj = np.asarray(cam_rot, float) @ MJ_TO_CV
        self.data.mocap_pos[self.ids.probe_mocap] = cam_pos
        self.data.mocap_quat[self.ids.probe_mocap] = mat_to_quat(R_mj)
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        img = self._probe.render(self.data)
        pix, vis = self._handle_projection(self.data.site_xpos[self.ids.handle_site].copy(),
                                           self.ids.probe_cam)
        return img, pix, vis

    @property
    def last_image(self) -> np.ndarray | None:
        """The in-hand image of the latest observation (None if rendering is off)."""
        return self._last_image

    def close(self) -> None:
        for r in (self._renderer, self._overview, self._probe):
            if r is not None:
                r.close()
        self._renderer = self._overview = self._probe = None
        self._key = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
