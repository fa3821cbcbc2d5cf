"""Drawer-world scenarios as data (paper §V-A, §V-C).

A :class:`Scenario` is a frozen, JSON-serialisable description of one drawer
task: where the cabinet stands, how high its handle is, along which axis the
drawer slides, how stiff the slide is, where the robot starts, which opening
the task asks for (``target``), what the camera and force-torque sensor look
like (resolution, noise, how much of the handle's silhouette the detector
reports), what the estimator is told beforehand (its *prior*), and which
disturbances happen when.

A scenario may also describe a *distribution* of such tasks: its ``randomize``
section gives ranges (cabinet pose, handle height, damping, friction, the prior's
error and size, the sensor noise, light and heavy disturbances) from which
:func:`aicon_lite.drawer.draw.draw` picks one concrete scenario per seed. The
experiments of §V-C vary exactly these things, and an evaluation names its
condition by a file.

Conventions
-----------
* World frame: robot base at the origin, +x towards the cabinet, +z up.
* ``cabinet_pos`` is the (x, y) of the centre of the cabinet's front face on
  the floor; ``cabinet_yaw_deg = 0`` means the front faces the robot (-x).
* The *cabinet frame* has +x pointing out of the front (towards the robot
  when yaw is 0), +z up.  ``drawer_axis`` is the opening direction in that
  frame (any length; the world normalises it).
* Angles in files are degrees (``*_deg``); everything else is SI.
* A range is a pair ``[lo, hi]`` drawn uniformly; a missing range keeps the
  scenario's own value.

Validation errors are ``ValueError`` whose message starts with the dotted
name of the offending field, e.g. ``"noise.ft_force_std: must be >= 0"``.
Besides types and signs, validation keeps every scenario (every value a
distribution can draw) inside the workspace where the ground-truth scripted
opener succeeds (:mod:`.workspace`).
"""
from __future__ import annotations

import dataclasses
import json
import re
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .. import DATA_DIR as _PACKAGE_DATA
from . import workspace as ws

#: Panda joint limits (rad): the robot model's (``panda.JOINT_LIMITS``, Franka's published limits).
PANDA_JOINT_LIMITS = (
    (-2.897, 2.897), (-1.7627, 1.7627), (-2.897, 2.897), (-3.0717, -0.0698),
    (-2.897, 2.897), (-0.0174, 3.7524), (-2.897, 2.897),
)
#: Mass (kg) of the drawer body (scene.py uses the same value).
DRAWER_MASS = ws.DRAWER_MASS
#: The handle bar stands this far (m) in front of the drawer face.
HANDLE_STANDOFF = ws.HANDLE_STANDOFF
#: The task's opening (m) unless a scenario says otherwise (paper §V-B: g(q) = (q - 20 cm)^2).
DEFAULT_TARGET = 0.20
#: What the handle detector reports (:func:`aicon_lite.drawer.perception.detect_handle`).
PERCEPTION_MODES = ("segment", "bearing")

#: Scenario files shipped with the package.
DATA_DIR = _PACKAGE_DATA / "drawer"


def _finite(name: str, values) -> None:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number or a list of numbers (got {values!r})") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (got {values!r})")


def _nonneg(name: str, value: float) -> None:
    _finite(name, value)
    if value < 0:
        raise ValueError(f"{name}: must be >= 0 (got {value!r})")


def _pair(name: str, r, lo: float = -np.inf, hi: float = np.inf) -> None:
    """A range ``[a, b]`` with ``lo <= a <= b <= hi``."""
    if not isinstance(r, tuple) or len(r) != 2:
        raise ValueError(f"{name}: must be a range [lo, hi] (got {r!r})")
    _finite(name, r)
    if not r[0] <= r[1]:
        raise ValueError(f"{name}: lower end {r[0]} is above the upper end {r[1]}")
    if r[0] < lo or r[1] > hi:
        raise ValueError(f"{name}: must lie within [{lo}, {hi}] (got [{r[0]}, {r[1]}])")


