"""The Franka Emika Panda arm and its parallel hand as MJCF, written from published parameters.

The drawer world (``scene.py``) needs a Panda whose kinematics and mass distribution are
the real robot's, so that the damped-least-squares IK, the joint servos and the wrist
force-torque reading behave as on hardware.  This module writes that robot as two MJCF
strings (arm, hand) that ``scene.build_spec`` attaches to the world.  No meshes: every
shape is a primitive, so the package carries no asset files.

Where each number comes from
----------------------------
* **Kinematics** -- :data:`DH`: Franka Emika's modified Denavit-Hartenberg table (Craig's
  convention) of the Panda, as published in the Franka Control Interface documentation
  ("Robot and interface specifications"): ``a`` = 0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0 m;
  ``d`` = 0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107 m; ``alpha`` = 0, -pi/2, pi/2, pi/2,
  -pi/2, pi/2, pi/2, 0; the eighth row is the flange.  Each row becomes one body frame,
  ``Rot_x(alpha) Trans_x(a) Trans_z(d)`` from its parent, the joint turning about the body's
  z axis (:func:`dh_body_frame`).
* **Joint limits** -- :data:`JOINT_LIMITS`: Franka's published position limits (same page)
  ``q_max`` = 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973 and ``q_min`` =
  -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973 rad, each moved 0-0.3 mrad
  towards the inside of the range (2.8973 -> 2.897, the others by at most 0.1 mrad); the
  world's controllers keep 30 mrad from every limit anyway.
* **Link inertias** -- :data:`LINK_INERTIA`: mass, centre of mass and inertia tensor (about
  the centre of mass, in the link frame) of links 1-7 as identified by C. Gaz,
  M. Cognetti, A. Oliva, P. Robuffo Giordano and A. De Luca, "Dynamic Identification of
  the Franka Emika Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based
  Optimization", IEEE RA-L 4(4), 2019 (supplementary material, tables of the retrieved
  parameters).  One coordinate is not theirs: link 1's centre of mass along joint 1's axis
  is not identifiable from joint torques and does not enter the dynamics of a fixed base
  (their table gives 0); we place it 4.762 cm below the joint-2 frame, inside the link, as
  Franka's own robot description (``franka_description``) does.  The base (link 0) never
  moves; its inertial values are those of Franka's robot description, which adopts Gaz
  et al.'s identification, and enter no equation of motion.
* **Joint friction** -- :data:`JOINT_FRICTION`: the viscous (``F_v``, N m s/rad) and Coulomb
  (``F_c``, N m) coefficients of Gaz et al.'s linear friction model, mapped to MuJoCo's
  ``damping`` and ``frictionloss``.  Their constant offsets ``F_o`` have no MuJoCo
  counterpart and are left out; the negative ``F_v`` of joint 6 is kept here and raised
  to a small positive damping by ``scene.build_spec``.
* **Hand** -- Franka's robot description of the Franka Hand: hand mass 0.73 kg, centre of
  mass (-0.01, 0, 0.03) m, principal inertia (1.0, 2.5, 1.7) g m^2 (:data:`HAND_INERTIA`);
  each finger 15 g (:data:`FINGER_INERTIA`); the finger slides start 58.4 mm above the
  hand's base (:data:`FINGER_BASE`) and travel 0-40 mm each, 80 mm between the fingers
  (:data:`FINGER_TRAVEL`); the tool centre point ``TCP`` is 103.4 mm above the hand's base
  (:data:`TCP_OFFSET`; Franka's documented flange-to-TCP distance for the hand).  The
  hand is mounted on the flange without the real robot's 45 deg twist about z: the hand's
  axes are the flange's, which is the frame the drawer controllers, the start posture and
  the camera mount (``scene.HAND_CAM_POS``) are written in.
* **Shapes** -- the links' primitives (:data:`ARM_SHAPES`, :data:`HAND_SHAPES`) follow the
  outline of Franka's link meshes, read off to the millimetre: joint housings are
  cylinders of 5.5-6.2 cm radius about the joint axes (4.4-5.5 cm at the wrist), the links
  between them cylinders, boxes where a link is flat or where two housings merge.  They are the robot's collision
  geometry (robot against world only) and its look, white with dark joint rings, grey
  fingers.  The finger pads' contact boxes (``panda_leftfinger_collision``,
  ``panda_rightfinger_collision``: 2.4 x 3.0 x 4.4 cm, from 1 cm above the finger's base to
  its tip) are the surfaces that grasp the handle.
* **Simulation choices** (not robot data): finger-slide armature 0.1 kg and damping
  11 N s/m, stiff finger stops (30 kN/m, 200 N s/m) and an equality constraint that keeps
  the two fingers symmetric, so that the stiff grip servo of ``scene.py`` is stable at the
  2 ms time step; gravity compensation (``gravcomp``) on every moving body, as the real
  robot's controller compensates gravity.

Names are part of the interface (``scene._lookup_ids`` and the tests use them): joints
``panda_joint1..7``, site ``wrist_site`` (flange) on the arm; body ``panda_hand``, site
``TCP``, slides ``panda_finger_joint1/2``, actuator ``panda_hand_actuator``, contact
boxes ``panda_leftfinger_collision`` / ``panda_rightfinger_collision`` on the hand.
Geom names ending in ``_visual`` are looks only; ``_collision`` marks the finger pads;
every other geom is both look and collision shape (``scene.build_spec`` sets the flags).
"""
from __future__ import annotations

