"""Tests of the MuJoCo drawer world: headless (the package sets MUJOCO_GL=egl), < 2 min on 2 cores."""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

import jax.numpy as jnp  # noqa: E402

from aicon_lite.drawer.aicon import adapters as A  # noqa: E402
from aicon_lite.drawer.aicon import geometry as G  # noqa: E402
from aicon_lite.drawer.draw import draw  # noqa: E402
from aicon_lite.drawer.env import DrawerEnv  # noqa: E402
from aicon_lite.drawer.observation import Info, Observation  # noqa: E402
from aicon_lite.drawer.perception import angle_between, detect_handle  # noqa: E402
from aicon_lite.drawer.scenario import DATA_DIR, Disturbance, Scenario, load_scenario  # noqa: E402
from aicon_lite.drawer.scene import HANDLE_HALF_LENGTH, HANDLE_RADIUS  # noqa: E402
from aicon_lite.drawer.scripted import OpenerState, opener_policy, run_scripted  # noqa: E402

#: Stated bounds of the detector's bearing error on unoccluded, fully visible handles seen
#: up to ~50 deg off the drawer normal.  Perspective makes the mask centroid differ from the
#: projected bar centre, most at close range: measured over 450 poses, median 0.45 deg,
#: max 2.9 deg from >= 0.3 m and 6.4 deg from 0.2-0.3 m.
BEARING_BOUND_DEG = 3.5            # camera >= 0.3 m from the handle
BEARING_BOUND_CLOSE_DEG = 7.0      # camera 0.2-0.3 m from the handle


@pytest.fixture(scope="module")
def env():
    e = DrawerEnv(Scenario())
    yield e
    e.close()


# ------------------------------------------------------------------ scenarios
def test_example_scenarios_load_and_round_trip(tmp_path):
    names = sorted(p.stem for p in DATA_DIR.glob("*.json"))
    assert {"default", "nominal", "uncertain", "light", "heavy", "start-left", "start-right", "start-up",
            "task-open10", "task-open30", "task-close", "workspace", "workspace-uncertain",
            "workspace-disturbed"} <= set(names)
    for n in names:
        sc = load_scenario(n)
        p = tmp_path / f"{n}.json"
        sc.to_json(p)
        assert Scenario.from_json(p) == sc
    assert load_scenario("default") == Scenario()


@pytest.mark.parametrize("change, field", [
    ({"colour": 1}, "colour"),
    ({"noise": {"pixel_sd": 1.0}}, "noise.pixel_sd"),
    ({"handle_height": 0.3}, "handle_height"),
    ({"handle_height": 1.2}, "handle_height"),
    ({"drawer_travel": -0.1}, "drawer_travel"),
    ({"drawer_damping": float("nan")}, "drawer_damping"),
    ({"cabinet_pos": [2.0, 0.0]}, "cabinet_pos"),
    ({"robot_q0": [0, 0, 0, 0.5, 0, 1, 0]}, "robot_q0[3]"),
    ({"prior": {"handle_cov": [[1, 2, 0], [2, 1, 0], [0, 0, 1]]}}, "prior.handle_cov"),
    ({"disturbances": [{"kind": "earthquake"}]}, "disturbances[0].kind"),
    ({"disturbances": [{"kind": "light", "when": 1}]}, "disturbances[0].when"),
    ({"camera_width": 12.5}, "camera_width"),
    ({"drawer_q0": 0.32}, "drawer_q0"),
    ({"drawer_q0": -0.01}, "drawer_q0"),
    ({"handle_height": "high"}, "handle_height"),
    ({"target": 0.34}, "target"),
    ({"perception": "depth"}, "perception"),
    ({"randomize": {"cabinet_xy": [0.1, 0.1]}}, "randomize.cabinet_xy"),
    ({"randomize": {"handle_height": [0.8, 0.7]}}, "randomize.handle_height"),
    ({"randomize": {"handle_height": [0.6, 0.8]}}, "randomize.handle_height"),
    ({"randomize": {"drawer_damping": [5.0]}}, "randomize.drawer_damping"),
    ({"randomize": {"prior_offset": "random"}}, "randomize.prior_offset"),
    ({"randomize": {"light": {"share": 1.5}}}, "randomize.light.share"),
    ({"randomize": {"heavy": {"push": [1, 2]}}}, "randomize.heavy.push"),
    ({"randomize": {"cabinet_y": [-0.6, 0.6]}}, "cabinet_pos"),
])
def test_bad_scenarios_name_the_field(change, field):
    d = Scenario().to_dict()
    d.update(change)
    with pytest.raises(ValueError) as e:
        Scenario.from_dict(d)
    assert str(e.value).startswith(field), str(e.value)