def _check_cov(name: str, cov, n: int) -> None:
    _finite(name, cov)
    a = np.asarray(cov, dtype=float)
    if a.shape != (n, n):
        raise ValueError(f"{name}: must be a {n}x{n} matrix (got shape {a.shape})")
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
    """What the estimator is told before the episode; the world only carries it.

    ``handle_offset`` is added to the true closed-drawer handle position to give
    the prior mean; ``axis_offset_deg`` (azimuth, elevation) likewise rotates the
    true axis.  Covariances are in m^2 and rad^2.
    """

    handle_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    handle_cov: tuple = ((1e-4, 0, 0), (0, 1e-4, 0), (0, 0, 1e-4))
    axis_offset_deg: tuple[float, float] = (0.0, 0.0)
    axis_cov: tuple = ((1e-3, 0), (0, 1e-3))

    def validate(self, p: str = "prior") -> None:
        if not isinstance(self.handle_offset, tuple) or len(self.handle_offset) != 3:
            raise ValueError(f"{p}.handle_offset: must have 3 entries")
        _finite(f"{p}.handle_offset", self.handle_offset)
        if not isinstance(self.axis_offset_deg, tuple) or len(self.axis_offset_deg) != 2:
            raise ValueError(f"{p}.axis_offset_deg: must have 2 entries")
        _finite(f"{p}.axis_offset_deg", self.axis_offset_deg)
        _check_cov(f"{p}.handle_cov", self.handle_cov, 3)
        _check_cov(f"{p}.axis_cov", self.axis_cov, 2)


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
        if not isinstance(self.shift, tuple) or len(self.shift) != 2:
            raise ValueError(f"{p}.shift: must have 2 entries")
        _finite(f"{p}.shift", self.shift)
        _finite(f"{p}.rotate_deg", self.rotate_deg)
        if float(np.hypot(*self.shift)) > ws.LIGHT_SHIFT_MAX or abs(self.rotate_deg) > ws.LIGHT_ROTATE_MAX_DEG:
            raise ValueError(f"{p}.shift: a light disturbance moves the cabinet at most "
                             f"{ws.LIGHT_SHIFT_MAX * 100:.0f} cm and {ws.LIGHT_ROTATE_MAX_DEG:.0f} deg")


@dataclass(frozen=True)
class LightDraw:
    """Light disturbances drawn per seed: in a ``share`` of the draws the cabinet is pushed
    once, starting at a time in ``t`` (s), by a length in ``shift`` (m) in a direction drawn
    uniformly, and turned by an angle in ``rotate_deg`` (deg, either sense), over a time in
    ``duration`` (s)."""

    share: float = 1.0
    t: tuple[float, float] = (1.0, 3.0)
    shift: tuple[float, float] = (0.01, 0.04)
    rotate_deg: tuple[float, float] = (2.0, 6.0)
    duration: tuple[float, float] = (0.5, 0.5)

    def validate(self, p: str) -> None:
        _share(f"{p}.share", self.share)
        _pair(f"{p}.t", self.t, 0.0)
        _pair(f"{p}.shift", self.shift, 0.0, ws.LIGHT_SHIFT_MAX)
        _pair(f"{p}.rotate_deg", self.rotate_deg, 0.0, ws.LIGHT_ROTATE_MAX_DEG)
        _pair(f"{p}.duration", self.duration, 0.05)


@dataclass(frozen=True)
class HeavyDraw:
    """Heavy disturbances drawn per seed: in a ``share`` of the draws the drawer is taken
    out of the hand once, ``delay`` (s) after the grasp and at an opening of at least
    ``min_opening`` (m), and pushed shut with up to ``push_force`` (N) for ``duration`` (s)."""

    share: float = 1.0
    delay: tuple[float, float] = (0.3, 1.0)
    min_opening: tuple[float, float] = (0.03, 0.10)
    push_force: tuple[float, float] = (40.0, 80.0)
    duration: tuple[float, float] = (1.0, 1.0)

    def validate(self, p: str) -> None:
        _share(f"{p}.share", self.share)
        _pair(f"{p}.delay", self.delay, 0.0)
        _pair(f"{p}.min_opening", self.min_opening, 0.0)
        _pair(f"{p}.push_force", self.push_force, 0.0)
        _pair(f"{p}.duration", self.duration, 0.05)