import math
from typing import NamedTuple

#: Modified DH rows (a [m], d [m], alpha [rad]) of joints 1-7 and the flange (Franka's table).
DH: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
    (0.0, 0.107, 0.0),            # flange
)

#: (lower, upper) position limit of joints 1-7 (rad); Franka's limits rounded inwards.
JOINT_LIMITS: tuple[tuple[float, float], ...] = (
    (-2.897, 2.897), (-1.7627, 1.7627), (-2.897, 2.897), (-3.0717, -0.0698),
    (-2.897, 2.897), (-0.0174, 3.7524), (-2.897, 2.897),
)


class Inertia(NamedTuple):
    """Mass (kg), centre of mass (m, body frame) and inertia about it (kg m^2, body axes)."""

    mass: float
    com: tuple[float, float, float]
    ixx: float
    ixy: float
    ixz: float
    iyy: float
    iyz: float
    izz: float

    def mjcf(self) -> str:
        """The ``<inertial>`` element (MJCF's ``fullinertia`` order is xx yy zz xy xz yz)."""
        pos = " ".join(_num(c) for c in self.com)
        full = " ".join(_num(v) for v in (self.ixx, self.iyy, self.izz, self.ixy, self.ixz, self.iyz))
        return f'<inertial pos="{pos}" mass="{_num(self.mass)}" fullinertia="{full}"/>'


#: Links 0-7: Gaz et al. 2019 for links 1-7 (link 1's com z: see the module docstring),
#: Franka's robot description for the fixed base.
LINK_INERTIA: tuple[Inertia, ...] = (
    Inertia(0.629769, (-0.041018, -0.00014, 0.049974), 3.15e-03, 8.2904e-07, 1.5e-04, 3.88e-03, 8.2299e-06, 4.285e-03),
    Inertia(4.970684, (3.875e-03, 2.081e-03, -0.04762), 7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03),
    Inertia(0.646926, (-3.141e-03, -2.872e-02, 3.495e-03), 7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02),
    Inertia(3.228604, (2.7518e-02, 3.9252e-02, -6.6502e-02), 3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02),
    Inertia(3.587895, (-5.317e-02, 1.04419e-01, 2.7454e-02), 2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02),
    Inertia(1.225946, (-1.1953e-02, 4.1065e-02, -3.8437e-02), 3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03),
    Inertia(1.666555, (6.0149e-02, -1.4117e-02, -1.0517e-02), 1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03),
    Inertia(0.735522, (1.0517e-02, -4.252e-03, 6.1597e-02), 1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03),
)

#: (viscous F_v [N m s/rad], Coulomb F_c [N m]) of joints 1-7, Gaz et al. 2019 (linear model).
JOINT_FRICTION: tuple[tuple[float, float], ...] = (
    (0.0665, 0.2450), (0.1987, 0.1523), (0.0399, 0.1827), (0.2257, 0.3591),
    (0.1023, 0.2669), (-0.0132, 0.1658), (0.0638, 0.2109),
)

