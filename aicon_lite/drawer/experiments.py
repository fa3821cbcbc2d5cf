"""Run and evaluate drawer controllers (paper §V-C): one episode, many trials, tables, plots.

``run_episode`` is the bounded loop: reset, then per tick ``controller.step(obs)`` ->
``env.step``; it logs every tick (:mod:`.runlog`) and stops at the time limit, on a
controller stop (NaN / divergence), or once the true opening has settled at the target
(evaluation-side, see :mod:`.runlog`). ``evaluate`` runs controllers x conditions x
trials over processes with a progress bar and writes per-trial JSON, ``summary.md``
(success rate with 95 % Wilson intervals, time, path length, jerk, and how often the
summed gradient points away from the steepest) and the plots of figs. 5c/5d and 6.

Conditions (:data:`CONDITIONS`): the world's scenario files ``aicon_lite/data/drawer/*.json``
(nominal = ``default`` with the cabinet pose drawn per seed as in ``randomized``,
``uncertain``, ``light``, ``heavy``), plus the fig. 6 starts and tasks defined here
(:data:`ABLATION_CONDITIONS`, :func:`condition`; each also draws the cabinet pose per
seed, so that its trials differ).
"""
from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np

from .runlog import SETTLE, SUCCESS_TOL, TARGET, RunLog, motion_metrics

CONTROLLER_NAMES = ("aicon", "aicon-sum", "aicon-reduced", "aicon-plain", "aicon-sum-plain", "state-space",
                    "belief-space")


def condition(name: str):
    """A named condition -> (Scenario, task target q). Unknown names are loaded as scenario files."""
    from .scenario import DEFAULT_Q0, load_scenario

    files = {"uncertain": "uncertain", "light-disturbance": "light", "heavy-disturbance": "heavy"}
    if name in files:
        return load_scenario(files[name]), TARGET
    # the nominal range of cabinet poses, drawn per seed: nominal and every fig. 6 variant
    nominal = load_scenario("default").replace(randomize=load_scenario("randomized").randomize)
    if name == "nominal":
        return nominal.replace(name="nominal"), TARGET
    if name.startswith("start-"):  # ablation start configurations (fig. 6): the handle starts
        # out of view and the prior is off by ~4 cm (std 3 cm): the robot must first bring the
        # handle into view and localise it (behaviours a, b) before a grasp can work
        from .scenario import Prior
        q0 = list(DEFAULT_Q0)
        if name == "start-left":      # arm turned left: handle out of view to the side
            q0[0] += 0.6
        elif name == "start-right":
            q0[0] -= 0.45
        elif name == "start-up":      # camera tilted up: handle below the view
            q0[5] -= 0.6
        else:
            raise ValueError(f"unknown start condition {name!r}")
        prior = Prior(handle_offset=(0.0, 0.03, 0.025), handle_cov=((9e-4, 0, 0), (0, 9e-4, 0), (0, 0, 9e-4)))
        return nominal.replace(name=name, robot_q0=tuple(q0), prior=prior), TARGET
    if name.startswith("task-"):      # alternative tasks (fig. 6): another target opening
        if name == "task-open10":
            return nominal.replace(name=name), 0.10
        if name == "task-open30":
            return nominal.replace(name=name), 0.30
        if name == "task-close":      # the drawer starts open by 20 cm: grasp it and push it shut
            return nominal.replace(name=name, drawer_q0=0.20), 0.0
        raise ValueError(f"unknown task {name!r}")
    from .scenario import Scenario
    return Scenario.from_json(name), TARGET


CONDITIONS = ("nominal", "uncertain", "light-disturbance", "heavy-disturbance")
ABLATION_CONDITIONS = ("start-left", "start-right", "start-up", "task-open10", "task-open30", "task-close")


def make_controller(name: str, seed: int = 0, target: float = TARGET):
    if name.startswith("aicon"):
        from .controller import AiconController

        return AiconController.named(name, seed, target=target)
    from .baselines import make_baseline

    return make_baseline(name, seed=seed, target=target)