def test_nan_in_json_text_is_rejected():
    text = Scenario().to_json().replace('"drawer_damping": 10.0', '"drawer_damping": NaN')
    with pytest.raises(ValueError, match="NaN"):
        Scenario.from_json(text)


def test_sampling_is_seeded_and_varies():
    sc = load_scenario("nominal")
    assert draw(sc, 3) == draw(sc, 3)
    worlds = {draw(sc, s) for s in range(10)}
    assert len(worlds) == 10
    for w in worlds:
        assert w.concrete and abs(np.linalg.norm(w.drawer_axis) - 1) < 1e-9


def test_handle_height_moves_the_drawer_without_a_new_model(env):
    model = env.model
    for h in (0.67, 0.86, 0.70):
        obs, info = env.reset(0, Scenario(handle_height=h))
        assert env.model is model                     # same compiled model, drawer moved
        assert abs(info.handle_pos[2] - h) < 1e-9
        for _ in range(3):
            obs, info = env.step(np.zeros(6), 0.0)
        assert abs(info.handle_pos[2] - h) < 1e-6 and abs(info.drawer_q) < 1e-4


def test_bearing_perception_reports_no_bar_end(env):
    """The paper's sensing: the centroid's bearing and the border flag, never the visible end."""
    _, info = env.reset(0)
    hp, bar = info.handle_pos, np.cross(info.drawer_axis, [0.0, 0.0, 1.0])
    rng = np.random.default_rng(4)
    ends = 0
    for _ in range(40):
        pos = hp + info.drawer_axis * rng.uniform(0.06, 0.2) + bar * rng.choice([-1, 1]) * rng.uniform(0.03, 0.08)
        img, _, _ = env.render_probe(pos, _look(pos, hp + rng.normal(0, 0.02, 3), 0.0))
        seg, bea = detect_handle(img, env.camera), detect_handle(img, env.camera, mode="bearing")
        assert (seg.detected, seg.pixel, seg.ray, seg.area, seg.truncated) == \
            (bea.detected, bea.pixel, bea.ray, bea.area, bea.truncated)
        assert bea.end_ray is None and bea.end_side == 0
        ends += seg.end_ray is not None
    assert ends > 5                                   # the segment mode did see ends on these views
    sc = Scenario(perception="bearing")
    e = DrawerEnv(sc)
    obs, _ = e.reset(0)
    cut = False
    for _ in range(40):                               # approach until the bar is cut by the image side
        obs, info = e.step([0.25, 0, -0.01, 0, 0, 0], 0.0)
        assert obs.detection.end_ray is None and obs.detection.end_side == 0
        cut |= bool(obs.detection.detected and obs.detection.truncated)
    e.close()
    assert cut


