"""The feasible workspace: where the ground-truth scripted opener succeeds (measured).

A scenario is *feasible* when the scripted opener of :mod:`.scripted` -- which reads the
true handle pose and drawer axis, approaches with a horizontal hand, grasps and moves the
drawer to the target -- opens it: the task is then solvable by this robot in this world,
and a controller that fails there fails for its own reasons. The bounds below were mapped
with that opener (``python -m aicon_lite.drawer workspace``, :mod:`.feasibility`) and hold
a margin inside the measured edge; :func:`check` rejects a scenario, or a distribution,
that reaches outside them, naming the field and the feasible range.

What limits the workspace, as measured:

* **low handles**: with the hand horizontal the Panda's wrist pitch (joint 6) reaches its
  upper limit; at 0.60 m and below the opener stops short of its pre-grasp pose (at 0.55 m
  at every distance; other arm postures reach lower, but not from the start posture by
  Cartesian motion), at 0.62-0.64 m it still fails where the drawer axis tilts down by
  4-5 deg, from 0.66 m on it succeeds;
* **far and high handles**: the arm's reach, measured from the shoulder (joint 2's axis,
  0.333 m above the base);
* **near handles**: the pre-grasp pose 10 cm in front of the handle and the end of the
  pull, where the hand comes close to the robot's base;
* the cabinet's angle to the robot (the approach direction) and its bearing;
* damping and friction of the slide only where the grasp slips (far beyond the shipped
  ranges);
* not captured by these bounds: a few cabinet poses far out and turned (the paper conditions'
  0.76 m at 7.5 deg) make the arm pass its shoulder singularity (joint 2 near 0, joints 1 and
  3 counter-rotating) while reaching in; the world's singularity-robust damping then holds the
  hand off the approach line (about 1 in 20 draws of the paper's pose range, none in 200 of
  the ``workspace`` distributions, which stay within 0.72 m).

Distances are horizontal, from the robot base's vertical axis to the handle bar's centre.
"""
from __future__ import annotations

import contextlib
import contextvars
import math

#: Mass (kg) of the drawer body.
DRAWER_MASS = 2.0
#: The handle bar stands this far (m) in front of the drawer face.
HANDLE_STANDOFF = 0.05
#: A light disturbance moves the cabinet at most this far (m) and turns it at most this much (deg).
LIGHT_SHIFT_MAX, LIGHT_ROTATE_MAX_DEG = 0.15, 20.0
#: Height (m) of the shoulder (joint 2's axis) above the base.
SHOULDER_HEIGHT = 0.333

#: Handle height (m) above the floor.
HANDLE_HEIGHT = (0.66, 0.90)
#: Horizontal distance (m) of the handle from the base: where it starts (at ``drawer_q0``) at
#: least the first, closed at most the second.
HANDLE_DISTANCE = (0.45, 0.80)
#: Largest distance (m) from the shoulder to the closed handle.
REACH = 0.88
#: Smallest horizontal distance (m) of the handle at the task's target opening.
OPEN_DISTANCE = 0.25
#: Largest bearing (deg) of the handle seen from the base (0: straight ahead).
BEARING_DEG = 20.0
#: Largest angle (deg) between the drawer's front normal and the line to the robot.
APPROACH_DEG = 35.0
#: Largest cabinet yaw (deg) against the robot's x axis.
YAW_DEG = 25.0
#: Slide damping (N s/m) and dry friction (N) upper bounds.
DAMPING_MAX, FRICTION_MAX = 200.0, 20.0

_CHECK = contextvars.ContextVar("aicon_lite_workspace_check", default=True)


@contextlib.contextmanager
def unchecked():
    """Build scenarios outside the workspace (to map it): :func:`check` passes everything."""
    token = _CHECK.set(False)
    try:
        yield
    finally:
        _CHECK.reset(token)


def _fmt(r, unit: str) -> str:
    return f"[{r[0]:g}, {r[1]:g}]{unit}"


def extent(sc, name: str) -> tuple[float, float]:
    """(lo, hi) of a scalar field over everything ``sc`` can draw."""
    r = getattr(sc.randomize, name, None)
    if r is not None:
        return float(r[0]), float(r[1])
    v = float(getattr(sc, name))
    return v, v


def cabinet_extent(sc) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """(x, y, yaw_deg) ranges of the cabinet over the draws *and* the light disturbances' pushes."""
    rz = sc.randomize
    x = rz.cabinet_x or (sc.cabinet_pos[0],) * 2
    y = rz.cabinet_y or (sc.cabinet_pos[1],) * 2
    yaw = rz.cabinet_yaw_deg or (sc.cabinet_yaw_deg,) * 2
    light = [d for d in sc.disturbances if d.kind == "light"]
    sx = sum(abs(d.shift[0]) for d in light)
    sy = sum(abs(d.shift[1]) for d in light)
    rot = sum(abs(d.rotate_deg) for d in light)
    if rz.light is not None:
        sx, sy, rot = sx + rz.light.shift[1], sy + rz.light.shift[1], rot + rz.light.rotate_deg[1]
    return (x[0] - sx, x[1] + sx), (y[0] - sy, y[1] + sy), (yaw[0] - rot, yaw[1] + rot)