def run_episode(controller: str, scenario, seed: int = 0, *, video: str | None = None,
                time_limit: float | None = None, target: float = TARGET, log_every: int = 1,
                render_every: int = 2) -> RunLog:
    """One bounded episode; returns the run log (success, reason, per-tick records)."""
    from .controller import prior_belief
    from .env import DrawerEnv

    ctrl = make_controller(controller, seed, target) if isinstance(controller, str) else controller
    cname = controller if isinstance(controller, str) else getattr(controller, "name", "custom")
    env = DrawerEnv(scenario, seed=seed)
    obs, info = env.reset(seed, scenario)
    ctrl.reset(obs, prior_belief(scenario, info))
    limit = float(time_limit if time_limit is not None else scenario.time_limit)
    log = RunLog(cname, scenario.name, int(seed), path_labels=getattr(ctrl, "path_labels", lambda: [])())
    writer = None
    if video:
        from .render import VideoWriter, side_by_side

        writer = VideoWriter(video, fps=1.0 / (env.dt * render_every))
    settled_since = None
    reason = f"time limit {limit:.0f} s reached"
    t0 = time.perf_counter()
    motion = ([], [], [], [], [])  # every tick's t, EE position, EE and hand command, path (for the metrics;
    # the log may be thinned)
    align = []             # every tick's cos(steepest, sum) (AICON controllers)
    try:
        for k in range(int(round(limit / env.dt))):
            d = ctrl.step(obs)
            if d.stop:
                reason = d.stop
                break
            for m, x in zip(motion, (obs.t, obs.ee_pos, d.a_ee, d.a_hand, d.path)):
                m.append(np.array(x, float))
            if "align_sum" in (getattr(d, "extra", None) or {}):
                align.append(d.extra["align_sum"])
            if k % log_every == 0:
                v = d.values
                rec = dict(t=obs.t, path=d.path, a_ee=d.a_ee, a_hand=d.a_hand, ee=np.concatenate([obs.ee_pos, obs.ee_quat]),
                           true_q=info.drawer_q, true_handle=info.handle_pos, true_axis=info.drawer_axis,
                           grasped=info.grasped, visible=info.handle_visible, disturbance=info.disturbance)
                if "Sigma_drawer" in v:
                    rec.update(norms=d.norms, p_visible=float(v["p_visible"]), p_grasped=float(v["p_grasped"]),
                               tr_sigma_drawer=float(np.trace(v["Sigma_drawer"])),
                               sigma_kin=np.diag(v["Sigma_kin"]), q_est=float(v["x_kin"][2]),
                               handle_est=v["x_drawer"], axis_est=_axis(v["x_kin"]),
                               hand=float(v["x_hand"][0]), detected=float(v["w_det"]))
                rec.update(getattr(d, "extra", {}) or {})
                log.add(**rec)
            obs, info = env.step(d.a_ee, d.a_hand)
            if writer is not None and k % render_every == 0:
                frame = env.render_overview(480, 360)
                writer.append(side_by_side(frame, obs.image) if obs.image is not None else frame)
            if abs(info.drawer_q - target) <= SUCCESS_TOL:
                settled_since = obs.t if settled_since is None else settled_since
                if obs.t - settled_since >= SETTLE:
                    reason = f"opening settled within {SUCCESS_TOL * 100:.0f} cm of target"
                    break
            else:
                settled_since = None
    finally:
        if writer is not None:
            writer.close()
        env.close()
    log.t_end = float(obs.t)
    log.final_q = float(info.drawer_q)
    log.success = bool(abs(info.drawer_q - target) <= SUCCESS_TOL)
    if not log.success and reason.startswith("opening settled"):
        reason = "left the target band at the end"
    log.reason = reason if log.success else f"failed: {reason} (true q = {info.drawer_q:.3f} m)"
    log.meta = {"wall_s": time.perf_counter() - t0, "dt": env.dt, "target": target,
                "motion": motion_metrics(*motion)}
    if align:
        log.meta["gradients"] = {"align_sum_median": float(np.median(align)),
                                 "align_sum_below_0.9": float(np.mean(np.asarray(align) < 0.9))}
    return log


def _axis(x_kin) -> list:
    phi, th = float(x_kin[0]), float(x_kin[1])
    return [math.cos(th) * math.cos(phi), math.cos(th) * math.sin(phi), math.sin(th)]


# ------------------------------------------------------------------ statistics
def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # clamped to contain p: at k = n (or 0) rounding can put the bound a hair inside p
    return (max(0.0, min(p, c - h)), min(1.0, max(p, c + h)))


