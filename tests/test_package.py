"""The package as users get it, and the Panda model it carries.

* The robot model (``aicon_lite/drawer/panda.py``) against independent references written
  out here: forward kinematics against Franka's published modified-DH table, the joint
  limits against Franka's published limits, masses, gravity torques and the joint-space
  mass matrix against a textbook computation from Gaz et al.'s identified parameters.
* The wheel (slow): built from a copy of the sources, installed with pip into a fresh
  virtual environment (nothing of the developer's), then ``aicon-lite demo --fast`` runs
  from an empty temporary directory; the installed package finds its package data, has no
  committed results, and the wheel holds no asset files (the robot is written in code).
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import time
import venv
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

mujoco = pytest.importorskip("mujoco")

from aicon_lite.drawer import panda  # noqa: E402
from aicon_lite.drawer.scenario import PANDA_JOINT_LIMITS  # noqa: E402
from aicon_lite.drawer.scene import ARM_JOINTS, build_spec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

# ------------------------------------------------------------------ published references
#: Franka's modified DH table (Craig): a_{i-1}, d_i, alpha_{i-1} of joints 1-7, then the flange.
FRANKA_A = (0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0)
FRANKA_D = (0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107)
FRANKA_ALPHA = (0, -math.pi / 2, math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, math.pi / 2, 0)
FRANKA_Q_MIN = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
FRANKA_Q_MAX = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
HAND_TCP = 0.1034          # m, flange to the hand's TCP along the flange's z
#: Gaz et al. 2019: link masses (kg), centres of mass (m) and inertias about them
#: (Ixx, Ixy, Ixz, Iyy, Iyz, Izz; kg m^2) of links 1-7 in the DH link frames.  Link 1's
#: centre of mass along joint 1's axis is not identifiable; the model puts it at -0.04762 m.
GAZ_MASS = (4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522)
GAZ_COM = ((3.875e-03, 2.081e-03, -0.04762), (-3.141e-03, -2.872e-02, 3.495e-03),
           (2.7518e-02, 3.9252e-02, -6.6502e-02), (-5.317e-02, 1.04419e-01, 2.7454e-02),
           (-1.1953e-02, 4.1065e-02, -3.8437e-02), (6.0149e-02, -1.4117e-02, -1.0517e-02),
           (1.0517e-02, -4.252e-03, 6.1597e-02))
GAZ_INERTIA = ((7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03),
               (7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02),
               (3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02),
               (2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02),
               (3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03),
               (1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03),
               (1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03))
#: Franka's description of the hand: 0.73 kg at (-0.01, 0, 0.03) m in the flange frame,
#: principal inertia diag(1.0, 2.5, 1.7) g m^2; two 15 g fingers 58.4 mm above the flange.
HAND_MASS, HAND_COM, HAND_I = 0.73, (-0.01, 0.0, 0.03), (1.0e-3, 2.5e-3, 1.7e-3)
FINGER_MASS, FINGER_Z, FINGER_I = 0.015, 0.0584, (2.375e-6, 2.375e-6, 7.5e-7)
ARMATURE = 0.1             # kg m^2, added to every arm joint by the scene
GRAVITY = 9.81


def dh(a, d, alpha, theta):
    """Homogeneous transform of one modified-DH row: Rot_x(alpha) Trans_x(a) Rot_z(theta) Trans_z(d)."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0, a],
                     [st * ca, ct * ca, -sa, -d * sa],
                     [st * sa, ct * sa, ca, d * ca],
                     [0, 0, 0, 1.0]])


def link_frames(q):
    """World transforms of link frames 1..7 and the flange for joint angles ``q``."""
    T, out = np.eye(4), []
    for i in range(8):
        T = T @ dh(FRANKA_A[i], FRANKA_D[i], FRANKA_ALPHA[i], q[i] if i < 7 else 0.0)
        out.append(T.copy())
    return out