HAND_INERTIA = Inertia(0.73, (-0.01, 0.0, 0.03), 1.0e-03, 0.0, 0.0, 2.5e-03, 0.0, 1.7e-03)
FINGER_INERTIA = Inertia(0.015, (0.0, 0.0, 0.0), 2.375e-06, 0.0, 0.0, 2.375e-06, 0.0, 7.5e-07)
FINGER_BASE = 0.0584     #: m, finger slides above the hand's base
FINGER_TRAVEL = 0.04     #: m, stroke of each finger (80 mm between the fingers when open)
TCP_OFFSET = 0.1034      #: m, tool centre point above the hand's base (= the flange)

WHITE = "0.93 0.93 0.92 1"
DARK = "0.16 0.16 0.17 1"
GREY = "0.36 0.36 0.38 1"


class Shape(NamedTuple):
    """One primitive: ``kind`` box (``size`` = half extents, at ``pos``) or cylinder /
    capsule (``size`` = (radius,), along the segment ``fromto``)."""

    name: str
    kind: str
    size: tuple[float, ...]
    pos: tuple[float, float, float] | None = None
    fromto: tuple[float, ...] | None = None
    rgba: str = WHITE

    def mjcf(self) -> str:
        where = (f'fromto="{" ".join(_num(v) for v in self.fromto)}"' if self.fromto is not None
                 else f'pos="{" ".join(_num(v) for v in self.pos)}"')
        size = " ".join(_num(v) for v in self.size)
        return f'<geom name="{self.name}" type="{self.kind}" size="{size}" {where} rgba="{self.rgba}"/>'


def _cyl(name, r, a, b, rgba=WHITE):
    return Shape(name, "cylinder", (r,), fromto=(*a, *b), rgba=rgba)


def _box(name, half, pos, rgba=WHITE):
    return Shape(name, "box", tuple(half), pos=tuple(pos), rgba=rgba)


def _ring(name, r, at, axis, rgba=DARK, half=0.004):
    """A thin dark disc around a joint axis: the gap between two housings on the real robot."""
    a = tuple(c - half * u for c, u in zip(at, axis))
    b = tuple(c + half * u for c, u in zip(at, axis))
    return _cyl(name + "_visual", r, a, b, rgba)


X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)