# ------------------------------------------------------------------ evaluation
def _trial(args):
    controller, cond, seed, out_dir, log_every = args
    os.environ.setdefault("MUJOCO_GL", "egl")
    sc, target = condition(cond)
    try:
        log = run_episode(controller, sc, seed, target=target, log_every=log_every)
    except Exception as e:  # noqa: BLE001 - a crash is a logged failure, not a lost trial
        log = RunLog(controller, sc.name, seed, success=False, reason=f"failed: exception {type(e).__name__}: {e}")
    s = log.summary()
    s["condition"] = cond
    if out_dir:
        p = Path(out_dir) / "trials" / f"{controller}__{cond}__{seed}.json"
        log.meta["condition"] = cond
        log.save(p)
    return s


def evaluate(controllers, conditions, trials: int, seed: int = 0, out: str | Path = "out/eval",
             workers: int | None = None, log_every: int = 1) -> list[dict]:
    """All (controller, condition, trial) runs in parallel; writes JSON, table and plots."""
    import multiprocessing as mp

    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(c, cond, seed + i, str(out), log_every) for c in controllers for cond in conditions
            for i in range(trials)]
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    rows = []
    if workers <= 1:
        for j in tqdm(jobs, desc="trials"):
            rows.append(_trial(j))
    else:
        ctx = mp.get_context("spawn")
        with ctx.Pool(workers, maxtasksperchild=50) as pool:
            for r in tqdm(pool.imap_unordered(_trial, jobs), total=len(jobs), desc="trials"):
                rows.append(r)
    rows.sort(key=lambda r: (r["controller"], r["condition"], r["seed"]))
    (out / "results.json").write_text(json.dumps(rows, indent=1))
    table = summary_table(rows)
    (out / "summary.md").write_text(table + "\n")
    print(table)
    try:
        plot_results(rows, out)
    except Exception as e:  # noqa: BLE001 - plots are a courtesy; the table is the result
        print(f"plots failed: {e}")
    return rows


def _mean(rows, key: str) -> float:
    """Mean of a per-trial metric over the rows that have it (None and NaN left out); NaN if none."""
    x = [r[key] for r in rows if r.get(key) is not None and np.isfinite(r[key])]
    return float(np.mean(x)) if x else float("nan")


def _cell(rows, key: str, fmt: str) -> str:
    """:func:`_mean`, formatted; '-' if no row has the metric."""
    m = _mean(rows, key)
    return fmt.format(m) if np.isfinite(m) else "-"


