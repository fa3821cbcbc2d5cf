"""The MuJoCo scene: Panda + parallel gripper, wrist FT sensor, in-hand camera, cabinet.

Paper §V-A uses a Panda with an RBO Hand 3, a wrist force-torque sensor and an
in-hand RGB camera.  Here the soft hand is replaced by the Panda's own parallel
gripper.  The robot itself is written in ``panda.py`` from published parameters
(Franka's kinematics and joint limits, the inertias and friction identified by Gaz
et al. 2019) with primitive shapes, so the package needs no asset files.

What this module adds to the robot (all documented, all in code):

* position servos on the 7 arm joints (gravity compensation comes from the
  robot's ``gravcomp``), torque limits as on the real robot (87/12 N m),
  armature 0.1 (reflected rotor inertia) so that stiff servos are stable at
  dt = 2 ms, and joint 6's negative identified viscous friction raised to a
  small positive damping;
* a stiff gripper servo (4 kN/m, 140 N) so that a grasp holds against the
  drawer's damping and friction;
* a force + torque sensor on ``ft_site`` at the flange, between arm and hand,
  so the reading includes the hand's weight like a real wrist sensor;
* an in-hand camera ``hand_cam`` rigidly mounted on the hand, looking along
  the approach direction, and a free ``probe_cam`` (mocap) with the same
  optics, used by tests to view the scene from arbitrary poses;
* a cabinet on a mocap body (so that light disturbances can move it) whose
  drawer slides on a damped, frictional slide joint, with a saturated orange
  handle bar -- the only orange thing in the scene;
* geom groups: 0 world, 2 robot shapes (arm and hand primitives, which also
  collide with the world), 5 the finger pads' contact boxes.  The sensor camera
  hides group 2 (the robot), which keeps rendering cheap and means the robot
  never occludes the handle in its own camera.

Collision filtering: robot geoms (contype 2, conaffinity 1) touch only world
geoms (contype 1, conaffinity 2); robot-robot and cabinet-drawer pairs never
collide (the slide joint's range stands in for the carcass).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from . import panda
from .scenario import DRAWER_MASS, HANDLE_STANDOFF, Scenario

TIMESTEP = 0.002
ARM_JOINTS = tuple(f"arm/panda_joint{i}" for i in range(1, 8))
ARM_KP = (2000.0, 2000.0, 1600.0, 1600.0, 800.0, 800.0, 600.0)
ARM_KV = (120.0, 120.0, 90.0, 90.0, 40.0, 40.0, 30.0)
ARM_TORQUE = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
GRIP_KP = 4000.0           # N/m on the finger-opening tendon
GRIP_FORCE = 140.0         # N, tendon force limit (~70 N per finger, as on the Franka hand)
GRIP_KV = 60.0             # N s/m, damping of the gripper servo
MAX_OPENING = 0.08         # m, finger distance when fully open
#: hand_cam pose in the hand body frame: 6 cm to the side of the fingers,
#: 3 cm forward, looking along the approach axis (hand +z), image-up = hand +y.
HAND_CAM_POS = (-0.06, 0.0, 0.03)
HAND_CAM_XYAXES = (-1, 0, 0, 0, 1, 0)
GROUP_WORLD, GROUP_ROBOT, GROUP_COLLISION = 0, 2, 5
HANDLE_RGBA = (1.0, 0.42, 0.0, 1.0)
HANDLE_RADIUS = 0.011
HANDLE_HALF_LENGTH = 0.07

# cabinet dimensions (m), cabinet frame (+x out of the front)
CAB_HALF_WIDTH = 0.28
CAB_DEPTH = 0.50
DRAWER_HALF_HEIGHT = 0.09
DRAWER_DEPTH = 0.42


#: Height (m) below the drawer's centre down to which the carcass panels reach: they pass
#: through the floor for every handle height, so the handle height is a body position.
CARCASS_DEPTH = 1.2
#: Handle height (m) the model is compiled with; :func:`set_handle_height` moves the drawer.
NOMINAL_HANDLE_HEIGHT = 0.7


def _world_xml(handle_height: float, travel: float, fovy: float, w: int, h: int) -> str:
    """Floor, lights, overview camera, probe camera and the cabinet (cabinet frame).

    The carcass and the drawer hang from one body, ``cabinet_front``, at the handle's
    height; its panels run from the top down through the floor (which hides what is
    below it and does not collide with the cabinet), so that another handle height is
    only another position of that body (:func:`set_handle_height`), not another model.
    """
    hw, d, dh, dd = CAB_HALF_WIDTH, CAB_DEPTH, DRAWER_HALF_HEIGHT, DRAWER_DEPTH
    top = dh + 0.06                        # carcass top above the drawer centre
    low = -CARCASS_DEPTH                   # panels' lower end, below the floor
    t = 0.01                               # panel half thickness
    cab = 'class="cab"'
    return f"""