def _share(name: str, v) -> None:
    _finite(name, v)
    if not 0.0 <= v <= 1.0:
        raise ValueError(f"{name}: must be in [0, 1] (got {v})")


#: the range fields of :class:`Randomization` and the scenario field each one draws
RANGES = {"cabinet_x": "cabinet_pos[0]", "cabinet_y": "cabinet_pos[1]", "cabinet_yaw_deg": "cabinet_yaw_deg",
          "handle_height": "handle_height", "drawer_damping": "drawer_damping",
          "drawer_friction": "drawer_friction", "prior_scale": "prior (std factor)",
          "noise_scale": "noise (std factor)"}


@dataclass(frozen=True)
class Randomization:
    """What :func:`~aicon_lite.drawer.draw.draw` varies per seed (all optional).

    Ranges ``[lo, hi]`` (uniform): the cabinet's ``cabinet_x``, ``cabinet_y`` (m) and
    ``cabinet_yaw_deg``; ``handle_height`` (m); ``drawer_damping`` (N s/m) and
    ``drawer_friction`` (N); ``prior_scale``, a factor on the prior's standard deviations
    (its covariances times its square); ``noise_scale``, a factor on every sensor noise std.
    ``axis_tilt_deg``: the drawer axis is turned by up to this much in azimuth and in
    elevation. ``prior_offset``: ``"fixed"`` keeps the prior's stated offsets, ``"drawn"``
    draws the prior mean's error from the prior covariance itself (a calibrated prior: the
    truth is one sample of what the robot believes). ``light`` / ``heavy``: disturbances
    drawn in a share of the draws (:class:`LightDraw`, :class:`HeavyDraw`), added to the
    scenario's own ``disturbances``.
    """

    cabinet_x: tuple[float, float] | None = None
    cabinet_y: tuple[float, float] | None = None
    cabinet_yaw_deg: tuple[float, float] | None = None
    axis_tilt_deg: float = 0.0
    handle_height: tuple[float, float] | None = None
    drawer_damping: tuple[float, float] | None = None
    drawer_friction: tuple[float, float] | None = None
    prior_scale: tuple[float, float] | None = None
    prior_offset: str = "fixed"
    noise_scale: tuple[float, float] | None = None
    light: LightDraw | None = None
    heavy: HeavyDraw | None = None

    @property
    def empty(self) -> bool:
        """Nothing to draw: the scenario is concrete."""
        return self == Randomization()

    def validate(self, p: str = "randomize") -> None:
        for name in RANGES:
            r = getattr(self, name)
            if r is not None:
                _pair(f"{p}.{name}", r, 0.0 if name in ("drawer_damping", "drawer_friction", "prior_scale",
                                                          "noise_scale") else -np.inf)
        _nonneg(f"{p}.axis_tilt_deg", self.axis_tilt_deg)
        if self.axis_tilt_deg > 20:
            raise ValueError(f"{p}.axis_tilt_deg: must be <= 20 (got {self.axis_tilt_deg})")
        if self.prior_offset not in ("fixed", "drawn"):
            raise ValueError(f"{p}.prior_offset: must be 'fixed' or 'drawn' (got {self.prior_offset!r})")
        for name, kind in (("light", LightDraw), ("heavy", HeavyDraw)):
            d = getattr(self, name)
            if d is not None:
                if not isinstance(d, kind):
                    raise ValueError(f"{p}.{name}: must be an object like {kind.__name__}")
                d.validate(f"{p}.{name}")


#: Default start: hand horizontal, pointing at the cabinet, camera seeing the handle.
DEFAULT_Q0 = (0.0, -0.89, 0.0, -2.50, 0.0, 3.18, -1.571)