def inertia_matrix(xx, xy, xz, yy, yz, zz):
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def reference_bodies(q):
    """(mass, world com, world inertia about com, index of the last joint that moves it)."""
    F = link_frames(q)
    bodies = []
    for i in range(7):
        R, p = F[i][:3, :3], F[i][:3, 3]
        bodies.append((GAZ_MASS[i], p + R @ np.array(GAZ_COM[i]),
                       R @ inertia_matrix(*GAZ_INERTIA[i]) @ R.T, i))
    R, p = F[7][:3, :3], F[7][:3, 3]
    bodies.append((HAND_MASS, p + R @ np.array(HAND_COM), R @ np.diag(HAND_I) @ R.T, 6))
    for _ in range(2):      # fingers closed: both at the hand's centre line
        bodies.append((FINGER_MASS, p + R @ np.array([0, 0, FINGER_Z]), R @ np.diag(FINGER_I) @ R.T, 6))
    return F, bodies


def reference_mass_matrix_and_gravity(q):
    """M(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i (+ armature) and g(q) = dU/dq, from scratch."""
    F, bodies = reference_bodies(q)
    axes = [F[j][:3, 2] for j in range(7)]
    origins = [F[j][:3, 3] for j in range(7)]
    M, g = np.diag(np.full(7, ARMATURE)), np.zeros(7)
    for m, c, I, last in bodies:
        Jv, Jw = np.zeros((3, 7)), np.zeros((3, 7))
        for j in range(last + 1):
            Jv[:, j] = np.cross(axes[j], c - origins[j])
            Jw[:, j] = axes[j]
        M += m * Jv.T @ Jv + Jw.T @ I @ Jw
        g += m * GRAVITY * Jv[2]
    return M, g


@pytest.fixture(scope="module")
def model():
    m = build_spec().compile()
    m.opt.gravity[:] = (0, 0, -GRAVITY)
    return m


def _arm(m):
    j = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ARM_JOINTS]
    return [int(m.jnt_qposadr[k]) for k in j], [int(m.jnt_dofadr[k]) for k in j]


def _random_q(n, seed=0):
    return np.random.default_rng(seed).uniform(FRANKA_Q_MIN, FRANKA_Q_MAX, size=(n, 7))


def test_zero_pose_flange_by_hand(model):
    """At q = 0 the arm stands straight up, the flange pointing down at x = a_4 + a_5 + a_7 = 0.088 m,
    z = d_1 + d_3 + d_5 - d_F = 0.926 m (worked out by hand from Franka's table)."""
    d = mujoco.MjData(model)
    qadr, _ = _arm(model)
    d.qpos[qadr] = 0.0
    mujoco.mj_kinematics(model, d)
    flange = d.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "arm/wrist_site")]
    np.testing.assert_allclose(flange, [0.088, 0.0, 0.926], atol=1e-12)
    tcp = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "hand/TCP")
    np.testing.assert_allclose(d.site_xpos[tcp], [0.088, 0.0, 0.926 - HAND_TCP], atol=1e-12)
    # pointing down: the TCP's z axis is world -z
    np.testing.assert_allclose(d.site_xmat[tcp].reshape(3, 3)[:, 2], [0, 0, -1], atol=1e-12)


def test_forward_kinematics_matches_franka_dh(model):
    d = mujoco.MjData(model)
    qadr, _ = _arm(model)
    tcp = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "hand/TCP")
    flange = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "arm/wrist_site")
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "hand_cam")
    worst_p = worst_r = 0.0
    for q in _random_q(300):
        d.qpos[qadr] = q
        mujoco.mj_kinematics(model, d)
        mujoco.mj_camlight(model, d)
        T = link_frames(q)[7]
        T_tcp = T @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, HAND_TCP], [0, 0, 0, 1.0]])
        worst_p = max(worst_p, np.abs(d.site_xpos[flange] - T[:3, 3]).max(),
                      np.abs(d.site_xpos[tcp] - T_tcp[:3, 3]).max())
        worst_r = max(worst_r, np.abs(d.site_xmat[tcp].reshape(3, 3) - T_tcp[:3, :3]).max())
        # the in-hand camera rides on the hand: fixed pose in the TCP frame
        rel = T_tcp[:3, :3].T @ (d.cam_xpos[cam] - T_tcp[:3, 3])
        np.testing.assert_allclose(rel, [-0.06, 0.0, 0.03 - HAND_TCP], atol=1e-9)
    assert worst_p < 1e-9 and worst_r < 1e-9, (worst_p, worst_r)