<mujoco model="drawer_world">
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="elliptic" impratio="5"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="4096" offsamples="4"/>
    <map znear="0.004" zfar="20"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0 0 0"/>
  </visual>
  <statistic center="0.4 0 0.5" extent="1.5"/>
  <default>
    <default class="cab">
      <geom type="box" contype="1" conaffinity="2" group="{GROUP_WORLD}" rgba="0.72 0.74 0.80 1"
            friction="0.8 0.01 0.001"/>
    </default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.42 0.43 0.45" rgb2="0.36 0.37 0.39"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="6 6" reflectance="0"/>
    <material name="handle" rgba="{' '.join(map(str, HANDLE_RGBA))}" emission="0.25"
              specular="0" shininess="0"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 3" dir="0.2 0.3 -1" diffuse="0.6 0.6 0.6"
           castshadow="true"/>
    <geom name="floor" type="plane" size="3 3 0.05" material="floor" contype="1" conaffinity="2"/>
    <camera name="overview" pos="0.15 -1.45 1.25" xyaxes="0.955 -0.296 0 0.124 0.400 0.908" fovy="55"/>
    <body name="probe" mocap="true" pos="0 0 2">
      <camera name="probe_cam" fovy="{fovy}" resolution="{w} {h}" xyaxes="1 0 0 0 1 0"/>
    </body>
    <body name="cabinet" mocap="true" pos="0.8 0 0">
      <body name="cabinet_front" pos="0 0 {handle_height}">
      <geom {cab} name="cab_left" pos="{-d / 2} {hw - t} {(top + low) / 2}" size="{d / 2} {t} {(top - low) / 2}"/>
      <geom {cab} name="cab_right" pos="{-d / 2} {-hw + t} {(top + low) / 2}" size="{d / 2} {t} {(top - low) / 2}"/>
      <geom {cab} name="cab_back" pos="{-d + t} 0 {(top + low) / 2}" size="{t} {hw} {(top - low) / 2}"/>
      <geom {cab} name="cab_top" pos="{-d / 2} 0 {top - t}" size="{d / 2} {hw} {t}"/>
      <geom {cab} name="cab_lower_front" pos="{-t} 0 {(low - dh - 0.005) / 2}"
            size="{t} {hw} {(-dh - 0.005 - low) / 2}"/>
      <geom {cab} name="cab_upper_front" pos="{-t} 0 {(top + dh + 0.005) / 2}"
            size="{t} {hw} {(top - dh - 0.005) / 2}"/>
      <body name="drawer" pos="0 0 0">
        <inertial pos="{-dd / 2} 0 0" mass="{DRAWER_MASS}" diaginertia="0.03 0.04 0.05"/>
        <joint name="drawer_slide" type="slide" axis="1 0 0" range="0 {travel}" limited="true"
               damping="10" frictionloss="1" armature="0.05"/>
        <geom {cab} name="drawer_front" pos="{-t} 0 0" size="{t} {hw - 2 * t - 0.004} {dh}"
              rgba="0.55 0.62 0.78 1"/>
        <geom {cab} name="drawer_bottom" pos="{-dd / 2} 0 {-dh + t}" size="{dd / 2} {hw - 0.03} {t}"/>
        <geom {cab} name="drawer_back" pos="{-dd + t} 0 {-dh / 3}" size="{t} {hw - 0.03} {2 * dh / 3}"/>
        <geom {cab} name="handle_post_l" type="cylinder" size="0.006 {HANDLE_STANDOFF / 2}"
              pos="{HANDLE_STANDOFF / 2} {HANDLE_HALF_LENGTH - 0.012} 0" zaxis="1 0 0"
              rgba="0.3 0.3 0.32 1"/>
        <geom {cab} name="handle_post_r" type="cylinder" size="0.006 {HANDLE_STANDOFF / 2}"
              pos="{HANDLE_STANDOFF / 2} {-HANDLE_HALF_LENGTH + 0.012} 0" zaxis="1 0 0"
              rgba="0.3 0.3 0.32 1"/>
        <geom {cab} name="handle" type="capsule" size="{HANDLE_RADIUS} {HANDLE_HALF_LENGTH}"
              pos="{HANDLE_STANDOFF} 0 0" zaxis="0 1 0" material="handle" rgba="{' '.join(map(str, HANDLE_RGBA))}"
              condim="4" friction="1.5 0.02 0.002"/>
        <site name="handle_site" pos="{HANDLE_STANDOFF} 0 0" size="0.005" group="5"/>
      </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def set_handle_height(model: mujoco.MjModel, handle_height: float) -> None:
    """Move the drawer and carcass so that the handle's centre is ``handle_height`` (m) above the floor."""
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "cabinet_front")
    model.body_pos[body, 2] = handle_height