@dataclass(frozen=True)
class Scenario:
    """One drawer task, or a distribution of them.  See the module docstring."""

    name: str = "default"
    cabinet_pos: tuple[float, float] = (0.75, 0.0)
    cabinet_yaw_deg: float = 0.0
    handle_height: float = 0.70
    drawer_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    drawer_travel: float = 0.35
    drawer_q0: float = 0.0           #: m, opening at reset (0: closed; > 0 for a closing task)
    drawer_damping: float = 10.0     #: N s/m on the slide joint
    drawer_friction: float = 2.5     #: N, dry friction (frictionloss) on the slide
    target: float = DEFAULT_TARGET   #: m, the opening the task asks for; a run succeeds within 2 cm of it
    robot_q0: tuple[float, ...] = DEFAULT_Q0
    camera_width: int = 128
    camera_height: int = 96
    camera_fovy_deg: float = 55.0
    perception: str = "segment"      #: "segment": bearing + visible bar end; "bearing": bearing only
    noise: Noise = field(default_factory=Noise)
    prior: Prior = field(default_factory=Prior)
    randomize: Randomization = field(default_factory=Randomization)
    disturbances: tuple[Disturbance, ...] = ()
    time_limit: float = 30.0         #: s, episode budget

    def __post_init__(self) -> None:
        self.validate()

    @property
    def concrete(self) -> bool:
        """True when nothing is left to draw (``randomize`` is empty)."""
        return self.randomize.empty

    # ------------------------------------------------------------------ checks
    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        if not isinstance(self.name, str) or not re.fullmatch(r"[A-Za-z0-9._-]+", self.name):
            raise ValueError(f"name: must be a non-empty string of letters, digits, '.', '_' and '-' "
                             f"(it names result files; got {self.name!r})")
        if not isinstance(self.cabinet_pos, tuple) or len(self.cabinet_pos) != 2:
            raise ValueError("cabinet_pos: must have 2 entries (x, y)")
        _finite("cabinet_pos", self.cabinet_pos)
        _finite("cabinet_yaw_deg", self.cabinet_yaw_deg)
        _finite("handle_height", self.handle_height)
        if not isinstance(self.drawer_axis, tuple) or len(self.drawer_axis) != 3:
            raise ValueError("drawer_axis: must have 3 entries")
        _finite("drawer_axis", self.drawer_axis)
        ax = np.asarray(self.drawer_axis, float)
        n = float(np.linalg.norm(ax))
        if n < 1e-9:
            raise ValueError("drawer_axis: must be non-zero")
        if ax[0] / n < np.cos(np.radians(30)):
            raise ValueError("drawer_axis: must point out of the cabinet front within 30 deg")
        _finite("drawer_travel", self.drawer_travel)
        if not 0.30 <= self.drawer_travel <= 0.45:
            raise ValueError(f"drawer_travel: must be in [0.30, 0.45] m (got {self.drawer_travel})")
        _finite("drawer_q0", self.drawer_q0)
        if not 0.0 <= self.drawer_q0 <= min(0.25, self.drawer_travel - 0.05):
            raise ValueError(f"drawer_q0: must be in [0, 0.25] m and 5 cm short of the travel "
                             f"(got {self.drawer_q0})")
        _nonneg("drawer_damping", self.drawer_damping)
        _nonneg("drawer_friction", self.drawer_friction)
        _finite("target", self.target)
        if not 0.0 <= self.target <= self.drawer_travel - 0.03:
            raise ValueError(f"target: must be in [0, drawer_travel - 0.03] = [0, {self.drawer_travel - 0.03:.2f}] m "
                             f"(got {self.target})")
        if not isinstance(self.robot_q0, tuple) or len(self.robot_q0) != 7:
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
        if self.perception not in PERCEPTION_MODES:
            raise ValueError(f"perception: must be one of {', '.join(PERCEPTION_MODES)} (got {self.perception!r})")
        _finite("time_limit", self.time_limit)
        if self.time_limit <= 0:
            raise ValueError("time_limit: must be > 0")
        for name, kind in (("noise", Noise), ("prior", Prior), ("randomize", Randomization)):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"{name}: must be an object like {kind.__name__}")
            getattr(self, name).validate()
        if not isinstance(self.disturbances, tuple):
            raise ValueError("disturbances: must be a list")
        for i, d in enumerate(self.disturbances):
            if not isinstance(d, Disturbance):
                raise ValueError(f"disturbances[{i}]: must be an object like Disturbance")
            d.validate(f"disturbances[{i}]")
        ws.check(self)

    # --------------------------------------------------------------- (de)serialise
    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["disturbances"] = [{k: v for k, v in x.items() if k in _DIST_KEYS[x["kind"]]}
                             for x in d["disturbances"]]
        d["randomize"] = {k: v for k, v in d["randomize"].items()
                          if v is not None and v != getattr(Randomization(), k)}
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
        """Load from a file path, or from JSON text if it starts with '{'.

        Every problem is a ``ValueError`` that names it: a missing or unreadable file,
        malformed JSON (with line and column), NaN / Infinity, an unknown key, a bad value.
        """
        s = str(path_or_text)
        if s.lstrip().startswith("{"):
            text, where = s, "scenario"
        else:
            try:
                text = Path(s).read_text()
            except OSError as e:
                raise ValueError(f"{s}: cannot read the scenario file: {e.strerror}") from None
            where = s
        try:
            d = json.loads(text, parse_constant=_reject_constant)
        except json.JSONDecodeError as e:
            raise ValueError(f"{where}: malformed JSON: {e.msg} (line {e.lineno}, column {e.colno})") from None
        return cls.from_dict(d)

    def replace(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)