def handle_box(x, y, yaw_deg: float, opening: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The (x, y) box of the handle's centre, for cabinet positions in the box ``x`` by ``y``
    at one yaw, with the drawer open by ``opening`` (m)."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    off = HANDLE_STANDOFF + opening
    return (x[0] - off * c, x[1] - off * c), (y[0] - off * s, y[1] - off * s)


def _box_distance(bx, by) -> tuple[float, float]:
    """Smallest and largest distance of the points of a box from the origin."""
    nx = min(max(0.0, bx[0]), bx[1])
    ny = min(max(0.0, by[0]), by[1])
    far = max(math.hypot(a, b) for a in bx for b in by)
    return math.hypot(nx, ny), far


def _yaws(yaw) -> list[float]:
    return sorted({yaw[0], yaw[1], *([0.0] if yaw[0] < 0.0 < yaw[1] else [])})


def check(sc) -> None:
    """Raise ``ValueError`` (naming the field and the feasible range) if anything ``sc`` can
    draw lies outside the feasible workspace."""
    if not _CHECK.get():
        return
    drawn = sc.randomize
    pre = lambda name: f"randomize.{name}" if getattr(drawn, name, None) is not None else name  # noqa: E731
    h = extent(sc, "handle_height")
    if h[0] < HANDLE_HEIGHT[0] or h[1] > HANDLE_HEIGHT[1]:
        got = f"{h[0]:g} m" if h[0] == h[1] else _fmt(h, " m")
        raise ValueError(f"{pre('handle_height')}: {got} is outside the feasible workspace: handle heights "
                         f"{_fmt(HANDLE_HEIGHT, ' m')} (where the ground-truth opener succeeds)")
    for name, hi in (("drawer_damping", DAMPING_MAX), ("drawer_friction", FRICTION_MAX)):
        v = extent(sc, name)
        if v[1] > hi:
            raise ValueError(f"{pre(name)}: {v[1]:g} is outside the feasible workspace [0, {hi:g}]")
    # gravity along a tilted axis must not open or close the drawer by itself
    ax = sc.drawer_axis
    n = math.sqrt(sum(a * a for a in ax))
    el = abs(math.asin(max(-1.0, min(1.0, ax[2] / n)))) + math.radians(drawn.axis_tilt_deg)
    slide = DRAWER_MASS * 9.81 * math.sin(el)
    f = extent(sc, "drawer_friction")
    if f[0] < 1.1 * slide:
        raise ValueError(
            f"{pre('drawer_friction')}: {f[0]:g} N cannot hold the drawer on an axis tilted up to "
            f"{math.degrees(el):.1f} deg (gravity pulls {slide:.2f} N along it); raise it or reduce the tilt")
    x, y, yaw = cabinet_extent(sc)
    moved = any(r is not None for r in (drawn.cabinet_x, drawn.cabinet_y, drawn.cabinet_yaw_deg, drawn.light)) \
        or any(d.kind == "light" for d in sc.disturbances)
    where = "cabinet_pos" + (" (over randomize.cabinet_x / cabinet_y / cabinet_yaw_deg and the light "
                             "disturbances' pushes)" if moved else "")
    for yw in _yaws(yaw):
        bx, by = handle_box(x, y, yw, 0.0)
        far = _box_distance(bx, by)[1]
        near = _box_distance(*handle_box(x, y, yw, sc.drawer_q0))[0]      # where the handle starts
        if near < HANDLE_DISTANCE[0] or far > HANDLE_DISTANCE[1]:
            got = f"{near:.3f} m" if abs(far - near) < 1e-9 else f"[{near:.3f}, {far:.3f}] m"
            raise ValueError(f"{where}: handle {got} from the robot base is outside the feasible workspace: "
                             f"distances {_fmt(HANDLE_DISTANCE, ' m')}")
        reach = math.hypot(far, h[1] - SHOULDER_HEIGHT)
        if reach > REACH:
            raise ValueError(f"{where}: handle {reach:.3f} m from the shoulder (at {far:.3f} m and {h[1]:g} m "
                             f"high) is beyond the arm's feasible reach of {REACH:g} m")
        bearing = max(abs(math.degrees(math.atan2(b, a))) for a in bx for b in by)
        if bearing > BEARING_DEG:
            raise ValueError(f"{where}: handle at a bearing of {bearing:.1f} deg from the robot's front is "
                             f"outside the feasible workspace: bearings [-{BEARING_DEG:g}, {BEARING_DEG:g}] deg")
        if abs(yw) > YAW_DEG:
            raise ValueError(f"{pre('cabinet_yaw_deg')}: a cabinet yaw of {yw:g} deg is outside the feasible "
                             f"workspace [-{YAW_DEG:g}, {YAW_DEG:g}] deg")
        bears = [math.degrees(math.atan2(b, a)) for a in bx for b in by]
        approach = max(abs(yw - b) for b in bears)
        if approach > APPROACH_DEG:
            raise ValueError(f"{pre('cabinet_yaw_deg')}: the drawer faces {approach:.1f} deg away from the robot "
                             f"(yaw {yw:g} deg); the feasible workspace allows [-{APPROACH_DEG:g}, "
                             f"{APPROACH_DEG:g}] deg")
        near_open = _box_distance(*handle_box(x, y, yw, sc.target))[0]
        if near_open < OPEN_DISTANCE:
            raise ValueError(f"{where}: opened to the target {sc.target:g} m the handle comes {near_open:.3f} m "
                             f"close to the robot base; the feasible workspace needs >= {OPEN_DISTANCE:g} m "
                             f"(move the cabinet away or lower the target)")
