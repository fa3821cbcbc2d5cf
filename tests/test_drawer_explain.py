"""The drawer's reader layer: paths -> sub-behaviours, run-log helpers, interactive-perception metrics,
the curves of p_visible and p_grasped, fig. 3's potential snapshots, the figures and the widget panel."""
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from aicon_lite.drawer.aicon import behaviours as B  # noqa: E402
from aicon_lite.drawer.aicon.controller import AiconController, prior_belief  # noqa: E402
from aicon_lite.drawer.aicon.network import REDUCED, build  # noqa: E402
from aicon_lite.drawer.aicon.params import DEFAULT  # noqa: E402
from aicon_lite.drawer.conditions import condition  # noqa: E402
from aicon_lite.drawer.env import DrawerEnv  # noqa: E402
from aicon_lite.drawer.episode import run_episode  # noqa: E402
from aicon_lite.drawer.figures import curves as CV  # noqa: E402
from aicon_lite.drawer.figures import network as FN  # noqa: E402
from aicon_lite.drawer.figures import potential as FP  # noqa: E402
from aicon_lite.drawer.figures import results as FR  # noqa: E402
from aicon_lite.drawer.figures import runs as RU  # noqa: E402
from aicon_lite.drawer.plots import controller_color  # noqa: E402
from aicon_lite.drawer.runlog import RunLog  # noqa: E402
from aicon_lite.drawer.summary import summary_table  # noqa: E402


@pytest.fixture(scope="module")
def net():
    return build()


def _path(net, *segments):
    """The index of the path with these node names per tick."""
    found = [k for k, p in enumerate(net.paths) if B.segments(p) == tuple(segments)]
    assert len(found) == 1, segments
    return found[0]


# ------------------------------------------------------------------ paths -> behaviours
def _behaviour_of_label(label: str) -> str:
    """An independent reading of the same rule from a path's printed label (glyphs ``→`` within, ``⇒`` across ticks)."""
    if label.startswith("a_hand"):
        return "grasp"
    for seg in label.split(" ⇒ "):
        q = seg.split(" → ")
        for name, b in (("p_visible", "visibility"), ("Sigma_drawer", "view change"), ("p_grasped", "approach")):
            if name in q:
                return b
    return "pull"


def test_behaviour_names_of_the_paper_paths(net):
    for b, segs in B.REPRESENTATIVE.items():
        assert B.behaviour(net.paths[_path(net, *segs)]) == b
    assert B.behaviour(net.paths[_path(net, ("a_ee", "x_ee"), ("x_ee", "x_drawer", "x_kin", "g"))]) == "pull"
    assert B.behaviour(net.paths[_path(net, ("a_ee", "x_ee"),
                                       ("x_ee", "p_visible", "w_cam", "x_drawer", "x_kin", "g"))]) == "visibility"
    # the first segment decides: approach in tick 0 beats a view change in tick 1
    assert B.behaviour(net.paths[_path(net, ("a_ee", "x_ee", "p_grasped", "w_grasp"),
                                       ("Sigma_drawer", "x_kin", "g"))]) == "approach"
    assert all(B.behaviour(p) == "grasp" for p in net.paths if p.action == "a_hand")
    assert [B.behaviour(p) for p in net.paths] == [_behaviour_of_label(p.label()) for p in net.paths]


def test_every_path_has_a_behaviour_and_each_behaviour_a_path(net):
    table = B.path_table(net)
    assert len(table) == len(net.paths) and {b for *_, b in table} == set(B.BEHAVIOURS)
    reps = B.representative_paths(net)
    assert set(reps) == set(B.BEHAVIOURS)
    for b, k in reps.items():
        assert table[k][2] == b and B.segments(net.paths[k]) == B.REPRESENTATIVE[b]
    with pytest.raises(ValueError, match="another network"):
        B.label_behaviours(["a_ee → nowhere"], net)