def test_joint_limits_are_frankas(model):
    jnt = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ARM_JOINTS]
    lo, hi = model.jnt_range[jnt, 0], model.jnt_range[jnt, 1]
    assert np.all(model.jnt_limited[jnt])
    # at most 0.3 mrad inside the published range, never outside it
    assert np.all(lo >= FRANKA_Q_MIN) and np.all(lo - FRANKA_Q_MIN <= 3e-4 + 1e-12), lo
    assert np.all(hi <= FRANKA_Q_MAX) and np.all(FRANKA_Q_MAX - hi <= 3e-4 + 1e-12), hi
    assert tuple(map(tuple, np.c_[lo, hi])) == PANDA_JOINT_LIMITS      # the scenarios' copy agrees
    for name in ("hand/panda_finger_joint1", "hand/panda_finger_joint2"):   # 0..40 mm each
        np.testing.assert_allclose(model.jnt_range[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)],
                                   [0.0, 0.04])


def test_masses_are_gaz_and_frankas_hand(model):
    B = mujoco.mjtObj.mjOBJ_BODY
    for i, m in enumerate(GAZ_MASS, start=1):
        assert model.body_mass[mujoco.mj_name2id(model, B, f"arm/panda_link{i}")] == pytest.approx(m, abs=1e-12)
    below_wrist = sum(model.body_mass[mujoco.mj_name2id(model, B, n)]
                      for n in ("hand/panda_hand", "hand/panda_leftfinger", "hand/panda_rightfinger"))
    assert below_wrist == pytest.approx(HAND_MASS + 2 * FINGER_MASS, abs=1e-12)
    moving = sum(model.body_mass[i] for i in range(model.nbody)
                 if mujoco.mj_id2name(model, B, i).startswith(("arm/panda_link", "hand/"))
                 and mujoco.mj_id2name(model, B, i) != "arm/panda_link0")
    assert moving == pytest.approx(sum(GAZ_MASS) + HAND_MASS + 2 * FINGER_MASS, abs=1e-9)


def test_mass_matrix_and_gravity_match_newton_euler_reference(model):
    """Catches a wrong inertia order or frame, a misplaced centre of mass, a missing body."""
    d = mujoco.MjData(model)
    qadr, dadr = _arm(model)
    full = np.zeros((model.nv, model.nv))
    for q in _random_q(40, seed=1):
        d.qpos[:] = model.qpos0
        d.qpos[qadr] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(model, d)
        mujoco.mj_fullM(model, d, full)
        M_ref, g_ref = reference_mass_matrix_and_gravity(q)
        np.testing.assert_allclose(full[np.ix_(dadr, dadr)], M_ref, rtol=0, atol=1e-9)
        np.testing.assert_allclose(d.qfrc_bias[dadr], g_ref, rtol=0, atol=1e-9)


def test_joint_friction_is_gaz(model):
    _, dadr = _arm(model)
    fv = (0.0665, 0.1987, 0.0399, 0.2257, 0.1023, -0.0132, 0.0638)
    fc = (0.2450, 0.1523, 0.1827, 0.3591, 0.2669, 0.1658, 0.2109)
    np.testing.assert_allclose(model.dof_frictionloss[dadr], fc, atol=1e-12)
    # damping is the viscous coefficient, joint 6's negative identified value raised to 0.01
    np.testing.assert_allclose(model.dof_damping[dadr], np.maximum(fv, 0.01), atol=1e-12)