def summary_table(rows) -> str:
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["controller"], r["condition"]), []).append(r)
    lines = ["| controller | condition | N | success | 95% CI (Wilson) | mean time s | path m | jerk rms "
             "| jerk² at hand starts/stops | jerk² at path switches | jerk rms off hand starts/stops "
             "| rotation jerk rms | hand jerk rms | action jerk rms (caps/s²) "
             "| cos(steepest, sum) < 0.9 |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (c, cond), rs in sorted(groups.items()):
        k = sum(r["success"] for r in rs)
        lo, hi = wilson(k, len(rs))
        t = np.mean([r["t_end"] for r in rs])
        pl = np.mean([r.get("path_length", np.nan) for r in rs])
        j = np.mean([r.get("jerk_rms", np.nan) for r in rs])
        jh = _cell(rs, "jerk_share_hand", "{:.0%}")
        jp, jr = _cell(rs, "jerk_share_path", "{:.0%}"), _cell(rs, "jerk_rms_off_hand", "{:.2f}")
        jw, jg, ja = (_cell(rs, key, "{:.1f}") for key in ("jerk_rms_ang", "jerk_rms_hand", "jerk_action"))
        al = _cell(rs, "align_sum_below_0.9", "{:.1%} of ticks")
        lines.append(f"| {c} | {cond} | {len(rs)} | {k / len(rs):.0%} | [{lo:.2f}, {hi:.2f}] | {t:.1f} | {pl:.2f} "
                     f"| {j:.2f} | {jh} | {jp} | {jr} | {jw} | {jg} | {ja} | {al} |")
    fails = [r for r in rows if not r["success"]]
    if fails:
        lines.append("")
        lines.append("Failures:")
        for r in fails:
            lines.append(f"- {r['controller']} / {r['condition']} / seed {r['seed']}: {r['reason']}")
    return "\n".join(lines)


def _label_bars(axes, conds, w, ylabels) -> None:
    """Condition tick labels under grouped bars of width ``w``, y labels, legend on the first axes."""
    for ax, yl in zip(axes, ylabels):
        ax.set_xticks(np.arange(len(conds)) + 0.4 - w / 2)
        ax.set_xticklabels(conds, rotation=20)
        ax.set_ylabel(yl)
    axes[0].legend(fontsize=8)


def plot_results(rows, out: Path) -> None:
    """Fig. 5c/5d (success per condition and controller) and fig. 6 (ablations)."""
    import matplotlib.pyplot as plt  # no backend switch: callers (CLI, notebooks) choose it

    groups: dict = {}
    for r in rows:
        groups.setdefault(r["condition"], {}).setdefault(r["controller"], []).append(r)
    conds = sorted(groups)
    ctrls = sorted({r["controller"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    w = 0.8 / max(1, len(ctrls))
    for i, c in enumerate(ctrls):
        ks = [sum(x["success"] for x in groups[cd].get(c, [])) for cd in conds]
        ns = [len(groups[cd].get(c, [])) for cd in conds]
        p = [k / n if n else np.nan for k, n in zip(ks, ns)]
        ci = [wilson(k, n) for k, n in zip(ks, ns)]
        err = np.array([[pp - lo for pp, (lo, _) in zip(p, ci)], [hi - pp for pp, (_, hi) in zip(p, ci)]])
        axes[0].bar(np.arange(len(conds)) + i * w, p, w, yerr=err, label=c, capsize=2)
        tm = [np.mean([x["t_end"] for x in groups[cd].get(c, []) if x["success"]] or [np.nan]) for cd in conds]
        axes[1].bar(np.arange(len(conds)) + i * w, tm, w, label=c)
    _label_bars(axes, conds, w, ["success rate (95% Wilson CI)", "time to success (s)"])
    axes[0].set_title("fig. 5c: success per condition")
    axes[1].set_title("fig. 5d: time to open")
    fig.tight_layout()
    fig.savefig(out / "fig5cd.png", dpi=110)
    plt.close(fig)
    # fig. 6: ablations -- success and jerk for aicon variants
    av = [c for c in ctrls if c.startswith("aicon")]
    if av:
        fig, axes = plt.subplots(1, 3, figsize=(16, 4))
        w = 0.8 / len(av)
        for i, c in enumerate(av):
            p = [np.mean([x["success"] for x in groups[cd].get(c, [])] or [np.nan]) for cd in conds]
            axes[0].bar(np.arange(len(conds)) + i * w, p, w, label=c)
            for ax, key in zip(axes[1:], ("jerk_rms", "jerk_action")):
                j = [_mean(groups[cd].get(c, []), key) for cd in conds]
                ax.bar(np.arange(len(conds)) + i * w, j, w, label=c)
        _label_bars(axes, conds, w, ["success rate", "EE jerk rms (m/s^3)", "action jerk rms (caps/s^2)"])
        axes[0].set_title("fig. 6: ablations")
        fig.tight_layout()
        fig.savefig(out / "fig6.png", dpi=110)
        plt.close(fig)


# ------------------------------------------------------------------ benchmark
def bench_aicon(ticks: int = 200, seed: int = 0) -> dict:
    """ms per AICON tick (estimation tick + all path gradients + selection), without and with the world."""
    import jax

    from .controller import AiconController, prior_belief
    from .env import DrawerEnv
    from . import network as N

    sc, _ = condition("nominal")
    env = DrawerEnv(sc, seed=seed)
    obs, info = env.reset(seed, sc)
    ctrl = AiconController()
    ctrl.reset(obs, prior_belief(sc, info))
    ctrl.step(obs)  # compile (or load from the persistent cache)
    obs_list = []
    t_world = t_ctrl = 0.0
    for _ in range(ticks):
        t0 = time.perf_counter()
        d = ctrl.step(obs)
        t1 = time.perf_counter()
        obs, info = env.step(d.a_ee, d.a_hand)
        t2 = time.perf_counter()
        t_ctrl += t1 - t0
        t_world += t2 - t1
        obs_list.append(obs)
    # the network alone: estimation tick + decision (one compiled call) on the recorded observations,
    # blocking on the result
    # (5 repeats, the median: a shared 2-core machine makes single means jump by 20 %)
    sensed = [N.sensed_from_obs(o, ctrl.R0, ctrl.calib, f_rest=ctrl.f_rest) for o in obs_list]
    reps = []
    for _ in range(5):
        t0 = time.perf_counter()
        for s in sensed:
            _, _, out, _ = ctrl.fd.step(ctrl.state, ctrl.action, s, ctrl.zero, enabled=ctrl.enabled, key=ctrl.key)
            jax.block_until_ready(out.selection.path)
        reps.append(time.perf_counter() - t0)
    env.close()
    return {"paths": len(ctrl.c.paths), "ticks": ticks, "ms_network_tick": 1e3 * float(np.median(reps)) / ticks,
            "ms_network_tick_min": 1e3 * min(reps) / ticks,
            "ms_controller_step": 1e3 * t_ctrl / ticks, "ms_world_step_with_camera": 1e3 * t_world / ticks,
            "real_time_factor": env.dt * ticks / (t_ctrl + t_world)}


# ------------------------------------------------------------------ CLI (registered into python -m aicon_lite.drawer)
def _run_args(p) -> None:
    p.add_argument("--controller", choices=CONTROLLER_NAMES, default="aicon")
    p.add_argument("--scenario", default="default", help="scenario JSON file, a shipped scenario name, or a condition name")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="run.json")
    p.add_argument("--video", default=None)
    p.add_argument("--time-limit", type=float, default=None)


def _load(name: str):
    from .scenario import load_scenario

    if name in CONDITIONS or name.startswith(("start-", "task-")):
        return condition(name)
    return load_scenario(name), TARGET


def _run_cmd(a) -> int:
    sc, target = _load(a.scenario)
    log = run_episode(a.controller, sc, a.seed, video=a.video, time_limit=a.time_limit, target=target)
    log.save(a.out)
    print(f"{a.controller} on {sc.name} seed {a.seed}: {'success' if log.success else 'FAILURE'} -- {log.reason}; "
          f"t = {log.t_end:.1f} s, wall {log.meta['wall_s']:.1f} s -> {a.out}")
    return 0 if log.success else 1


def _eval_args(p) -> None:
    p.add_argument("--controllers", nargs="+", default=["aicon"], choices=CONTROLLER_NAMES)
    p.add_argument("--conditions", nargs="+", default=list(CONDITIONS))
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/eval")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--log-every", type=int, default=1, help="keep every n-th tick in the per-trial JSON")


def _eval_cmd(a) -> int:
    evaluate(a.controllers, a.conditions, a.trials, a.seed, a.out, a.workers, a.log_every)
    return 0


def _bench_args(p) -> None:
    p.add_argument("--ticks", type=int, default=200, help="AICON ticks to time")
    p.add_argument("--steps", type=int, default=250, help="world control steps to time")
    p.add_argument("--scenario", default="default", help="scenario of the world benchmark")
    p.add_argument("--json", action="store_true", help="print one JSON object (world keys + 'aicon')")


def _bench_cmd(a) -> int:
    """The AICON tick benchmark plus the world's own (this subcommand replaces the world's ``bench``)."""
    from .bench import bench, format_bench
    from .scenario import load_scenario

    world = bench(n_control=a.steps, scenario=load_scenario(a.scenario))
    r = bench_aicon(a.ticks)
    if a.json:
        print(json.dumps({**world, "aicon": r}, indent=2))
        return 0
    print(f"AICON drawer network: {r['paths']} paths, horizon 2")
    print(f"  network tick (estimation + all path gradients + selection): {r['ms_network_tick']:.2f} ms"
          f" (median of 5 x {r['ticks']}; best {r['ms_network_tick_min']:.2f} ms)")
    print(f"  controller step incl. observation adapter:                  {r['ms_controller_step']:.2f} ms")
    print(f"  world step incl. physics, camera render, detector:          {r['ms_world_step_with_camera']:.2f} ms")
    print(f"  closed loop real-time factor:                               {r['real_time_factor']:.1f}x")
    print(format_bench(world))
    return 0


def register(subcommand) -> None:
    """Hook for ``python -m aicon_lite.drawer``: adds ``run``, ``evaluate`` and ``bench``."""
    subcommand("run", "run one controller on one scenario, write the per-tick JSON log", _run_args, _run_cmd)
    subcommand("evaluate", "controllers x conditions x trials in parallel: JSON, summary table, plots",
               _eval_args, _eval_cmd)
    subcommand("bench", "ms per AICON tick with and without the world (+ the world's own benchmark)",
               _bench_args, _bench_cmd)