# ------------------------------------------------------------------ fig. 4
def test_the_layout_places_every_drawn_node_and_the_sensors_are_grouped(net):
    spec = FN.display_spec(net)
    names = {q.name for q in spec.quantities}
    assert names <= set(FN.LAYOUT), sorted(names - set(FN.LAYOUT))
    assert {q.name for q in spec.of_kind("sensed")} == set(FN.SENSOR_GROUPS)
    grouped = {m for ms in FN.SENSOR_GROUPS.values() for m in ms}
    assert {q.name for q in net.spec.of_kind("sensed")} == grouped | set(FN.HIDDEN)  # nothing dropped unnoticed
    g = spec.graph()
    assert not set(FN.HIDDEN) & set(g) and g.has_edge("z_rgb", "w_cam") and g.has_edge("z_ft", "x_drawer")
    for u, v in net.spec.graph().edges:                # every edge between drawn quantities is still drawn
        if u in names and v in names:
            assert g.has_edge(u, v), (u, v)


def _disc_and_labels(ax):
    """Node centres (display px), the node radius (px) and the label boxes of a drawn network."""
    fig = ax.figure
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    labels = {t.get_text(): t.get_window_extent(r) for t in ax.texts}
    centres = {n: ax.transData.transform(xy) for n, xy in FN.LAYOUT.items() if n in labels}
    return centres, math.sqrt(900) / 2 * fig.dpi / 72, labels


def _assert_readable(ax, net):
    centres, rad, labels = _disc_and_labels(ax)
    fig = ax.figure
    assert set(centres) == {q.name for q in FN.display_spec(net).quantities}
    names = sorted(centres)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert np.linalg.norm(centres[a] - centres[b]) > 2.5 * rad, (a, b)     # nodes apart
            assert not labels[a].overlaps(labels[b]), (a, b)                         # labels apart
    for n, box in labels.items():
        for m, c in centres.items():                   # no node disc reaches into a label's box
            dx = max(box.x0 - c[0], 0, c[0] - box.x1)
            dy = max(box.y0 - c[1], 0, c[1] - box.y1)
            assert math.hypot(dx, dy) > rad, (n, m)
        assert fig.bbox.contains(box.x0, box.y0) and fig.bbox.contains(box.x1, box.y1), n   # not cut off


def test_fig4_is_readable_no_node_covers_a_label_and_none_overlap(net):
    fig, ax = plt.subplots(figsize=(13, 6.5))
    FN.draw_drawer_network(net=net, ax=ax)
    fig.tight_layout()
    _assert_readable(ax, net)
    legend = ax.get_legend()
    assert [t.get_text().split(":")[0] for t in legend.get_texts()] == list(B.BEHAVIOURS)
    reps = B.representative_paths(net)
    fig = FN.draw_paths(list(reps.values()) + [-1], net=net, titles=list(reps) + ["sum"])
    drawn = [ax for ax in fig.axes if ax.texts]
    assert len(drawn) == 6
    for ax in drawn:                                    # the panels of a grid too
        _assert_readable(ax, net)
    plt.close("all")


def test_a_single_path_is_drawn_in_its_behaviours_colour(net):
    k = B.representative_paths(net)["view change"]
    ax = FN.draw_drawer_network(path=k, net=net)
    assert ax.get_title().startswith("view change: ")
    with pytest.raises(ValueError, match="path must be an index"):
        FN.draw_drawer_network(path=len(net.paths), net=net)
    plt.close("all")


# ------------------------------------------------------------------ curves
def test_p_visible_window_and_tail_gradient():
    """The window is ``vis_margin`` of the camera's half field of view; beyond it a Cauchy tail in units of
    ``vis_soft``: p = 1 / (1 + k^2) at k softnesses out, and the gradient keeps pointing back into view."""
    hx, hy = CV.visible_window()
    fov = CV.CAMERA.half_fov
    assert hx == pytest.approx(DEFAULT.vis_margin * fov[0]) and hy == pytest.approx(DEFAULT.vis_margin * fov[1])
    a = np.linspace(-1.3, 1.3, 53)
    p, dp = CV.p_visible_curve(a, depth=0.4, grad=True)
    np.testing.assert_allclose(p, p[::-1], atol=1e-6)
    assert np.all(p[np.abs(a) < hx - 0.05] > 0.95)
    out = a > hx + 0.1
    assert np.all(dp[out] < 0) and np.all(np.abs(dp[out]) > 1e-3)        # back into view, never flat
    for k in (2.0, 3.0, 5.0):
        want = 1.0 / (1.0 + k * k)
        assert CV.p_visible_curve([hx + k * DEFAULT.vis_soft])[0] == pytest.approx(want, rel=0.05)
        assert CV.p_visible_curve([hy + k * DEFAULT.vis_soft], axis="y")[0] == pytest.approx(want, rel=0.05)
    assert CV.p_visible_curve([0.55], axis="y")[0] < 0.5 < CV.p_visible_curve([0.55], axis="x")[0]  # narrower
    assert CV.p_visible_curve([0.0], depth=0.02)[0] < 0.6          # too close in front of the lens
    with pytest.raises(ValueError, match="axis"):
        CV.p_visible_curve([0.0], axis="z")


