"""The MuJoCo drawer world of the paper's second showcase (§V-A): Panda + parallel gripper,
in-hand RGB camera, wrist FT sensor, and a cabinet whose drawer slides 35 cm.

Typical use (what a controller such as the AICON network calls)::

    from aicon_lite.drawer import DrawerEnv, load_scenario, detect_handle
    env = DrawerEnv(load_scenario("uncertain"))
    obs, info = env.reset(seed=0)              # info: ground truth, for evaluation only
    env.scenario                               # the concrete scenario seed 0 drew
    obs, info = env.step(a_ee, a_hand)         # a_ee: (6,) twist; a_hand: opening rate 1/s
    obs.detection.ray                          # bearing to the handle (camera frame) or None

World modules: ``scenario`` (data + validation), ``workspace`` (the feasible workspace),
``draw`` (one concrete scenario per seed), ``scene`` (MJCF assembly), ``env`` (stepping),
``kinematics`` (DLS IK), ``observation`` (Observation vs Info), ``perception`` (camera,
detector), ``disturbance``, ``render`` (sensor/overview cameras, video), ``scripted``
(ground-truth opener), ``feasibility`` (mapping the workspace with it), ``bench``.
Experiment modules: ``conditions``, ``controllers``, ``episode``, ``evaluate``,
``parallel``, ``summary``, ``plots`` (gathered in ``experiments``); CLI in ``__main__``.

Importing this package sets ``MUJOCO_GL=egl`` (headless rendering) unless it is already
set: the one place that does, before any of its modules imports ``mujoco``.
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from .draw import draw  # noqa: E402
from .env import DrawerEnv  # noqa: E402
from .observation import Contact, Info, Observation  # noqa: E402
from .perception import CameraModel, Detection, detect_handle  # noqa: E402
from .scenario import (Disturbance, HeavyDraw, LightDraw, Noise, Prior, Randomization, Scenario,  # noqa: E402
                       load_scenario)
from .scripted import ScriptedResult, run_scripted  # noqa: E402

__all__ = ["DrawerEnv", "Observation", "Info", "Contact", "CameraModel", "Detection",
           "detect_handle", "Scenario", "Noise", "Prior", "Randomization", "LightDraw", "HeavyDraw",
           "Disturbance", "draw", "load_scenario", "run_scripted", "ScriptedResult"]