#: Primitives of links 0-7 in their own frames (joint i turns about link i's z axis).
ARM_SHAPES: tuple[tuple[Shape, ...], ...] = (
    (  # link 0: base, a foot plate and the cable housing behind the column
        _box("link0_plate", (0.113, 0.095, 0.0115), (-0.041, 0.0, 0.0115), GREY),
        _box("link0_housing", (0.063, 0.075, 0.035), (-0.070, 0.0, 0.035)),
        _box("link0_housing_top", (0.050, 0.060, 0.020), (-0.060, 0.0, 0.090)),
        _cyl("link0_foot", 0.074, (0.0, 0.0, 0.0), (0.0, 0.0, 0.095)),
        _cyl("link0_column", 0.060, (0.0, 0.0, 0.0), (0.0, 0.0, 0.140)),
        _ring("link0_ring", 0.061, (0.0, 0.0, 0.136), Z),
    ),
    (  # link 1: column up to the shoulder, joint-2 housing along y (the -y half)
        _cyl("link1_column", 0.055, (0.0, 0.0, -0.192), (0.0, 0.0, 0.0)),
        _cyl("link1_housing", 0.055, (0.0, -0.129, 0.0), (0.0, 0.0, 0.0)),
        _cyl("link1_fillet", 0.052, (0.0, -0.02, -0.085), (0.0, -0.085, -0.02)),
        _ring("link1_ring", 0.056, (0.0, -0.125, 0.0), Y),
    ),
    (  # link 2: joint-2 housing (+z side), upper arm along -y towards joint 3
        _cyl("link2_housing", 0.055, (0.0, 0.0, 0.0), (0.0, 0.0, 0.129)),
        _cyl("link2_tube", 0.055, (0.0, -0.194, 0.0), (0.0, 0.0, 0.0)),
        _cyl("link2_fillet", 0.052, (0.0, -0.02, 0.085), (0.0, -0.085, 0.02)),
        _ring("link2_ring", 0.056, (0.0, -0.190, 0.0), Y),
    ),
    (  # link 3: column from joint 3, elbow housing (joint 4) at x = 0.0825
        _cyl("link3_column", 0.055, (0.0, 0.0, -0.121), (0.0, 0.0, 0.0)),
        _cyl("link3_elbow", 0.055, (0.0825, -0.01, 0.0), (0.0825, 0.111, 0.0)),
        _box("link3_web", (0.030, 0.046, 0.036), (0.042, 0.028, -0.036)),
        _ring("link3_ring", 0.056, (0.0825, 0.107, 0.0), Y),
    ),
    (  # link 4: elbow housing (+z side), forearm start along +y at x = -0.0825
        _cyl("link4_elbow", 0.055, (0.0, 0.0, 0.0), (0.0, 0.0, 0.111)),
        _cyl("link4_tube", 0.055, (-0.0825, 0.0, 0.0), (-0.0825, 0.124, 0.0)),
        _box("link4_web", (0.030, 0.046, 0.046), (-0.042, 0.028, 0.028)),
        _ring("link4_ring", 0.056, (-0.0825, 0.120, 0.0), Y),
    ),
    (  # link 5: forearm: joint-5 housing, the flat rib, the wrist housing (joint 6) on +y
        _cyl("link5_housing", 0.062, (0.0, 0.008, -0.259), (0.0, 0.008, -0.150)),
        _box("link5_rib", (0.035, 0.040, 0.0825), (0.0, 0.077, -0.1325)),
        _cyl("link5_wrist", 0.052, (0.0, 0.016, 0.0), (0.0, 0.130, 0.0)),
        _ring("link5_ring", 0.053, (0.0, 0.020, 0.0), Y),
    ),
    (  # link 6: joint-6 housing, the wrist block and the joint-7 housing at x = 0.088
        _cyl("link6_housing", 0.050, (0.0, 0.0, -0.015), (0.0, 0.0, 0.056)),
        _box("link6_block", (0.044, 0.050, 0.042), (0.044, 0.010, 0.0)),
        _cyl("link6_wrist", 0.044, (0.088, -0.051, 0.0), (0.088, 0.082, 0.0)),
        _ring("link6_ring", 0.045, (0.088, -0.047, 0.0), Y),
    ),
    (  # link 7: the flange and its 45 deg side bulge, dark as on the robot
        _cyl("link7_flange", 0.044, (0.0, 0.0, 0.052), (0.0, 0.0, 0.107), DARK),
        _cyl("link7_collar", 0.055, (0.0, 0.0, 0.062), (0.0, 0.0, 0.096), DARK),
        _cyl("link7_bulge", 0.036, (0.045, 0.045, 0.065), (0.045, 0.045, 0.098), DARK),
        _ring("link7_ring", 0.045, (0.0, 0.0, 0.060), Z, rgba=WHITE, half=0.003),
    ),
)

#: The hand's body: a wide base on the flange and a narrower top carrying the fingers.
HAND_SHAPES: tuple[Shape, ...] = (
    _box("hand_base", (0.032, 0.104, 0.0155), (0.0, 0.0, 0.0045)),
    _box("hand_top", (0.021, 0.101, 0.023), (0.0, 0.0, 0.043)),
    _box("hand_plug", (0.006, 0.029, 0.0075), (0.0, -0.074, -0.0185), DARK),
    _box("hand_seam_visual", (0.0325, 0.1045, 0.0015), (0.0, 0.0, 0.0205), DARK),
)


def _finger_shapes(side: str) -> tuple[Shape, ...]:
    """A finger in its own frame (closing towards -y): the contact pad and two visual blocks."""
    return (
        _box(f"panda_{side}finger_collision", (0.012, 0.015, 0.022), (0.0, 0.015, 0.032), GREY),
        _box(f"{side}finger_base_visual", (0.0105, 0.013, 0.009), (0.0, 0.013, 0.009), GREY),
        _box(f"{side}finger_tip_visual", (0.0095, 0.008, 0.018), (0.0, 0.008, 0.036), DARK),
    )


def dh_body_frame(a: float, d: float, alpha: float) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """Position and quaternion (w, x, y, z) of ``Rot_x(alpha) Trans_x(a) Trans_z(d)``.

    The modified DH transform of one row with the joint angle left out: the joint turns
    the body about its own z axis, which is where MJCF puts a hinge with axis (0, 0, 1).
    """
    s, c = math.sin(alpha), math.cos(alpha)
    pos = (a, -s * d, c * d)
    quat = (math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0)
    return pos, quat