@pytest.fixture(scope="module")
def reset():
    sc, _ = condition("nominal")
    env = DrawerEnv(sc, seed=0)
    obs, info = env.reset(0, sc)
    env.close()
    return sc, obs, info


def test_p_grasped_peaks_at_the_grasp_pose_and_falls_with_sigma(reset):
    """At the grasp pose the belief's share of the position kernel is ``sqrt(det T / det(T + sigma^2 I))`` with
    ``T`` the tolerances (along the axis, along the bar, across it): the rest of p_grasped cancels in the ratio."""
    _, obs, info = reset
    s = CV.grasp_setup(obs, info)
    d = np.linspace(-0.05, 0.05, 11)
    for name in s.directions:
        for hand in (0.0, 1.0):
            assert int(np.argmax(CV.p_grasped_curve(s, d, name, hand=hand))) == 5, (name, hand)
    tol = np.array([DEFAULT.tol_along, DEFAULT.tol_bar, DEFAULT.tol_vert])
    p0 = CV.p_grasped_curve(s, [0.0], sigma=0.0)[0]
    for sigma in (0.005, 0.01, 0.05):
        want = np.prod(tol / np.sqrt(tol ** 2 + sigma ** 2))
        assert CV.p_grasped_curve(s, [0.0], sigma=sigma)[0] / p0 == pytest.approx(want, rel=1e-3)
    # closing helps around the bar, not 3 cm away, and not once the fingers closed on nothing
    assert CV.p_grasped_curve(s, 0.0, hand=0.0) > CV.p_grasped_curve(s, 0.0, hand=1.0)
    assert CV.p_grasped_curve(s, 0.03, hand=0.0) < CV.p_grasped_curve(s, 0.03, hand=1.0)
    assert CV.p_grasped_curve(s, 0.0, hand=0.0, opening=0.0) < 0.1 * CV.p_grasped_curve(s, 0.0, hand=0.0)


def test_camera_view_draws_the_detection(reset):
    sc, obs, info = reset
    fig = CV.draw_camera_view(obs, info, prior=(info.handle_pos, 1e-4 * np.eye(3)))
    assert obs.detection.detected and len(fig.axes) == 2
    plt.close(fig)


# ------------------------------------------------------------------ run logs
def _log(net, paths, **columns):
    log = RunLog("aicon", "nominal", 0, success=True, t_end=0.04 * len(paths), path_labels=net.path_labels(),
                 meta={"target": 0.2})
    for k, p in enumerate(paths):
        rec = dict(t=0.04 * k, path=p, true_q=0.0, q_est=0.0, tr_sigma_drawer=1e-4, p_visible=0.9, p_grasped=0.1,
                   grasped=False, disturbance="", detected=1.0, det_ray=None, cam_pos=[0.0, 0.0, 0.0])
        rec.update({c: v[k] for c, v in columns.items()})
        log.add(**rec)
    return log


def test_behaviour_timeline_merges_flicker(net):
    reps = B.representative_paths(net)
    seq = [reps["approach"]] * 10 + [reps["pull"]] * 2 + [reps["approach"]] * 3 + [reps["grasp"]] * 6 + \
        [reps["pull"]] * 8
    log = _log(net, seq)
    tl = B.behaviour_timeline(log, net=net)
    assert [b for *_, b in tl] == ["approach", "grasp", "pull"] and tl[0][0] == 0.0
    assert B.behaviour_shares(log, net) == pytest.approx({"pull": 10 / 29, "approach": 13 / 29, "grasp": 6 / 29})
    assert "approach → grasp → pull" in B.describe_run(log, net)
    assert [(b, p) for *_, b, p in B.segment_paths(log, net=net)] == [
        ("approach", reps["approach"]), ("grasp", reps["grasp"]), ("pull", reps["pull"])]
    assert B.tick_behaviours(_log(net, [-1, -1]), net) == ["sum", "sum"]


