"""Drawer-world scenarios as data (paper §V-A, §V-C).

A :class:`Scenario` is a frozen, JSON-serialisable description of one drawer
task: where the cabinet stands, how high its handle is, along which axis the
drawer slides, how stiff the slide is, where the robot starts, what the camera
and force-torque sensor look like (resolution, noise), what the estimator of
issue 5 is told beforehand (its *prior*), which parts are randomised on
``reset(seed, ...)``, and which disturbances happen when.

Why data and not code: the experiments of §V-C vary exactly these things
(uncertain priors, sensor noise, light and heavy disturbances), and
evaluation scripts must be able to name a condition by a file.

Conventions
-----------
* World frame: robot base at the origin, +x towards the cabinet, +z up.
* ``cabinet_pos`` is the (x, y) of the centre of the cabinet's front face on
  the floor; ``cabinet_yaw_deg = 0`` means the front faces the robot (-x).
* The *cabinet frame* has +x pointing out of the front (towards the robot
  when yaw is 0), +z up.  ``drawer_axis`` is the opening direction in that
  frame; it is normalised on load.
* Angles in files are degrees (``*_deg``); everything else is SI.

Validation errors are ``ValueError`` whose message starts with the dotted
name of the offending field, e.g. ``"noise.ft_force_std: must be >= 0"``.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

#: Panda joint limits (rad): the robot model's (``panda.JOINT_LIMITS``, Franka's published limits).
PANDA_JOINT_LIMITS = (
    (-2.897, 2.897), (-1.7627, 1.7627), (-2.897, 2.897), (-3.0717, -0.0698),
    (-2.897, 2.897), (-0.0174, 3.7524), (-2.897, 2.897),
)
#: Handle heights (m) the Panda reaches with a horizontal hand (project design notes, shared/DESIGN.md §3).
REACHABLE_HANDLE_HEIGHT = (0.50, 0.90)
#: Horizontal handle distance (m) from the robot base that is reachable.
REACHABLE_HANDLE_DISTANCE = (0.45, 0.77)
#: Mass (kg) of the drawer body (scene.py uses the same value).
DRAWER_MASS = 2.0
#: The handle bar stands this far (m) in front of the drawer face.
HANDLE_STANDOFF = 0.05

from .. import DATA_DIR as _PACKAGE_DATA

#: Scenario files shipped with the package.
DATA_DIR = _PACKAGE_DATA / "drawer"


def _finite(name: str, values) -> None:
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (got {values!r})")


def _nonneg(name: str, value: float) -> None:
    _finite(name, value)
    if value < 0:
        raise ValueError(f"{name}: must be >= 0 (got {value!r})")


def _check_cov(name: str, cov, n: int) -> None:
    a = np.asarray(cov, dtype=float)
    if a.shape != (n, n):
        raise ValueError(f"{name}: must be a {n}x{n} matrix (got shape {a.shape})")
    _finite(name, a)
    if not np.allclose(a, a.T, atol=1e-12):
        raise ValueError(f"{name}: must be symmetric")
    if np.min(np.linalg.eigvalsh(a)) < -1e-12:
        raise ValueError(f"{name}: must be positive semi-definite")


def _tuple(x) -> Any:
    """Deep-convert lists to tuples so that frozen dataclasses stay hashable."""
    if isinstance(x, (list, tuple)):
        return tuple(_tuple(v) for v in x)
    return x


@dataclass(frozen=True)
class Noise:
    """Sensor noise levels (§V-C 'artificial sensor noise')."""

    pixel_std: float = 0.0       #: std (px) added to the detected handle centroid
    image_std: float = 0.0       #: std (0..255 units) of Gaussian noise on RGB pixels
    ft_force_std: float = 0.0    #: std (N) per force axis of the averaged FT reading
    ft_torque_std: float = 0.0   #: std (N m) per torque axis
    joint_pos_std: float = 0.0   #: std (rad) on the proprioceptive joint angles

    def validate(self, p: str = "noise") -> None:
        for f in fields(self):
            _nonneg(f"{p}.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class Prior:
    """The estimator's prior (for issue 5; the world only carries it).

    ``handle_offset`` is added to the true closed-drawer handle position to give
    the prior mean; ``axis_offset_deg`` (azimuth, elevation) likewise rotates the
    true axis.  Covariances are in m^2 and rad^2.
    """

    handle_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    handle_cov: tuple = ((1e-4, 0, 0), (0, 1e-4, 0), (0, 0, 1e-4))
    axis_offset_deg: tuple[float, float] = (0.0, 0.0)
    axis_cov: tuple = ((1e-3, 0), (0, 1e-3))

    def validate(self, p: str = "prior") -> None:
        if len(self.handle_offset) != 3:
            raise ValueError(f"{p}.handle_offset: must have 3 entries")
        _finite(f"{p}.handle_offset", self.handle_offset)
        if len(self.axis_offset_deg) != 2:
            raise ValueError(f"{p}.axis_offset_deg: must have 2 entries")
        _finite(f"{p}.axis_offset_deg", self.axis_offset_deg)
        _check_cov(f"{p}.handle_cov", self.handle_cov, 3)
        _check_cov(f"{p}.axis_cov", self.axis_cov, 2)


@dataclass(frozen=True)
class Randomization:
    """Half-widths of uniform ranges sampled by ``reset(seed, scenario)``."""

    cabinet_xy: tuple[float, float] = (0.0, 0.0)   #: m, around ``cabinet_pos``
    cabinet_yaw_deg: float = 0.0                   #: deg, around ``cabinet_yaw_deg``
    axis_tilt_deg: float = 0.0                     #: deg, azimuth and elevation of the axis

    def validate(self, p: str = "randomize") -> None:
        if len(self.cabinet_xy) != 2:
            raise ValueError(f"{p}.cabinet_xy: must have 2 entries")
        for i, v in enumerate(self.cabinet_xy):
            _nonneg(f"{p}.cabinet_xy[{i}]", v)
        _nonneg(f"{p}.cabinet_yaw_deg", self.cabinet_yaw_deg)
        _nonneg(f"{p}.axis_tilt_deg", self.axis_tilt_deg)
        if self.axis_tilt_deg > 20:
            raise ValueError(f"{p}.axis_tilt_deg: must be <= 20 (got {self.axis_tilt_deg})")


@dataclass(frozen=True)
class Disturbance:
    """A scheduled disturbance (§V-C).

    ``kind="light"``: at time ``t`` (s) the cabinet starts moving by
    ``shift`` (m, world x/y) and ``rotate_deg`` (yaw), smoothly over
    ``duration`` s.

    ``kind="heavy"``: once the handle has been grasped (both fingers touching
    it) for ``delay`` s and the drawer is open at least ``min_opening`` m, the
    gripper is forced open and a force ``push_force`` (N) pushes the drawer
    closed for ``duration`` s; the agent's hand command is ignored meanwhile.
    It triggers at most once per episode.
    """

    kind: str = "light"
    t: float = 2.0
    shift: tuple[float, float] = (0.03, 0.02)
    rotate_deg: float = 5.0
    delay: float = 0.5
    min_opening: float = 0.05
    push_force: float = 60.0
    duration: float = 1.0

    def validate(self, p: str) -> None:
        if self.kind not in ("light", "heavy"):
            raise ValueError(f"{p}.kind: must be 'light' or 'heavy' (got {self.kind!r})")
        for name in ("t", "delay", "min_opening", "push_force"):
            _nonneg(f"{p}.{name}", getattr(self, name))
        _finite(f"{p}.duration", self.duration)
        if self.duration <= 0:
            raise ValueError(f"{p}.duration: must be > 0 (got {self.duration})")
        if len(self.shift) != 2:
            raise ValueError(f"{p}.shift: must have 2 entries")
        _finite(f"{p}.shift", self.shift)
        _finite(f"{p}.rotate_deg", self.rotate_deg)
        if math.hypot(*self.shift) > 0.15 or abs(self.rotate_deg) > 20:
            raise ValueError(f"{p}.shift: a light disturbance moves at most 15 cm / 20 deg")


#: Default start: hand horizontal, pointing at the cabinet, camera seeing the handle.
DEFAULT_Q0 = (0.0, -0.89, 0.0, -2.50, 0.0, 3.18, -1.571)


@dataclass(frozen=True)
class Scenario:
    """One drawer-opening task.  See the module docstring for conventions."""

    name: str = "default"
    cabinet_pos: tuple[float, float] = (0.75, 0.0)
    cabinet_yaw_deg: float = 0.0
    handle_height: float = 0.70
    drawer_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    drawer_travel: float = 0.35
    drawer_q0: float = 0.0           #: m, opening at reset (0: closed; > 0 for a closing task)
    drawer_damping: float = 10.0     #: N s/m on the slide joint
    drawer_friction: float = 2.5     #: N, dry friction (frictionloss) on the slide
    robot_q0: tuple[float, ...] = DEFAULT_Q0
    camera_width: int = 128
    camera_height: int = 96
    camera_fovy_deg: float = 55.0
    noise: Noise = field(default_factory=Noise)
    prior: Prior = field(default_factory=Prior)
    randomize: Randomization = field(default_factory=Randomization)
    disturbances: tuple[Disturbance, ...] = ()
    time_limit: float = 30.0         #: s, episode budget suggested to controllers

    def __post_init__(self) -> None:
        self.validate()

    # ------------------------------------------------------------------ checks
    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        if not isinstance(self.name, str):
            raise ValueError("name: must be a string")
        if len(self.cabinet_pos) != 2:
            raise ValueError("cabinet_pos: must have 2 entries (x, y)")
        _finite("cabinet_pos", self.cabinet_pos)
        _finite("cabinet_yaw_deg", self.cabinet_yaw_deg)
        if abs(self.cabinet_yaw_deg) > 45:
            raise ValueError(f"cabinet_yaw_deg: must be within +-45 (got {self.cabinet_yaw_deg})")
        _finite("handle_height", self.handle_height)
        lo, hi = REACHABLE_HANDLE_HEIGHT
        if not lo <= self.handle_height <= hi:
            raise ValueError(
                f"handle_height: {self.handle_height} m is not reachable with a horizontal "
                f"hand; must be in [{lo}, {hi}]")
        if len(self.drawer_axis) != 3:
            raise ValueError("drawer_axis: must have 3 entries")
        _finite("drawer_axis", self.drawer_axis)
        ax = np.asarray(self.drawer_axis, float)
        n = float(np.linalg.norm(ax))
        if n < 1e-9:
            raise ValueError("drawer_axis: must be non-zero")
        if ax[0] / n < math.cos(math.radians(30)):
            raise ValueError("drawer_axis: must point out of the cabinet front within 30 deg")
        _finite("drawer_travel", self.drawer_travel)
        if self.drawer_travel < 0:
            raise ValueError(f"drawer_travel: must be >= 0 (got {self.drawer_travel})")
        if not 0.30 <= self.drawer_travel <= 0.45:
            raise ValueError(f"drawer_travel: must be in [0.30, 0.45] m (got {self.drawer_travel})")
        _finite("drawer_q0", self.drawer_q0)
        if not 0.0 <= self.drawer_q0 <= min(0.25, self.drawer_travel - 0.05):
            raise ValueError(f"drawer_q0: must be in [0, 0.25] m and 5 cm short of the travel "
                             f"(got {self.drawer_q0})")
        _nonneg("drawer_damping", self.drawer_damping)
        _nonneg("drawer_friction", self.drawer_friction)
        el = abs(math.asin(ax[2] / n)) + math.radians(self.randomize.axis_tilt_deg)
        slide = DRAWER_MASS * 9.81 * math.sin(el)
        if self.drawer_friction < 1.1 * slide:
            raise ValueError(
                f"drawer_friction: {self.drawer_friction} N cannot hold the drawer on an axis "
                f"tilted up to {math.degrees(el):.1f} deg (gravity pulls {slide:.2f} N along it); "
                f"raise it or reduce the tilt")
        if len(self.robot_q0) != 7:
            raise ValueError("robot_q0: must have 7 joint angles")
        _finite("robot_q0", self.robot_q0)
        for i, (q, (a, b)) in enumerate(zip(self.robot_q0, PANDA_JOINT_LIMITS)):
            if not a < q < b:
                raise ValueError(f"robot_q0[{i}]: {q} outside joint limits [{a}, {b}]")
        for nm in ("camera_width", "camera_height"):
            v = getattr(self, nm)
            if not isinstance(v, int) or isinstance(v, bool) or not 16 <= v <= 1024:
                raise ValueError(f"{nm}: must be an integer in [16, 1024] (got {v!r})")
        _finite("camera_fovy_deg", self.camera_fovy_deg)
        if not 10 <= self.camera_fovy_deg <= 120:
            raise ValueError(f"camera_fovy_deg: must be in [10, 120] (got {self.camera_fovy_deg})")
        _finite("time_limit", self.time_limit)
        if self.time_limit <= 0:
            raise ValueError("time_limit: must be > 0")
        self.noise.validate()
        self.prior.validate()
        self.randomize.validate()
        for i, d in enumerate(self.disturbances):
            d.validate(f"disturbances[{i}]")
        # reachability of the handle over the whole randomisation range and light shifts
        sh = [d.shift for d in self.disturbances if d.kind == "light"]
        shx, shy = sum(abs(s[0]) for s in sh), sum(abs(s[1]) for s in sh)
        for sx in (-1, 1):
            for sy in (-1, 1):
                x = self.cabinet_pos[0] + sx * (self.randomize.cabinet_xy[0] + shx)
                y = self.cabinet_pos[1] + sy * (self.randomize.cabinet_xy[1] + shy)
                yaw = math.radians(self.cabinet_yaw_deg)
                hx, hy = x - HANDLE_STANDOFF * math.cos(yaw), y - HANDLE_STANDOFF * math.sin(yaw)
                dist = math.hypot(hx, hy)
                a, b = REACHABLE_HANDLE_DISTANCE
                if not a <= dist <= b:
                    raise ValueError(
                        f"cabinet_pos: handle {dist:.2f} m from the robot base is not "
                        f"reachable; must be in [{a}, {b}] m (including randomize.cabinet_xy "
                        f"and light-disturbance shifts)")

    # --------------------------------------------------------------- (de)serialise
    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["disturbances"] = [{k: v for k, v in x.items() if k in _DIST_KEYS[x["kind"]]}
                             for x in d["disturbances"]]
        return d

    def to_json(self, path: str | Path | None = None) -> str:
        text = _compact_json(self.to_dict())
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    @classmethod
    def from_dict(cls, d: dict) -> "Scenario":
        return _from_dict(cls, d, "")

    @classmethod
    def from_json(cls, path_or_text: str | Path) -> "Scenario":
        """Load from a file path, or from JSON text if it starts with '{'."""
        s = str(path_or_text)
        text = s if s.lstrip().startswith("{") else Path(s).read_text()
        return cls.from_dict(json.loads(text, parse_constant=_reject_constant))

    def replace(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)


_DIST_KEYS = {"light": ("kind", "t", "shift", "rotate_deg", "duration"),
              "heavy": ("kind", "delay", "min_opening", "push_force", "duration")}


def _compact_json(d: dict) -> str:
    """Indented JSON with innermost numeric lists kept on one line."""
    import re

    text = json.dumps(d, indent=2)
    return re.sub(r"\[\s*([-0-9.eE,\s]+?)\s*\]",
                  lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text)


def _reject_constant(name: str):
    raise ValueError(f"JSON constant {name} is not allowed (NaN/Infinity)")


_NESTED = {"noise": Noise, "prior": Prior, "randomize": Randomization}


def _from_dict(cls, d: dict, prefix: str):
    if not isinstance(d, dict):
        raise ValueError(f"{prefix.rstrip('.') or 'scenario'}: must be a JSON object")
    names = {f.name for f in fields(cls)}
    for k in d:
        if k not in names:
            raise ValueError(f"{prefix}{k}: unknown key (allowed: {', '.join(sorted(names))})")
    kw = {}
    for k, v in d.items():
        if cls is Scenario and k in _NESTED:
            kw[k] = _from_dict(_NESTED[k], v, f"{k}.")
        elif cls is Scenario and k == "disturbances":
            if not isinstance(v, list):
                raise ValueError("disturbances: must be a list")
            kw[k] = tuple(_from_dict(Disturbance, x, f"disturbances[{i}].") for i, x in enumerate(v))
        else:
            kw[k] = _tuple(v)
    try:
        obj = cls(**kw)
    except TypeError as e:  # wrong type deep inside, e.g. a string for a number
        raise ValueError(f"{prefix.rstrip('.') or 'scenario'}: {e}") from e
    if cls is not Scenario and not prefix.startswith("disturbances"):
        obj.validate(prefix.rstrip("."))
    return obj


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by short name (``aicon_lite/data/drawer/<name>.json``), or any JSON file by path."""
    p = Path(name_or_path)
    if not p.suffix and not p.exists():
        p = DATA_DIR / f"{name_or_path}.json"
    return Scenario.from_json(p)