@dataclass(frozen=True)
class SceneIds:
    """Integer ids into the compiled model, looked up once."""

    arm_qpos: tuple[int, ...]
    arm_dof: tuple[int, ...]
    arm_act: tuple[int, ...]
    finger_qpos: tuple[int, int]
    grip_act: int
    drawer_qpos: int
    drawer_dof: int
    drawer_jnt: int
    tcp_site: int
    ft_site: int
    handle_site: int
    handle_geom: int
    finger_geoms: tuple[int, int]
    hand_cam: int
    probe_cam: int
    overview_cam: int
    cabinet_mocap: int
    probe_mocap: int
    ft_force_adr: int
    ft_torque_adr: int
    robot_geoms: tuple[int, ...]


def build_spec(handle_height: float = 0.7, travel: float = 0.35, fovy: float = 55.0,
               width: int = 128, height: int = 96) -> mujoco.MjSpec:
    """Assemble the scene as an ``MjSpec`` (not compiled)."""
    world = mujoco.MjSpec.from_string(_world_xml(handle_height, travel, fovy, width, height))
    arm = mujoco.MjSpec.from_string(panda.arm_xml())
    hand = mujoco.MjSpec.from_string(panda.hand_xml(GRIP_KP * MAX_OPENING / 2, (-GRIP_KP, -GRIP_KV), GRIP_FORCE))
    for j in arm.joints:
        j.armature = 0.1
        j.solref_limit = [0.005, 1.0]          # stiff joint stops (default 0.02 s is spongy)
        j.damping = np.maximum(j.damping, 0.01)  # joint 6's identified viscous friction is negative
    frame = world.worldbody.add_frame()
    frame.attach_body(arm.body("panda_link0"), "arm/", "")
    hand_body = world.site("arm/wrist_site").attach_body(hand.body("panda_hand"), "hand/", "")
    hand_body.add_site(name="ft_site", pos=[0, 0, 0], size=[0.01, 0, 0], group=GROUP_COLLISION)
    hand_body.add_camera(name="hand_cam", pos=list(HAND_CAM_POS), fovy=fovy,
                         resolution=[width, height],
                         quat=xyaxes_quat(HAND_CAM_XYAXES))
    # contacts and groups for robot geoms: finger pads grip (high friction, torsional), the
    # other shapes collide with the world with default friction, "_visual" ones only show
    for g in world.geoms:
        if g.parent.name.startswith(("arm/", "hand/")):
            if g.name.endswith("_collision"):
                g.contype, g.conaffinity, g.group = 2, 1, GROUP_COLLISION
                g.friction = [1.5, 0.02, 0.002]
                g.condim = 4
            elif g.name.endswith("_visual"):
                g.contype, g.conaffinity, g.group = 0, 0, GROUP_ROBOT
            else:
                g.contype, g.conaffinity, g.group = 2, 1, GROUP_ROBOT
    for name, kp, kv, tau in zip(ARM_JOINTS, ARM_KP, ARM_KV, ARM_TORQUE):
        world.add_actuator(name=f"act_{name[4:]}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                           gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[kp] + [0] * 9,
                           biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0, -kp, -kv] + [0] * 7,
                           forcelimited=True, forcerange=[-tau, tau])
    world.add_sensor(name="ft_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                     objtype=mujoco.mjtObj.mjOBJ_SITE, objname="ft_site")
    world.add_sensor(name="ft_torque", type=mujoco.mjtSensor.mjSENS_TORQUE,
                     objtype=mujoco.mjtObj.mjOBJ_SITE, objname="ft_site")
    return world


def xyaxes_quat(xyaxes) -> list[float]:
    """Quaternion (w, x, y, z) of the frame whose x and y axes are given (MJCF ``xyaxes``)."""
    x = np.asarray(xyaxes[:3], float)
    x /= np.linalg.norm(x)
    y = np.asarray(xyaxes[3:], float)
    y -= x * (x @ y)
    y /= np.linalg.norm(y)
    mat = np.column_stack([x, y, np.cross(x, y)])
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, mat.ravel())
    return q.tolist()