def _ray(deg):
    """A unit ray in the world xz plane, ``deg`` from +x towards +z."""
    a = math.radians(deg)
    return [math.cos(a), 0.0, math.sin(a)]


def test_perception_metrics_on_a_log_with_known_answers(net):
    """Pre-grasp shares, the widest angle between the rays used before the grasp, the fall of trace Sigma,
    and whether the handle was seen between the heavy disturbance's loss and the re-grasp."""
    r = B.representative_paths(net)
    # 10 ticks before the grasp: 4 approach, 3 view change, 1 visibility, 2 grasp; then held, lost, found, held
    pre = [r["approach"]] * 4 + [r["view change"]] * 3 + [r["visibility"]] + [r["grasp"]] * 2
    paths = pre + [r["pull"]] * 5 + [r["approach"]] * 7 + [r["pull"]] * 3
    n = len(paths)
    grasped = [False] * 10 + [True] * 6 + [False] * 6 + [True] * 3            # lost at 16, held again at 22
    disturbance = [""] * 15 + ["heavy"] * 4 + [""] * 6                          # onset at 15
    angles = [0, 10, 35, -5, 20, None, 3, 8, 30, 12] + [80] * (n - 10)          # 40 deg = 35 - (-5) before the grasp
    detected = [a is not None for a in angles]
    detected[16:22] = [False, False, False, True, False, False]                 # seen once, at 19
    rays = [_ray(a) if a is not None else None for a in angles]
    trace = [1e-2] + [5e-3] * 9 + [1e-4] * (n - 10)
    log = _log(net, paths, grasped=grasped, disturbance=disturbance, detected=[float(d) for d in detected],
               det_ray=rays, tr_sigma_drawer=trace)
    m = B.perception_metrics(log, net)
    assert m.pre_grasp_ticks == 10 and m.views == 9
    assert (m.view_change_share, m.visibility_share) == pytest.approx((0.3, 0.1))
    assert m.perceiving_share == pytest.approx(0.4)
    assert m.baseline_deg == pytest.approx(40.0, abs=1e-4)
    assert (m.trace_start, m.trace_at_grasp, m.trace_fall) == pytest.approx((1e-2, 1e-4, 100.0))
    assert m.heavy and m.regrasped and m.seen_before_regrasp
    detected[19] = False                                                        # blind until the re-grasp
    blind = B.perception_metrics(_log(net, paths, grasped=grasped, disturbance=disturbance, det_ray=rays,
                                      detected=[float(d) for d in detected], tr_sigma_drawer=trace), net)
    assert blind.regrasped and blind.seen_before_regrasp is False
    calm = B.perception_metrics(_log(net, pre, det_ray=[_ray(0)] * 10), net)  # never grasped, one viewpoint
    assert calm.pre_grasp_ticks == 10 and calm.baseline_deg == 0.0 and math.isnan(calm.trace_fall)
    assert not calm.heavy and calm.regrasped is None and calm.seen_before_regrasp is None
    with pytest.raises(ValueError, match="no ticks"):
        B.perception_metrics(RunLog("aicon", "nominal", 0), net)
    # the evaluation row carries them (a planner's log, without the estimator, carries none), and the summary
    # counts the trials in which a view-change path won before the grasp
    row = B.perception_row(log, net)
    assert row == {f"ip_{k}": getattr(m, k) for k in B.ROW_METRICS}
    assert B.perception_row(RunLog("state-space", "nominal", 0), net) == {}
    base = {"controller": "aicon", "condition": "c", "success": True, "t_end": 1.0, "reason": ""}
    calm_row = B.perception_row(_log(net, pre[:4], det_ray=[_ray(0)] * 4), net)       # approach only, no grasp
    text = summary_table([dict(base, seed=0, **row), dict(base, seed=1, **calm_row)])
    assert "| aicon | c | 1/2 trials | 15% | 20 | 100.0x |" in text, text