def _num(x: float) -> str:
    """Shortest exact text of a float, with round-off below 1e-12 (sin/cos of pi/2) as 0."""
    x = 0.0 if abs(x) < 1e-12 else float(x)
    return repr(x)


def arm_xml() -> str:
    """MJCF of the arm: base ``panda_link0`` .. ``panda_link7``, flange site ``wrist_site``."""
    def body(i: int, inner: str) -> str:
        if i == 0:
            head = '<body name="panda_link0">'
        else:
            pos, quat = dh_body_frame(*DH[i - 1])
            lo, hi = JOINT_LIMITS[i - 1]
            fv, fc = JOINT_FRICTION[i - 1]
            head = (f'<body name="panda_link{i}" pos="{" ".join(map(_num, pos))}" '
                    f'quat="{" ".join(map(_num, quat))}" gravcomp="1">\n'
                    f'<joint name="panda_joint{i}" axis="0 0 1" limited="true" range="{_num(lo)} {_num(hi)}" '
                    f'damping="{_num(fv)}" frictionloss="{_num(fc)}"/>')
        shapes = "\n".join(s.mjcf() for s in ARM_SHAPES[i])
        return f"{head}\n{LINK_INERTIA[i].mjcf()}\n{shapes}\n{inner}\n</body>"

    flange_pos, _ = dh_body_frame(*DH[7])
    inner = f'<site name="wrist_site" pos="{" ".join(map(_num, flange_pos))}"/>'
    for i in range(7, -1, -1):
        inner = body(i, inner)
    return f'<mujoco model="panda_arm">\n<compiler angle="radian"/>\n<worldbody>\n{inner}\n</worldbody>\n</mujoco>\n'


def hand_xml(grip_gain: float, grip_bias: tuple[float, float], grip_force: float) -> str:
    """MJCF of the hand: body ``panda_hand`` with site ``TCP``, two finger slides coupled by an
    equality constraint, and one position servo ``panda_hand_actuator`` on their mean opening
    (tendon ``split``): ``force = grip_gain * ctrl + grip_bias[0] * length + grip_bias[1] * velocity``,
    limited to +-``grip_force``; ``ctrl`` in [0, 1] (closed .. open)."""
    def finger(side: str, quat: str, joint: str) -> str:
        shapes = "\n".join(s.mjcf() for s in _finger_shapes(side))
        return (f'<body name="panda_{side}finger" pos="0 0 {_num(FINGER_BASE)}" quat="{quat}" gravcomp="1">\n'
                f'{FINGER_INERTIA.mjcf()}\n'
                f'<joint name="{joint}" type="slide" axis="0 1 0" limited="true" range="0 {_num(FINGER_TRAVEL)}" '
                f'armature="0.1" damping="11" solreflimit="-30000 -200"/>\n{shapes}\n</body>')

    shapes = "\n".join(s.mjcf() for s in HAND_SHAPES)
    kp, kv = grip_bias
    return f"""<mujoco model="panda_hand">
<compiler angle="radian"/>
<worldbody>
<body name="panda_hand" gravcomp="1">
{HAND_INERTIA.mjcf()}
<site name="TCP" pos="0 0 {_num(TCP_OFFSET)}"/>
{shapes}
{finger("left", "0 0 0 1", "panda_finger_joint1")}
{finger("right", "1 0 0 0", "panda_finger_joint2")}
</body>
</worldbody>
<equality>
<joint name="couple_fingers" joint1="panda_finger_joint1" joint2="panda_finger_joint2" solimp="0.95 0.99 0.001" solref="0.005 1"/>
</equality>
<tendon>
<fixed name="split">
<joint joint="panda_finger_joint1" coef="0.5"/>
<joint joint="panda_finger_joint2" coef="0.5"/>
</fixed>
</tendon>
<actuator>
<general name="panda_hand_actuator" tendon="split" ctrllimited="true" ctrlrange="0 1" forcelimited="true"
 forcerange="{_num(-grip_force)} {_num(grip_force)}" gainprm="{_num(grip_gain)}" biastype="affine" biasprm="0 {_num(kp)} {_num(kv)}"/>
</actuator>
</mujoco>
"""