@functools.lru_cache(maxsize=8)
def _compiled(handle_height: float, travel: float, fovy: float, width: int, height: int):
    spec = build_spec(handle_height, travel, fovy, width, height)
    model = spec.compile()
    return model, _lookup_ids(model)


def build_model(scenario: Scenario) -> tuple[mujoco.MjModel, SceneIds]:
    """Compile (cached per geometry) and return a *fresh copy* of the model + ids.

    The copy matters: ``reset`` writes scenario-specific values (handle height, drawer
    axis, damping, friction) into the model, which must not leak into other envs.
    """
    model, ids = _compiled(NOMINAL_HANDLE_HEIGHT, round(scenario.drawer_travel, 6),
                           round(scenario.camera_fovy_deg, 6), scenario.camera_width,
                           scenario.camera_height)
    model = _copy_model(model)
    set_handle_height(model, scenario.handle_height)
    return model, ids


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.copy(model)


def _lookup_ids(m: mujoco.MjModel) -> SceneIds:
    def jid(n):
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)

    def oid(t, n):
        i = mujoco.mj_name2id(m, t, n)
        if i < 0:
            raise KeyError(n)
        return i

    arm = [jid(n) for n in ARM_JOINTS]
    fj = [jid("hand/panda_finger_joint1"), jid("hand/panda_finger_joint2")]
    dj = jid("drawer_slide")
    S, G, C, A, B = (mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_CAMERA,
                     mujoco.mjtObj.mjOBJ_ACTUATOR, mujoco.mjtObj.mjOBJ_BODY)
    robot_bodies = {i for i in range(m.nbody)
                    if mujoco.mj_id2name(m, B, i).startswith(("arm/", "hand/"))}
    fsens = oid(mujoco.mjtObj.mjOBJ_SENSOR, "ft_force")
    tsens = oid(mujoco.mjtObj.mjOBJ_SENSOR, "ft_torque")
    return SceneIds(
        arm_qpos=tuple(int(m.jnt_qposadr[j]) for j in arm),
        arm_dof=tuple(int(m.jnt_dofadr[j]) for j in arm),
        arm_act=tuple(oid(A, f"act_{n[4:]}") for n in ARM_JOINTS),
        finger_qpos=tuple(int(m.jnt_qposadr[j]) for j in fj),
        grip_act=oid(A, "hand/panda_hand_actuator"),
        drawer_qpos=int(m.jnt_qposadr[dj]), drawer_dof=int(m.jnt_dofadr[dj]), drawer_jnt=dj,
        tcp_site=oid(S, "hand/TCP"), ft_site=oid(S, "ft_site"), handle_site=oid(S, "handle_site"),
        handle_geom=oid(G, "handle"),
        finger_geoms=(oid(G, "hand/panda_leftfinger_collision"),
                      oid(G, "hand/panda_rightfinger_collision")),
        hand_cam=oid(C, "hand_cam"), probe_cam=oid(C, "probe_cam"), overview_cam=oid(C, "overview"),
        cabinet_mocap=int(m.body_mocapid[oid(B, "cabinet")]),
        probe_mocap=int(m.body_mocapid[oid(B, "probe")]),
        ft_force_adr=int(m.sensor_adr[fsens]), ft_torque_adr=int(m.sensor_adr[tsens]),
        robot_geoms=tuple(i for i in range(m.ngeom) if m.geom_bodyid[i] in robot_bodies),
    )


def yaw_quat(yaw: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` about world z."""
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def cabinet_quat(yaw: float) -> np.ndarray:
    """Cabinet body orientation: its +x (out of the front) points along -x at yaw 0."""
    return yaw_quat(yaw + math.pi)

