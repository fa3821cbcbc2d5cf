"""aicon_lite.drawer.explain: path -> behaviour names, p_visible / p_grasped curves, run-log plots."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from aicon_lite.drawer import explain as E  # noqa: E402
from aicon_lite.drawer.runlog import RunLog  # noqa: E402


def test_behaviour_names_of_the_paper_paths():
    for b, label in E.REPRESENTATIVE.items():
        assert E.behaviour(label) == b
    assert E.behaviour("a_ee → x_ee ⇒ x_ee → x_drawer → x_kin → g") == "pull"
    assert E.behaviour("a_ee → x_ee ⇒ x_ee → p_visible → w_cam → x_drawer → x_kin → g") == "visibility"
    assert E.behaviour("sum of all paths") == "sum"


def test_fig3_layout_places_every_drawn_quantity():
    """A quantity missing from LAYOUT silently drops fig. 3 to the generic layered layout."""
    names = {q.name for q in E.display_spec().quantities}
    assert names <= set(E.LAYOUT), sorted(names - set(E.LAYOUT))


def test_every_path_has_a_behaviour_and_each_behaviour_a_path():
    table = E.path_table()
    assert {b for *_, b in table} == set(E.BEHAVIOURS)
    reps = E.representative_paths()
    assert set(reps) == set(E.BEHAVIOURS)
    for b, k in reps.items():
        assert table[k][2] == b


def test_p_visible_curve_window_and_tail_gradient():
    a = np.linspace(-1.5, 1.5, 31)
    p, dp = E.p_visible_curve(a, depth=0.4, grad=True)
    np.testing.assert_allclose(p, p[::-1], atol=1e-5)
    assert p[15] > 0.9 and p[0] < 0.01
    assert np.all(np.abs(dp[(a > 0.8)]) > 1e-3)  # still points back into view far outside
    assert np.all(dp[a > 0.8] < 0)
    # a closer handle (wider bar) leaves the view earlier
    assert E.p_visible_curve([0.45], depth=0.25)[0] < E.p_visible_curve([0.45], depth=0.8)[0]


def test_p_grasped_curve_peaks_at_the_grasp_pose_and_falls_with_sigma():
    s = E.grasp_setup()
    d = np.linspace(-0.05, 0.05, 11)
    for name in s.directions:
        p = E.p_grasped_curve(s, d, name)
        assert int(np.argmax(p)) == 5
    peaks = [E.p_grasped_curve(s, [0.0], sigma=x)[0] for x in (0.0, 0.01, 0.05)]
    assert peaks[0] > peaks[1] > peaks[2]
    # closing the hand helps at the bar, not 3 cm away
    assert E.p_grasped_curve(s, 0.0, hand=0.0) > E.p_grasped_curve(s, 0.0, hand=1.0)
    assert E.p_grasped_curve(s, 0.03, hand=0.0) < E.p_grasped_curve(s, 0.03, hand=1.0)


def _fake_log():
    reps = E.representative_paths()
    labels = E.path_table()
    labels = [lab for _, lab, _ in labels]
    log = RunLog("aicon", "nominal", 0, success=True, t_end=1.0, path_labels=labels, meta={"target": 0.2})
    seq = [reps["approach"]] * 10 + [reps["pull"]] * 2 + [reps["approach"]] * 3 + [reps["grasp"]] * 6 + [reps["pull"]] * 8
    for k, p in enumerate(seq):
        log.add(t=0.04 * k, path=p, a_ee=np.zeros(6), ee=np.zeros(7), true_q=0.01 * k, q_est=0.01 * k,
                tr_sigma_drawer=1e-4, p_visible=0.9, p_grasped=0.1 * (k > 15), grasped=k > 15, disturbance="")
    return log


def test_behaviour_timeline_merges_flicker():
    log = _fake_log()
    tl = E.behaviour_timeline(log)
    assert [b for *_, b in tl] == ["approach", "grasp", "pull"]
    assert tl[0][0] == 0.0
    shares = E.behaviour_shares(log)
    assert abs(sum(shares.values()) - 1) < 1e-9
    assert "approach → grasp → pull" in E.describe_run(log)
    reps = E.representative_paths()
    assert [(b, p) for *_, b, p in E.segment_paths(log)] == [("approach", reps["approach"]),
                                                             ("grasp", reps["grasp"]), ("pull", reps["pull"])]


def test_figures_draw():
    log = _fake_log()
    fig = E.plot_run(log)
    assert len(fig.axes) == 4
    plt.close(fig)
    ax = E.draw_drawer_network()
    assert ax.get_legend() is not None
    plt.close("all")
    E.draw_drawer_network(path=E.representative_paths()["view change"])
    plt.close("all")


@pytest.mark.parametrize("cond", ["uncertain"])
def test_camera_view_draws_the_detection(cond):
    from aicon_lite.drawer.controller import prior_belief
    from aicon_lite.drawer.env import DrawerEnv
    from aicon_lite.drawer.experiments import condition

    sc, _ = condition(cond)
    env = DrawerEnv(sc, seed=0)
    obs, info = env.reset(0, sc)
    mean, cov, *_ = prior_belief(sc, info)
    fig = E.draw_camera_view(obs, info, prior=(mean, cov))
    env.close()
    assert obs.detection.detected and len(fig.axes) == 2
    plt.close(fig)


def test_drawer_panel_reruns_on_every_change():
    """The drawer widget panel without a front end: toggles, the mode and the sliders re-run the episode."""
    from aicon_lite.widgets import active_interconnections, drawer_panel

    panel = drawer_panel(time_limit=2.0)
    assert list(panel.toggles) == active_interconnections(panel.compiled) == \
        ["w_cam", "p_grasped", "w_grasp", "Sigma_kin"]
    panel.show()
    assert panel.text.startswith("steepest, passive=[], prior σ = 1 cm")
    panel.toggles["w_grasp"].value = False
    assert "passive=['w_grasp']" in panel.text and panel.toggles["w_grasp"].description == "w_grasp: passive"
    assert "approach" not in panel.text and "grasp " not in panel.text  # no path through p_grasped is left
    panel.toggles["w_grasp"].value = True
    panel.mode.value = "sum"
    assert panel.text.startswith("sum, passive=[]") and "sum 100%" in panel.text
    jerk_sum = panel.last.log.meta["motion"]["jerk_action"]
    panel.adapt.value = False                      # the sum at the cap: its hand chatters
    assert panel.text.startswith("sum, passive=[], plain steps") and not panel.last.step_adapt
    assert panel.last.log.meta["motion"]["jerk_action"] > 2 * jerk_sum
    assert f"action jerk {panel.last.log.meta['motion']['jerk_action']:.0f} caps/s²" in panel.text
    assert any(panel.adapt in getattr(w, "children", ()) for w in panel.widget.children)  # shown
    panel.adapt.value = True
    assert panel.last.log.meta["motion"]["jerk_action"] == jerk_sum       # the same run again
    panel.prior.value = 0.1
    assert "prior σ = 10 cm" in panel.text
    plt.close("all")


def test_success_counts_and_experiment_plots():
    rows = [dict(controller=c, condition=cd, seed=s, success=ok, t_end=10.0 + s, jerk_rms=1.0, path_length=0.5)
            for c, cd, s, ok in [("aicon", "nominal", 0, True), ("aicon", "nominal", 1, True),
                                 ("state-space", "nominal", 0, False), ("state-space", "nominal", 1, True)]]
    assert E.success_counts(rows) == {("aicon", "nominal"): (2, 2), ("state-space", "nominal"): (1, 2)}
    E.plot_success(rows)
    E.plot_metric(rows, "t_end", only_success=True)
    plt.close("all")


def test_potential_snapshots_follow_the_controllers_own_run(tmp_path):
    """Fig. 4's snapshots sample the belief of the run itself: one estimation tick per
    observation (a second tick on the same image would count it twice), so at each moment
    the belief equals the run log's at that time. Bad moments are refused."""
    from aicon_lite.drawer.experiments import condition, run_episode
    from aicon_lite.drawer.potential import potential_figure

    sc, _ = condition("nominal")
    snaps = E.potential_snapshots("nominal", seed=0, moments=(0.0, 0.4), n=3)
    log = run_episode("aicon", sc, seed=0, time_limit=0.6)
    for s in snaps:
        t = min(log.ticks, key=lambda r: abs(r["t"] - s["t"]))
        assert abs(t["t"] - s["t"]) < 1e-6
        np.testing.assert_allclose(s["handle_est"], t["handle_est"], atol=1e-6)
        assert s["trace"] == pytest.approx(t["tr_sigma_drawer"], rel=1e-5)
        assert s["P"].shape == (3, 3) and (s["P"] >= 0).all()
    for bad in ((0.4, 0.0), (0.4, 0.4), (1e6,), ()):
        with pytest.raises(ValueError, match="moments"):
            E.potential_snapshots("nominal", seed=0, moments=bad, n=3)
    counts = potential_figure(str(tmp_path / "fig4.png"), "nominal", 0, (0.0,), n=3)
    assert (tmp_path / "fig4.png").stat().st_size > 0 and sum(counts[0]["behaviours"].values()) == 9