# ------------------------------------------------------------------ structure
def test_observation_has_no_ground_truth(env):
    obs, info = env.reset(0)
    assert isinstance(obs, Observation) and isinstance(info, Info)
    obs_fields = {f.name for f in dataclasses.fields(Observation)}
    truth = {"handle_pos", "handle_rot", "drawer_q", "drawer_axis", "cabinet_pos", "grasped",
             "handle_pixel", "handle_visible", "contacts", "handle_closed_pos"}
    assert not obs_fields & truth
    with pytest.raises(dataclasses.FrozenInstanceError):
        obs.t = 1.0
    with pytest.raises(ValueError):
        obs.image[0, 0, 0] = 1          # read-only arrays
    assert obs.image.shape == (96, 128, 3) and obs.image.dtype == np.uint8
    with pytest.raises(ValueError):
        env.step([np.nan, 0, 0, 0, 0, 0], 0.0)


def test_same_seed_same_observations():
    sc = load_scenario("uncertain")        # noise on: the noise must be seeded too
    runs = []
    for seed in (5, 5, 6):
        e = DrawerEnv(sc)
        obs, _ = e.reset(seed)
        seq = [obs]
        for k in range(12):
            obs, _ = e.step([0.03, 0.02 * math.sin(k), 0, 0, 0, 0.1], -0.5)
            seq.append(obs)
        runs.append(seq)
        e.close()
    for a, b in zip(runs[0], runs[1]):
        assert np.array_equal(a.image, b.image) and np.array_equal(a.ft, b.ft)
        assert np.array_equal(a.ee_pos, b.ee_pos) and a.detection == b.detection
    assert not all(np.array_equal(a.ft, c.ft) for a, c in zip(runs[0], runs[2]))


# ------------------------------------------------------------------ control
def test_twist_tracking_within_millimetres(env):
    obs0, _ = env.reset(0)
    v = np.array([0.05, -0.04, 0.03])
    w = np.array([0.0, 0.0, 0.15])
    n = int(round(1.0 / env.dt))
    for _ in range(n):
        obs, _ = env.step(np.concatenate([v, w]), 0.0)
    moved = obs.ee_pos - obs0.ee_pos
    assert np.linalg.norm(moved - v * n * env.dt) < 0.004, moved
    R_rel = obs.ee_rot @ obs0.ee_rot.T
    ang = math.acos(np.clip((np.trace(R_rel) - 1) / 2, -1, 1))
    assert abs(ang - 0.15 * n * env.dt) < 0.01
    # and it stops when told to
    for _ in range(5):
        obs1, _ = env.step(np.zeros(6), 0.0)
    obs2, _ = env.step(np.zeros(6), 0.0)
    assert np.linalg.norm(obs2.ee_pos - obs1.ee_pos) < 5e-4


def test_joint_limits_never_violated(env):
    """Drive joints 4, 6, 7 into their limits (wrist spin, pitch, stretching up)."""
    _, info = env.reset(0)
    lo, hi = env.q_lo, env.q_hi
    pushes = [[0, 0, 0, -1.5, 0, 0], [0, 0, 0, 1.5, 0, 0], [0, 0, 0, 0, -1.5, 0],
              [0, 0, 0, 0, 1.5, 0], [0, 0, 0.5, 0, 0, 0], [0, 0, 0.5, 0, 0, 0], [0.5, 0, 0, 0, 0, 0]]
    closest = np.inf
    touched = False
    for a in pushes:
        for _ in range(40):
            obs, info = env.step(a, 0.0)
            # the joint targets the controller sends never leave the limits (minus a margin)
            assert np.all(env._q_des >= lo + 0.029) and np.all(env._q_des <= hi - 0.029)
            # the joints themselves stay inside; pressed against their stop by a contact
            # (here: link 6 on the cabinet) MuJoCo's soft stop may yield by ~1.5 mrad, also
            # in the tick after (the arm bounces off: no contact at the tick's end, the joint
            # still on its stop)
            tol = 2e-3 if (info.contacts or touched) else 0.0
            touched = bool(info.contacts)
            assert np.all(info.joint_pos >= lo - tol) and np.all(info.joint_pos <= hi + tol), info.joint_pos
            assert np.all(np.isfinite(obs.ee_pos))
            closest = min(closest, float(np.min(np.minimum(hi - info.joint_pos, info.joint_pos - lo))))
    assert closest < 0.05          # the test really reached the limits