_DIST_KEYS = {"light": ("kind", "t", "shift", "rotate_deg", "duration"),
              "heavy": ("kind", "delay", "min_opening", "push_force", "duration")}


def _compact_json(d: dict) -> str:
    """Indented JSON with innermost numeric lists kept on one line."""
    text = json.dumps(d, indent=2)
    return re.sub(r"\[\s*([-0-9.eE,\s]+?)\s*\]",
                  lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text)


def _reject_constant(name: str):
    raise ValueError(f"JSON constant {name} is not allowed (NaN/Infinity)")


_NESTED = {(None, "noise"): Noise, (None, "prior"): Prior, (None, "randomize"): Randomization,
           ("randomize", "light"): LightDraw, ("randomize", "heavy"): HeavyDraw}


def _from_dict(cls, d: dict, prefix: str):
    where = prefix.rstrip(".") or "scenario"
    if not isinstance(d, dict):
        raise ValueError(f"{where}: must be a JSON object")
    names = {f.name for f in fields(cls)}
    for k in d:
        if k not in names:
            raise ValueError(f"{prefix}{k}: unknown key (allowed: {', '.join(sorted(names))})")
    parent = prefix.rstrip(".") or None
    kw = {}
    for k, v in d.items():
        sub = _NESTED.get((parent, k))
        if sub is not None and v is not None:
            kw[k] = _from_dict(sub, v, f"{prefix}{k}.")
        elif cls is Scenario and k == "disturbances":
            if not isinstance(v, list):
                raise ValueError("disturbances: must be a list")
            kw[k] = tuple(_from_dict(Disturbance, x, f"disturbances[{i}].") for i, x in enumerate(v))
        else:
            kw[k] = _tuple(v)
    try:
        obj = cls(**kw)
    except TypeError as e:  # wrong type deep inside, e.g. a string for a number
        raise ValueError(f"{where}: {e}") from None
    if cls is not Scenario and not prefix.startswith("disturbances"):
        obj.validate(where)
    return obj


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by short name (``aicon_lite/data/drawer/<name>.json``), or any JSON file by path."""
    p = Path(name_or_path)
    if not p.suffix and not p.is_file():   # a bare name is a shipped scenario unless a file of that name exists
        shipped = DATA_DIR / f"{name_or_path}.json"
        if not shipped.exists():
            raise ValueError(f"{name_or_path}: no such scenario file, and not a shipped scenario "
                             f"(shipped: {', '.join(shipped_scenarios())})")
        p = shipped
    return Scenario.from_json(p)


def shipped_scenarios() -> tuple[str, ...]:
    """Names of the scenario files shipped in ``aicon_lite/data/drawer/``."""
    return tuple(sorted(p.stem for p in DATA_DIR.glob("*.json")))