# ------------------------------------------------------------------ a real run: the log and fig. 3
@pytest.fixture(scope="module")
def short_run():
    sc, _ = condition("nominal")
    return run_episode("aicon", sc, seed=0, time_limit=0.6)


def test_the_run_log_holds_the_detections_world_ray(short_run):
    """``det_ray`` is the detection's bearing in world axes from ``cam_pos``: it points at the true handle."""
    used = 0
    for t in short_run.ticks:
        if t["detected"] and t["det_ray"] is not None:
            ray, to = np.asarray(t["det_ray"]), np.asarray(t["true_handle"]) - np.asarray(t["cam_pos"])
            assert np.linalg.norm(ray) == pytest.approx(1.0, abs=1e-5)
            assert math.degrees(math.acos(ray @ to / np.linalg.norm(to))) < 3.0
            used += 1
    assert used > 5
    m = B.perception_metrics(short_run)
    assert m.views == used and m.pre_grasp_ticks == len(short_run.ticks)


def test_potential_snapshots_follow_the_controllers_own_run(short_run, tmp_path):
    """Fig. 3's snapshots sample the belief of the run itself: one estimation tick per observation, so at each
    moment the belief equals the run log's at that time; at the EE's own position the field's winning path is
    the path the controller chose. Bad moments are refused."""
    snaps = FP.snapshots("nominal", seed=0, moments=(0.0, 0.4), n=3)
    for s in snaps:
        t = min(short_run.ticks, key=lambda r: abs(r["t"] - s.t))
        assert abs(t["t"] - s.t) < 1e-6
        np.testing.assert_allclose(s.handle_est, t["handle_est"], atol=1e-6)
        assert s.trace == pytest.approx(t["tr_sigma_drawer"], rel=1e-5)
        assert s.P.shape == s.B.shape == s.M.shape == (3, 3) and (s.P >= 0).all() and (s.M > 0).all()
        np.testing.assert_allclose(np.hypot(s.U, s.W)[s.B != "grasp"], 1.0, atol=1e-6)
    for bad in ((0.4, 0.0), (0.4, 0.4), (1e6,), ()):
        with pytest.raises(ValueError, match="moments"):
            FP.snapshots("nominal", seed=0, moments=bad, n=3)
    counts = FP.potential_figure(str(tmp_path / "sub" / "fig3.png"), "nominal", 0, (0.0,), n=3)
    assert (tmp_path / "sub" / "fig3.png").stat().st_size > 0 and sum(counts[0]["behaviours"].values()) == 9
    assert FP.main(["x.png", "nominal", "not-a-seed"]) == 2
    assert FP.main([str(tmp_path / "y.png"), "no-such-condition"]) == 2


def test_the_field_at_the_ee_is_the_controllers_decision():
    sc, target = condition("nominal")
    env = DrawerEnv(sc, seed=1)
    obs, info = env.reset(1, sc)
    ctrl = AiconController(target=target)
    ctrl.reset(obs, prior_belief(env.scenario, info))
    for _ in range(3):
        d = ctrl.step(obs)
        P, U, W, M = FP.field_at(ctrl, obs, [obs.ee_pos[0]], [obs.ee_pos[2]])
        assert P[0, 0] == d.path and M[0, 0] == pytest.approx(float(d.norms[d.path]), rel=1e-4)
        obs, info = env.step(d.a_ee, d.a_hand)
    env.close()


# ------------------------------------------------------------------ figures
def test_run_and_results_figures_draw(net, short_run):
    fig = RU.plot_run(short_run)
    assert len(fig.axes) == 4
    fig = RU.plot_run(_log(net, [B.representative_paths(net)["pull"]] * 3), rows="path")
    assert any("a_ee → x_kin ⇒ x_kin → g" in t.get_text() for t in fig.axes[0].get_yticklabels())
    fig, snaps_ax = plt.subplots()
    s = FP.Snapshot(0.0, np.arange(2.0), np.arange(2.0), np.zeros((2, 2), int), np.array([["pull", "grasp"]] * 2),
                    np.array([[1.0, 0.0]] * 2), np.zeros((2, 2)), np.array([[1.0, 10.0]] * 2), np.zeros(3),
                    np.zeros(3), np.zeros(3), 1e-4)
    FP.draw_potential(s, snaps_ax, panel="a", legend=True)
    assert snaps_ax.get_title().startswith("(a) t = 0.0 s")
    plt.close("all")