def test_dls_damping_grows_only_near_a_singularity():
    from aicon_lite.drawer.kinematics import dls_velocity
    rng = np.random.default_rng(0)
    U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    V, _ = np.linalg.qr(rng.normal(size=(7, 7)))
    v = rng.normal(size=6)
    for s_min in (0.2, 0.05, 0.01, 0.001):
        J = U @ np.diag([2.0, 1.7, 1.3, 0.3, 0.2, s_min]) @ V[:6]
        plain = dls_velocity(J, v, 0.01)
        robust = dls_velocity(J, v, 0.01, sigma_eps=0.04, damping_max=0.08)
        if s_min >= 0.04:       # away from the singularity: the plain DLS step, exactly
            np.testing.assert_allclose(robust, plain, rtol=1e-12)
        else:                   # near it: the near-singular direction's gain is bounded
            gain = abs(V[5] @ robust) / abs(U[:, 5] @ v)
            lam2 = 0.01 ** 2 + 0.08 ** 2 * (1 - (s_min / 0.04) ** 2)
            np.testing.assert_allclose(gain, s_min / (s_min ** 2 + lam2), rtol=1e-6)
            assert gain < 0.5 / 0.01 and np.linalg.norm(robust) < np.linalg.norm(plain)


def test_a_twist_through_the_shoulder_singularity_does_not_spin_the_arm():
    """Joint 2 near 0 aligns joints 1 and 3 (Panda numbering; q[0], q[2] here). A start-right
    reach passed this pose; a fixed lambda = 0.01 then spun q[0] and q[2] by 0.5 rad in
    opposite directions within 0.4 s (and on into their limits)."""
    q0 = (0.86, -0.09, -0.9, -1.87, -0.14, 3.39, -1.5)
    e = DrawerEnv(Scenario(robot_q0=q0))
    obs, info = e.reset(0)
    a = np.array([0.043, 0.041, -0.004, 0.02, 0.133, 0.066])
    p0 = obs.ee_pos.copy()
    for _ in range(10):
        obs, info = e.step(a, 0.0)
    e.close()
    spin = np.abs(info.joint_pos - np.asarray(q0))[[0, 2]]
    assert np.all(spin < 0.25), spin
    assert np.linalg.norm(obs.ee_pos - p0) > 0.5 * np.linalg.norm(a[:3]) * 0.4   # and it still moves


# ------------------------------------------------------------------ force-torque
def _grasp(env, seed=0, scenario=None):
    obs, info = env.reset(seed, scenario)
    s = OpenerState()
    for _ in range(400):
        a, h, s = opener_policy(s, obs, info)
        if s.phase == "pull":
            return obs, info
        assert s.phase != "failed", s.reason
        obs, info = env.step(a, h)
    raise AssertionError("no grasp")


def test_ft_reads_hand_weight_and_flips_sign_push_vs_pull(env):
    obs, _ = env.reset(0)
    for _ in range(5):
        obs, _ = env.step(np.zeros(6), 0.0)
    bias = obs.ft_world()[:3]
    assert 7.0 < -bias[2] < 8.0 and np.linalg.norm(bias[:2]) < 0.2     # hand weight, down
    obs, info = _grasp(env)
    axis = info.drawer_axis
    along = {}
    for name, sign in (("pull", 1.0), ("push", -1.0)):
        vals = []
        for k in range(12):
            obs, info = env.step(np.concatenate([sign * 0.08 * axis, np.zeros(3)]), -3.0)
            if k >= 4:
                vals.append((obs.ft_world()[:3] - bias) @ axis)
        along[name] = float(np.mean(vals))
    # pulling: the drawer's damping + friction pull the hand back into the cabinet
    assert along["pull"] < -1.5 and along["push"] > 1.5, along
    # averaging: obs.ft is the mean of all substep samples (noise-free scenario)
    samples = env.last_ft_samples
    assert samples.shape == (env.n_substeps, 6)
    np.testing.assert_allclose(obs.ft, samples.mean(axis=0), atol=1e-12)