def test_robot_shapes_collide_only_with_the_world(model):
    """Robot primitives (no meshes) touch world geoms, never each other; the finger pads grip."""
    B, G = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_GEOM
    assert model.nmesh == 0
    robot = [i for i in range(model.ngeom)
             if mujoco.mj_id2name(model, B, model.geom_bodyid[i]).startswith(("arm/", "hand/"))]
    colliding = [i for i in robot if model.geom_contype[i] or model.geom_conaffinity[i]]
    assert len(colliding) >= 2 * 8                  # every link, the hand and both pads
    for i in colliding:
        for k in colliding:
            assert not (model.geom_contype[i] & model.geom_conaffinity[k])
    pads = [mujoco.mj_name2id(model, G, f"hand/panda_{s}finger_collision") for s in ("left", "right")]
    assert all(model.geom_friction[p][0] == 1.5 and model.geom_condim[p] == 4 for p in pads)
    assert all(mujoco.mj_id2name(model, G, i).endswith("_visual") for i in set(robot) - set(colliding))


# ------------------------------------------------------------------ the wheel, installed
def _run(cmd, cwd, env, timeout):
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"{' '.join(map(str, cmd))} failed ({p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    return p.stdout


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_runs_the_demo_from_any_directory(tmp_path):
    t0 = time.perf_counter()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env.update(MUJOCO_GL=env.get("MUJOCO_GL", "egl"), PIP_DISABLE_PIP_VERSION_CHECK="1",
               MPLBACKEND="Agg")
    # build from a copy of exactly what the wheel is made of (no stray build files in the checkout)
    src = tmp_path / "src"
    src.mkdir()
    shutil.copytree(ROOT / "aicon_lite", src / "aicon_lite", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    for f in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / f, src / f)
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)], tmp_path, env, 600)
    wheels = list(dist.glob("aicon_lite-*.whl"))
    assert len(wheels) == 1, wheels
    import zipfile

    names = zipfile.ZipFile(wheels[0]).namelist()
    assert "aicon_lite/data/drawer/uncertain.json" in names and "aicon_lite/data/blocksworld/paper_set.json" in names
    assert not [n for n in names if n.endswith((".obj", ".stl", ".STL", ".png", ".xml"))], "no asset files"
    t_build = time.perf_counter() - t0

    # a fresh environment: the interpreter's own site-packages only, nothing of the developer's venv
    venv_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True, system_site_packages=False).create(venv_dir)
    py = venv_dir / "bin" / "python"
    # binary wheels only where there are any; no byte-compiling (halves the install time)
    _run([py, "-m", "pip", "install", "-q", "--prefer-binary", "--no-compile", str(wheels[0])], tmp_path, env, 900)
    t_install = time.perf_counter() - t0 - t_build

    work = tmp_path / "anywhere"
    work.mkdir()
    probe = ("import aicon_lite;"
             "from aicon_lite.drawer.scenario import load_scenario;"
             "print(aicon_lite.__file__); print(load_scenario('uncertain').name);"
             "print(sorted(p.name for p in (aicon_lite.DATA_DIR / 'blocksworld').iterdir()));"
             "\ntry:\n    aicon_lite.results_dir('drawer', 'eval')\nexcept FileNotFoundError as e:\n    print('ERR', e)")
    out = _run([py, "-c", probe], work, env, 120).splitlines()
    assert out[0].startswith(str(venv_dir)), f"imported {out[0]}, not the installed wheel"
    assert out[1] == "uncertain"
    assert "paper_set.json" in out[2]
    assert out[3].startswith("ERR") and "checkout" in out[3], out[3]

    demo = _run([venv_dir / "bin" / "aicon-lite", "demo", "--fast"], work, env, 900)
    t_demo = time.perf_counter() - t0 - t_build - t_install
    for f in ("toy_network.png", "blocksworld_paths.png", "drawer_network.png", "drawer_aicon.mp4"):
        p = work / "out" / "demo" / f
        assert p.exists() and p.stat().st_size > 1000, f"demo did not write {p}"
    assert "drawer AICON demo" in demo and "path timeline" in demo, demo[-2000:]
    print(f"wheel: build {t_build:.0f} s, install {t_install:.0f} s, demo {t_demo:.0f} s")