# ---------------------------------------------------------------- sampling
@dataclass(frozen=True)
class WorldParams:
    """The concrete world drawn from a scenario by ``sample_world``."""

    cabinet_pos: tuple[float, float]
    cabinet_yaw: float                     #: rad
    drawer_axis: tuple[float, float, float]  #: unit, cabinet frame


def sample_world(scenario: Scenario, seed: int) -> WorldParams:
    """Draw the random parts of ``scenario`` with ``numpy.random.default_rng(seed)``.

    Pure and deterministic: the same (scenario, seed) always gives the same world.
    """
    rng = np.random.default_rng([int(seed), 0xD7A3])
    r = scenario.randomize
    u = rng.uniform(-1.0, 1.0, size=5)
    x = scenario.cabinet_pos[0] + u[0] * r.cabinet_xy[0]
    y = scenario.cabinet_pos[1] + u[1] * r.cabinet_xy[1]
    yaw = math.radians(scenario.cabinet_yaw_deg + u[2] * r.cabinet_yaw_deg)
    ax = np.asarray(scenario.drawer_axis, float)
    ax = ax / np.linalg.norm(ax)
    az = math.atan2(ax[1], ax[0]) + math.radians(u[3] * r.axis_tilt_deg)
    el = math.asin(np.clip(ax[2], -1, 1)) + math.radians(u[4] * r.axis_tilt_deg)
    axis = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
    return WorldParams((float(x), float(y)), float(yaw), tuple(float(a) for a in axis))