# ------------------------------------------------------------------ perception
def _look(pos, target, roll):
    z = target - pos
    z /= np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    c, s = math.cos(roll), math.sin(roll)
    return R @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _random_views(hp, n, dist, az, el, roll, seed=1):
    """``n`` camera poses ``(distance, pos, R)`` around the handle at ``hp``: distance, azimuth, elevation and
    roll drawn uniformly from the given ranges, looking at a point 10 cm (std) around the handle."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        d, a, e = rng.uniform(*dist), rng.uniform(*az), rng.uniform(*el)
        pos = hp + d * np.array([-math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        yield d, pos, _look(pos, hp + rng.normal(0, 0.1, 3), rng.uniform(*roll))


def test_detector_matches_ground_truth_projection(env):
    _, info = env.reset(0)
    cam, hp, hR = env.camera, info.handle_pos, info.handle_rot
    ends = [hp + hR[:, 1] * s * (HANDLE_HALF_LENGTH + HANDLE_RADIUS) + hR @ np.array(o)
            for s in (-1, 1) for o in [(0, 0, HANDLE_RADIUS), (0, 0, -HANDLE_RADIUS)]]
    along = [hp + hR[:, 1] * t + hR @ np.array(o) for t in np.linspace(-0.085, 0.085, 35)
             for o in [(0, 0, 0.012), (0, 0, -0.012), (0.012, 0, 0), (-0.012, 0, 0)]]
    errors, out_of_view = [], 0
    for d, pos, R in _random_views(hp, 150, (0.2, 0.8), (-0.9, 0.9), (-0.6, 0.7), (-0.5, 0.5)):
        img, pix, visible = env.render_probe(pos, R)
        det = detect_handle(img, cam)
        fully_in = all(cam.in_image(cam.project(R.T @ (e - pos)), 1.0) for e in ends)
        if visible and fully_in:
            assert det.detected and det.area > 0
            errors.append((d, math.degrees(angle_between(det.ray, R.T @ (hp - pos)))))
            assert abs(np.linalg.norm(det.ray) - 1) < 1e-9
        elif not any(cam.in_image(cam.project(R.T @ (p - pos)), -1.0) for p in along):
            out_of_view += 1                     # no part of the bar can be in the image
            assert not det.detected and det.ray is None and det.pixel is None
    assert len(errors) > 60 and out_of_view > 5
    far = [e for d, e in errors if d >= 0.3]
    close = [e for d, e in errors if d < 0.3]
    assert max(far) < BEARING_BOUND_DEG and max(close, default=0) < BEARING_BOUND_CLOSE_DEG
    assert float(np.median(far + close)) < 1.0


def _segment_model(env, hp, axis, pos, R):
    """The network's view of the bar (:func:`aicon_lite.drawer.aicon.geometry.segment_view`) from a probe camera,
    in pixels: (centroid, visible share, end a, end b, depth of the bar centre)."""
    cam = env.camera  # the probe camera is the EE: calibration with the camera at the TCP, start orientation R
    ident = dataclasses.replace(cam, ee_to_cam_pos=(0.0, 0.0, 0.0), ee_to_cam_rot=tuple(map(tuple, np.eye(3))))
    calib = jnp.asarray(A.calib_vector(R, ident))
    x_ee = jnp.asarray(np.concatenate([pos, np.zeros(3)]), jnp.float32)
    c, share, a, b = G.segment_view(jnp.asarray(hp, jnp.float32), jnp.asarray(axis, jnp.float32), x_ee, calib,
                                    HANDLE_HALF_LENGTH, HANDLE_RADIUS)
    px = lambda n: np.array([cam.fx * float(n[0]) + cam.cx, cam.fy * float(n[1]) + cam.cy])  # noqa: E731
    return px(c), float(share), px(a), px(b), float((R.T @ (hp - pos))[2])


def test_the_networks_bar_view_matches_the_detector_on_rendered_views(env):
    """The camera model of the handle estimator against the detector on rendered probe views.

    The mask centroid of a bar wholly in view, 0.2-0.6 m away and up to ~45 deg off the
    drawer normal, is the model's centroid (the inverse-depth weighted centre of the
    visible bar) within about half a pixel rms, closer from further away (measured: 0.9 /
    0.4 / 0.3 px rms at 0.2-0.3 / 0.3-0.45 / 0.45-0.6 m); a bar cut by the image border is
    the centroid of its visible part within a few pixels. Close up, with the bar cut by one
    side, the detector's visible end is the model's end point plus the cap radius along
    the bar, as the estimator measures it (the cap's apparent size taken at the bar
    centre's depth: measured median 1.6 px, max 6.5 px over these views).
    """
    _, info = env.reset(0)
    cam, hp, axis = env.camera, info.handle_pos, info.drawer_axis
    full, cut = [], []
    for d, pos, R in _random_views(hp, 150, (0.2, 0.6), (-0.8, 0.8), (-0.5, 0.6), (-0.3, 0.3)):
        img, _, visible = env.render_probe(pos, R)
        det = detect_handle(img, cam)
        if not (det.detected and visible):
            continue
        c, share, *_ = _segment_model(env, hp, axis, pos, R)
        err = float(np.linalg.norm(np.asarray(det.pixel) - c))
        if det.truncated:
            cut.append(err)
        else:
            assert share > 0.999                      # the model agrees that the whole bar is in view
            full.append((d, err))
    d, e = np.array(full).T
    assert len(e) > 80 and len(cut) > 5
    assert np.sqrt(np.mean(e ** 2)) < 0.6 and e.max() < 2.0
    assert np.sqrt(np.mean(e[d >= 0.45] ** 2)) < 0.4
    assert np.sqrt(np.mean(np.square(cut))) < 3.0 and max(cut) < 5.0

    bar = np.cross(axis, [0.0, 0.0, 1.0])
    bar /= np.linalg.norm(bar)
    rng = np.random.default_rng(3)
    ends, sides = [], set()
    for _ in range(120):
        dist, side = rng.uniform(0.06, 0.2), rng.choice([-1.0, 1.0])
        pos = hp + axis * dist + bar * side * rng.uniform(0.03, 0.08) + rng.normal(0, 0.01, 3)
        R = _look(pos, hp + bar * side * rng.uniform(0.0, 0.05) + rng.normal(0, 0.005, 3), rng.uniform(-0.1, 0.1))
        img, _, _ = env.render_probe(pos, R)
        det = detect_handle(img, cam)
        if not det.detected or det.end_side == 0:
            continue
        assert det.truncated and det.end_ray is not None
        _, _, a, b, depth = _segment_model(env, hp, axis, pos, R)
        end = a if (a[0] - b[0]) * det.end_side > 0 else b
        u = (b - a) / np.linalg.norm(b - a) * np.sign(b[0] - a[0])
        end = end + det.end_side * HANDLE_RADIUS / depth * cam.fx * u
        ends.append(float(np.linalg.norm(end - cam.project(np.asarray(det.end_ray)))))
        sides.add(det.end_side)
    assert len(ends) > 30 and sides == {-1, 1}
    assert float(np.median(ends)) < 2.0 and max(ends) < 8.0


def test_detector_not_detected_when_occluded_or_looking_away(env):
    _, info = env.reset(0)
    hp = info.handle_pos
    # from behind the cabinet, looking at the handle through the carcass: in the image, but hidden
    pos = hp + np.array([0.9, 0.05, 0.02])
    img, pix, visible = env.render_probe(pos, _look(pos, hp, 0.0))
    assert env.camera.in_image(pix) and not visible
    det = detect_handle(img, env.camera)
    assert not det.detected and det.ray is None
    # looking away from the cabinet
    pos = hp - np.array([0.4, 0, 0])
    img, pix, visible = env.render_probe(pos, _look(pos, pos - np.array([1.0, 0.2, 0]), 0.0))
    assert not visible and not detect_handle(img, env.camera).detected


def test_in_hand_camera_detection_agrees_with_info(env):
    obs, info = env.reset(0)
    assert info.handle_visible and obs.detection.detected
    assert np.linalg.norm(np.asarray(obs.detection.pixel) - info.handle_pixel) < 1.5
    # the camera pose follows from the EE pose and the fixed EE->camera transform
    pc, Rc = obs.camera_pose()
    uv = obs.camera.project(Rc.T @ (info.handle_pos - pc))
    np.testing.assert_allclose(uv, info.handle_pixel, atol=1e-6)
    # turning the hand away loses the handle, and the detector says so
    for _ in range(30):
        obs, info = env.step([0, 0, 0, 0, 0, 1.2], 0.0)
    assert not info.handle_visible and not obs.detection.detected and obs.detection.ray is None


def test_a_drawer_can_start_open_and_stays_there(env):
    sc = Scenario(drawer_q0=0.2)
    obs, info = env.reset(0, sc)
    assert abs(info.drawer_q - 0.2) < 1e-9
    np.testing.assert_allclose(info.handle_pos, info.handle_closed_pos + 0.2 * info.drawer_axis, atol=1e-9)
    for _ in range(10):
        obs, info = env.step(np.zeros(6), 0.0)
    assert abs(info.drawer_q - 0.2) < 1e-3      # friction holds it
    env.reset(0, Scenario())


# ------------------------------------------------------------------ scripted opener
def test_scripted_opener_default(env):
    r = run_scripted(env, 0, Scenario())
    assert r.success, r.reason
    assert abs(r.drawer_q - 0.20) <= 0.02


def test_scripted_opener_randomized_seeds(env):
    sc = load_scenario("nominal")
    results = [run_scripted(env, seed, sc) for seed in range(8)]
    failures = [(s, r.reason) for s, r in enumerate(results) if not r.success]
    assert not failures, failures
    assert len({draw(sc, s).cabinet_pos for s in range(8)}) == 8


@pytest.mark.parametrize("task", ["task-open30", "task-close"])
def test_scripted_opener_reaches_other_targets(env, task):
    sc = load_scenario(task)
    for seed in range(2):
        r = run_scripted(env, seed, sc)
        assert r.success, r.reason
        assert abs(r.drawer_q - sc.target) <= 0.02


def test_heavy_disturbance_takes_the_drawer_away(env):
    sc = load_scenario("heavy")
    obs, info = _grasp(env, 2, sc)
    seen_heavy, q_max = False, 0.0
    a_pull = np.concatenate([0.1 * info.drawer_axis, np.zeros(3)])
    for _ in range(80):
        obs, info = env.step(a_pull if not seen_heavy else np.zeros(6), 0.0 if seen_heavy else -3.0)
        q_max = max(q_max, info.drawer_q)
        seen_heavy |= info.disturbance == "heavy"
    assert seen_heavy and q_max >= 0.05
    assert info.drawer_q < 0.02 and not info.grasped and obs.hand_state > 0.8
    # the scripted opener recovers by re-grasping
    r = run_scripted(env, 2, sc)
    assert r.success, r.reason
    assert [p for p, _ in r.phases].count("grasp") >= 2


def test_light_disturbance_moves_the_cabinet(env):
    d = Disturbance(kind="light", t=0.2, shift=(0.02, -0.03), rotate_deg=4.0, duration=0.4)
    sc = Scenario(disturbances=(d,))
    _, info0 = env.reset(0, sc)
    for _ in range(int(1.0 / env.dt)):
        _, info = env.step(np.zeros(6), 0.0)
    np.testing.assert_allclose(info.cabinet_pos[:2] - info0.cabinet_pos[:2], d.shift, atol=1e-9)
    assert abs(math.degrees(info.cabinet_yaw - info0.cabinet_yaw) - 4.0) < 1e-6
    assert np.linalg.norm(info.handle_pos - info0.handle_pos) > 0.02


# ------------------------------------------------------------------ people
def test_video_and_stills(env, tmp_path):
    from aicon_lite.drawer.render import VideoWriter, side_by_side, still

    obs, _ = env.reset(0)
    frame = env.render_overview(160, 120)
    assert frame.shape == (120, 160, 3) and frame.std() > 5
    assert still(env, 160, 120).shape == (120, 160, 3)
    for suffix in (".mp4", ".gif"):
        with VideoWriter(tmp_path / f"v{suffix}", fps=25) as w:
            for _ in range(3):
                obs, _ = env.step(np.zeros(6), 0.0)
                w.append(side_by_side(env.render_overview(160, 120), obs.image))
        out = list(tmp_path.glob("v.*"))
        assert out and all(p.stat().st_size > 0 for p in out)


def test_video_is_written_without_a_fork_warning(tmp_path):
    """From a process in which JAX runs, the mp4 writer starts ffmpeg without running the at-fork
    hooks (JAX's warns that os.fork() was called), and the file holds every frame at its rate,
    as ffmpeg itself reads it back; odd sizes are padded, a frame of another size is refused."""
    import warnings

    import imageio_ffmpeg
    import jax.numpy as jnp

    from aicon_lite.drawer.render import VideoWriter

    assert float(jnp.ones(3).sum()) == 3.0  # JAX's backend is up, so its at-fork hook is installed
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with VideoWriter(tmp_path / "v.mp4", fps=20) as w:
            for k in range(30):
                w.append(np.full((61, 81, 3), 8 * k, np.uint8))
    assert not [str(c.message) for c in caught if "fork" in str(c.message)]
    assert w.path == tmp_path / "v.mp4"
    frames, duration = imageio_ffmpeg.count_frames_and_secs(str(w.path))   # the file's length, not wall time
    assert frames == 30 and abs(duration - 1.5) < 0.06, (frames, duration)
    with pytest.raises(ValueError, match="same size"), VideoWriter(tmp_path / "bad.mp4") as bad:
        bad.append(np.zeros((60, 80, 3), np.uint8))
        bad.append(np.zeros((60, 82, 3), np.uint8))


def test_cli_scripted_and_bench(capsys):
    from aicon_lite.drawer.__main__ import SUBCOMMANDS, main

    assert {"scripted", "bench"} <= set(SUBCOMMANDS)
    assert main(["scripted", "--scenario", "default", "--seed", "0"]) == 0
    assert "success" in capsys.readouterr().out
    assert main(["bench", "--steps", "10", "--ticks", "20", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["real_time_factor_with_camera"] > 0 and r["physics_steps_per_s"] > 0


def test_video_caption_names_the_steepest_behaviour_in_its_colour():
    """The episode video's caption: the frame keeps its pixels, a strip below carries the colour swatch."""
    from aicon_lite.drawer.aicon.behaviours import BEHAVIOUR_COLORS
    from aicon_lite.drawer.render import caption_strip, with_caption
    frame = np.full((120, 160, 3), 7, np.uint8)
    out = with_caption(frame, "aicon: steepest path = grasp", BEHAVIOUR_COLORS["grasp"])
    assert out.shape == (148, 160, 3) and np.array_equal(out[:120], frame)
    swatch = out[130:140, 0:2].reshape(-1, 3).mean(axis=0)
    want = np.array([int(BEHAVIOUR_COLORS["grasp"][i:i + 2], 16) for i in (1, 3, 5)])
    np.testing.assert_allclose(swatch, want, atol=12)
    assert caption_strip("a", "#000000", 160) is caption_strip("a", "#000000", 160)   # cached per caption