def test_results_plots_keep_colours_and_show_zero_bars():
    rows = [dict(controller=c, condition=cd, seed=s, success=ok, t_end=10.0 + s, jerk_rms=1.0)
            for c, cd, s, ok in [("aicon", "nominal", 0, True), ("aicon", "nominal", 1, True),
                                 ("state-space", "nominal", 0, False), ("state-space", "nominal", 1, False),
                                 ("aicon", "uncertain", 0, True), ("state-space", "uncertain", 0, True)]]
    assert FR.success_counts(rows) == {("aicon", "nominal"): (2, 2), ("state-space", "nominal"): (0, 2),
                                       ("aicon", "uncertain"): (1, 1), ("state-space", "uncertain"): (1, 1)}
    ax = FR.plot_success(rows)
    zero = [seg for c in ax.collections if isinstance(c, LineCollection) for seg in c.get_segments()
            if np.allclose(seg[:, 1], 0.0)]
    assert len(zero) == 1                                   # the one 0 % cell is drawn, at 0
    assert ax.get_legend().get_bbox_to_anchor().x0 >= ax.bbox.x1 - 1   # the legend is right of the bars
    ax2 = FR.plot_metric(rows, "t_end", only_success=True, controllers=["state-space", "aicon"])
    for a in (ax, ax2):
        for h, t in zip(a.get_legend().legend_handles, a.get_legend().get_texts()):
            assert matplotlib.colors.to_hex(h.get_facecolor()[:3]) == controller_color(t.get_text()).lower()
    assert {t.get_text() for t in ax.texts} == {"2/2", "0/2", "1/1"}
    with pytest.raises(FileNotFoundError, match="results.json"):
        FR.load_results("/nonexistent/eval")
    plt.close("all")


# ------------------------------------------------------------------ the widget panel
def test_drawer_panel_reruns_on_every_change():
    """The drawer widget panel without a front end: toggles, the mode, the step adaptation, the perception
    and the sliders re-run the episode; passive interconnections leave no winning path through them."""
    from aicon_lite.widgets import drawer_panel

    panel = drawer_panel(time_limit=2.0)
    assert list(panel.toggles) == list(REDUCED) == ["w_cam", "p_grasped"]
    panel.show()
    assert panel.text.startswith("steepest, passive=[], segment perception, prior σ = 1 cm")
    for c in REDUCED:
        panel.toggles[c].value = False
    assert "passive=['w_cam', 'p_grasped']" in panel.text and panel.toggles["w_cam"].description == "w_cam: passive"
    allowed = panel.compiled.enabled(REDUCED)
    assert all(allowed[int(t["path"])] for t in panel.last.log.ticks)
    for c in REDUCED:
        panel.toggles[c].value = True
    panel.mode.value = "sum"
    assert panel.text.startswith("sum, passive=[]") and "sum 100%" in panel.text
    jerk_sum = panel.last.log.meta["motion"]["jerk_action"]
    panel.adapt.value = False                      # the sum at the cap: its hand chatters
    assert panel.text.startswith("sum, passive=[], plain steps") and not panel.last.step_adapt
    assert panel.last.log.meta["motion"]["jerk_action"] > 2 * jerk_sum
    assert any(panel.adapt in getattr(w, "children", ()) for w in panel.widget.children)  # shown
    panel.adapt.value = True
    assert panel.last.log.meta["motion"]["jerk_action"] == jerk_sum       # the same run again
    panel.perception.value = "bearing"
    assert "bearing perception" in panel.text and panel.last.log.meta["scenario"]["perception"] == "bearing"
    panel.prior.value = 0.1
    assert "prior σ = 10 cm" in panel.text
    with pytest.raises(ValueError, match="perception"):
        drawer_panel(perception="stereo")
    plt.close("all")
