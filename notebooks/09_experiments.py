# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 09 · The experiments (paper figs. 5c, 5d, 6)
#
# *Paper §V-C/D.* Many trials instead of one: AICON against two planners under
# uncertainty and disturbances (figs. 5c/5d), and against its own ablations (fig. 6).
# Every trial runs in the MuJoCo drawer world through `aicon_lite.drawer.evaluate`, the
# same function as the command line's `python -m aicon_lite.drawer evaluate`:
# controllers × conditions × trials, one JSON log per trial, a summary table with 95 %
# Wilson intervals. Trial `i` of every controller and condition uses seed `i`, so the
# trials are paired: the same cabinet pose for every controller.
#
# **Sizes.** Fast mode (`AICON_FAST=1`) runs **one trial per cell**: it shows the
# machinery, and proves nothing. One success in one trial has a 95 % interval that
# reaches down to a fifth:

# %% tags=["nbval-check-output"]
from aicon_lite.drawer.experiments import wilson

for k, n in ((1, 1), (10, 10), (95, 100)):
    lo, hi = wilson(k, n)
    print(f"{k:3d} of {n:3d}: 95 % Wilson interval [{lo:.2f}, {hi:.2f}]")

# %% [markdown]
# Full mode runs 10 trials per cell; numbers that count need about 100 (the commands
# are at the end, and results of such runs are loaded below where they are in
# `data/drawer/eval/`).

# %%
import matplotlib.pyplot as plt
import numpy as np

from aicon_lite import RESULTS_DIR, fast_mode
from aicon_lite.drawer.aicon import behaviours as B
from aicon_lite.drawer.experiments import (ABLATION_CONDITIONS, CONDITIONS, CONTROLLER_NAMES, WORKSPACE_CONDITIONS,
                                           summary_table)
from aicon_lite.drawer.figures import results as R
from aicon_lite.drawer.runlog import RunLog

FAST = fast_mode()
TRIALS = 1 if FAST else 10
WORKERS = 1 if FAST else None  # fast: in this kernel (starting worker processes costs more than it saves)
PLANNERS = ["state-space", "belief-space"]
ABLATIONS = ["aicon", "aicon-sum", "aicon-reduced"]
COMMITTED = RESULTS_DIR / "drawer" / "eval"
print("controllers:", CONTROLLER_NAMES)
print("trials per cell:", TRIALS)


def run(controllers, conditions, log_every=5):
    """One evaluation (every controller on every condition, TRIALS seeds); the rows and the folder of trial logs."""
    return R.run_evaluation(controllers, conditions, TRIALS, seed=0, workers=WORKERS, log_every=log_every)


def print_counts(rows, controllers, conditions):
    """Successes / trials per cell, one line per controller."""
    counts = R.success_counts(rows)
    for c in controllers:
        cells = (f"{cd} {counts[(c, cd)][0]}/{counts[(c, cd)][1]}" for cd in conditions if (c, cd) in counts)
        print(f"{c:15s}", "  ".join(cells))

# %% [markdown]
# ## The conditions
#
# Each condition is a scenario file of the world (`aicon_lite/data/drawer/*.json`), a
# distribution: the cabinet pose at least is drawn per seed, so the trials of a cell
# differ.
#
# | condition | what changes |
# |---|---|
# | `nominal` | prior within 1 cm, no noise; cabinet pose per seed (±4 cm, ±8 cm, ±10°, axis tilted up to 5°) |
# | `uncertain` | prior off by (8, −6, 4) cm with σ = (10, 10, 5) cm, axis off by 11°; pixel, image and force noise |
# | `light-disturbance` | at t = 2 s the cabinet moves by (2, 3) cm and turns by 6° within 0.5 s |
# | `heavy-disturbance` | 0.5 s after the grasp the gripper is forced open and the drawer pushed shut |
# | `start-left`, `start-right`, `start-up` | the arm starts turned away or tilted: the handle out of view, the prior 4 cm off (σ = 3 cm) |
# | `task-open10`, `task-open30` | the target opening is 10 cm / 30 cm instead of 20 cm |
# | `task-close` | the drawer starts 20 cm open (the robot is told so); the target is 0: grasp and push it shut |
# | `workspace` | the cabinet anywhere in the robot's feasible workspace: distance, side, angle, handle height, damping and friction of the slide |
# | `workspace-uncertain` | the same with a drawn prior error (up to the `uncertain` one) and noise |
# | `workspace-disturbed` | the same with a light disturbance in 60 % of the draws and, drawn independently, a heavy one in 60 % |
# | `bearing-uncertain` | the camera gives the bearing of the handle's centroid only (no visible bar end), the prior wide along the line of sight |
#
# The planners (`aicon_lite.drawer.baselines`) read the same observation and prior and
# move at the same speed caps. **state-space** plans approach → grasp → pull once from
# the prior and executes it; **belief-space** first looks from 3 viewpoints
# (triangulates the handle) and makes 2 short exploratory pulls (estimates the axis),
# then plans and executes. Neither re-plans. (It is the scripted equivalent of the plan a
# belief-space planner finds, not a search in belief space: planning time is not
# compared.)

# %%
print("fig. 5:", CONDITIONS)
print("fig. 6:", ABLATION_CONDITIONS)
print("workspace:", WORKSPACE_CONDITIONS)

# %% [markdown]
# ## Figs. 5c / 5d: AICON against the planners
#
# Each trial is an episode of up to 30 s of simulated time, a few seconds of CPU (a
# failing trial runs to the limit). Fast mode leaves out the light disturbance.

# %%
FIG5_CONDS = ["nominal", "uncertain", "heavy-disturbance"] if FAST else list(CONDITIONS)
COMPARE = ["aicon", *PLANNERS]
rows5, _ = run(COMPARE, FIG5_CONDS)
print_counts(rows5, COMPARE, FIG5_CONDS)

# %%
unc = [c for c in ("nominal", "uncertain") if c in FIG5_CONDS]
dis = [c for c in ("nominal", "light-disturbance", "heavy-disturbance") if c in FIG5_CONDS]
fig, axes = plt.subplots(1, 3, figsize=(16, 3.8))
R.plot_success(rows5, axes[0], unc, COMPARE, title="fig. 5c: uncertainty", legend=False)
R.plot_success(rows5, axes[1], dis, COMPARE, title="fig. 5d: disturbances", legend=False)
R.plot_metric(rows5, "t_end", axes[2], FIG5_CONDS, COMPARE, ylabel="time to open (s)", only_success=True,
              title="time of the successful trials")
fig.tight_layout()
plt.show()

# %% [markdown]
# What to look for (paper §V-C): AICON keeps its success rate across the conditions;
# the **belief-space** planner copes with uncertainty (its views triangulate the handle)
# but not with the heavy disturbance (its plan does not include losing the drawer); the
# **state-space** planner fails when its prior is wrong. With one trial per cell the bars
# are single coin flips. Every failure carries its reason (the time limit with the true
# `q`, a diverging estimator, ...) in the summary table and in each trial's log:

# %%
print("\n".join(f"{r['controller']} / {r['condition']} / seed {r['seed']}: {r['reason']}" for r in rows5
                if not r["success"]) or "no failures")

# %% [markdown]
# ## Fig. 6: the ablations
#
# `aicon-sum` descends the **sum** of all path gradients instead of the steepest one;
# `aicon-reduced` makes the viewpoint interconnections **passive**: `w_cam` (its regime
# input `p_visible`) and `p_grasped`'s reading of the handle's uncertainty
# (`Σ_drawer`). Every path through a frozen regime input is disabled: no visibility
# behaviour, and no view change through `p_grasped`.

# %%
from aicon_lite.drawer.aicon.network import REDUCED, build

net = build()
print("reduced: passive", REDUCED, "->", int(net.enabled(REDUCED).sum()), "of", len(net.paths), "paths left")
kept = {b: sum(1 for p, on in zip(net.paths, net.enabled(REDUCED)) if on and B.behaviour(p) == b) for b in B.BEHAVIOURS}
print("paths left by behaviour:", kept)

# %% [markdown]
# The view-change paths left pass `Σ_drawer` into the handle's or the joint's own
# update, not into `p_grasped`. The goal reads only the joint's mean, so they carry no
# gradient: the trial logs below show it (the largest norm each behaviour reached).
#
# The paper runs the ablations on other starts and tasks. Fast mode takes one start
# with the handle out of view and the heavy disturbance, the one condition in which the
# robot must find the handle again after it had it; full mode takes all six starts and
# tasks plus the uncertain and heavy conditions.

# %%
ABL_CONDS = ["start-up", "heavy-disturbance"] if FAST else [*ABLATION_CONDITIONS, "uncertain", "heavy-disturbance"]
rows6, dir6 = run(ABLATIONS, ABL_CONDS)
print_counts(rows6, ABLATIONS, ABL_CONDS)

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 3.8))
R.plot_success(rows6, axes[0], ABL_CONDS, ABLATIONS, title="fig. 6: success", legend=False)
R.plot_metric(rows6, "jerk_rms", axes[1], ABL_CONDS, ABLATIONS, ylabel="jerk rms of the EE command (m/s³)",
              title="smoothness")
fig.tight_layout()
plt.show()

# %% [markdown]
# Which behaviours won, per trial: the trial logs (every fifth tick here) name the
# winning path of each logged tick. The reduced ablation has no perceiving paths left;
# the sum has no single winner at all.

# %%
behaviour_of = np.array([B.behaviour(p) for p in net.paths])
for r in rows6:
    log = RunLog.load(dir6 / "trials" / f"{r['controller']}__{r['condition']}__{r['seed']}.json")
    shares = ", ".join(f"{b} {v:.0%}" for b, v in B.behaviour_shares(log).items())
    print(f"{r['controller']:14s} {r['condition']:18s} seed {r['seed']}: "
          f"{'success' if r['success'] else 'FAILED '} | won: {shares}")
    if r["controller"] == "aicon-reduced":
        norms = np.array([t["norms"] for t in log.ticks])[:, net.enabled(REDUCED)]
        beh = behaviour_of[net.enabled(REDUCED)]
        print(f"{'':14s} largest norm of its enabled paths:",
              ", ".join(f"{b} {norms[:, beh == b].max():.1e}" for b in B.BEHAVIOURS if (beh == b).any()))

# %% [markdown]
# What to look for (paper §V-D): the full system handles the variations; the **sum**
# blends conflicting path gradients and fails where they conflict (after a heavy
# disturbance it re-grasps while it still looks for the handle); making the viewpoint
# interconnections **passive** costs most where the task needs the behaviours they
# carry, finding the handle again.
#
# ## The feasible workspace
#
# The paper's conditions place the cabinet in one small region. The `workspace`
# distributions draw it anywhere the robot can open the drawer at all (where a
# ground-truth scripted opener succeeds, `aicon_lite.drawer.workspace`), with good and
# bad priors and with disturbances. A failure here is the controller's, not the
# geometry's.

# %%
WS_CTRLS = ["aicon"] if FAST else ["aicon", *PLANNERS]
rows_ws, _ = run(WS_CTRLS, WORKSPACE_CONDITIONS)
print_counts(rows_ws, WS_CTRLS, WORKSPACE_CONDITIONS)
R.plot_success(rows_ws, None, WORKSPACE_CONDITIONS, WS_CTRLS, title="the feasible workspace")
plt.show()

# %% [markdown]
# ## Bearing-only perception: does the robot move to see?
#
# In `bearing-uncertain` the camera gives only the direction of the handle's centroid,
# and the prior is wide along the line of sight: one view does not fix the depth, two
# views from different directions do. `behaviours.perception_metrics` reads a trial's
# log (every tick here) and `evaluate` puts its figures into the trial's row: the share
# of pre-grasp ticks in which a view-change or visibility path won, and the largest
# angle between the camera rays of the detections before the grasp (the triangulation
# baseline).

# %%
rows_b, _ = run(["aicon", "aicon-reduced"], ["bearing-uncertain"], log_every=1)
for r in rows_b:   # evaluate puts each trial's perception_metrics into its row (the ip_* fields)
    perceiving = r["ip_view_change_share"] + r["ip_visibility_share"]
    print(f"{r['controller']:14s} seed {r['seed']}: {'success' if r['success'] else 'FAILED '} | "
          f"perceiving paths won {perceiving:.0%} of {r['ip_pre_grasp_ticks']} pre-grasp ticks | baseline "
          f"{r['ip_baseline_deg']:.0f}° | trace Σ_drawer fell {r['ip_trace_fall']:.1f}x by the grasp")

# %% [markdown]
# How to read it: perceiving ticks before the grasp mean that the robot chose to move for
# information; the `reduced` ablation cannot make that choice (its share is 0 by
# construction), so its baseline comes from the approach alone: the camera rides 6 cm
# beside the fingers and turns with the hand, so the handle is seen from changing
# directions on the way in. A decision values a viewpoint by what looking from it for
# about a second would tell (`DrawerParams.view_ticks`); valued by one tick alone, the
# view-change paths are too weak to win. Two trials per controller show the mechanism,
# not a rate: the committed `bearing` results below count 20.

# %% [markdown]
# ## Results of full-size runs
#
# The commands at the end write `results.json` (one row per trial) and `summary.md`
# into a folder; those in `data/drawer/eval/` come with the repository. They are the
# record of the runs that wrote them: rerun a command to measure the code as it is now.

# %%
saved = {d.name: R.load_results(d) for d in sorted(COMMITTED.glob("*")) if (d / "results.json").exists()}
for name, rows in saved.items():
    cells = R.success_counts(rows)
    sizes = sorted({n for _, n in cells.values()})
    print(f"{name:16s} {len(rows):5d} trials, {len(cells):2d} cells of {'/'.join(map(str, sizes))} trials: "
          f"{', '.join(sorted({c for c, _ in cells}))}")

# %% [markdown]
# Success per cell, and the jerk of the whole action (each part in units of its speed
# cap: linear / 0.06 m/s, angular / 0.15 rad/s, hand / 2 /s), so that a chattering hand
# or wrist counts. `aicon-plain` and `aicon-sum-plain` are the steepest rule and the sum
# without the controller's step adaptation (every step at the speed cap, as in the
# paper's control law, eq. 3): there the paper's "jerky" sum can be compared directly.

# %%
for name, rows in saved.items():
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    fig, axes = plt.subplots(1, 2, figsize=(14, 3.6))
    R.plot_success(rows, axes[0], conds, ctrls, title=f"{name}: success ({len(rows)} trials)", legend=False)
    R.plot_metric(rows, "jerk_action", axes[1], conds, ctrls, ylabel="action jerk rms (caps/s²)", title="smoothness")
    fig.tight_layout()
    plt.show()

# %% [markdown]
# Every row also carries the EE path length, the jerk of the EE command alone, how much
# of it falls on the ticks where the hand starts or stops, and the failure's reason. The
# table of one of them:

# %%
if "fig5" in saved:
    print(summary_table(saved["fig5"]))

# %% [markdown]
# ## The full-size commands
#
# These wrote the committed results; `--out` into `data/drawer/eval/NAME` replaces them.
# `--log-every 25` keeps every 25th tick in the per-trial logs (`trials/`, which need
# not be kept; the bearing table's pre-grasp metrics need every tick). A trial takes a
# few seconds of CPU (a failing one, and every planner trial, runs longer), so the first
# command, 240 trials, takes about 30 minutes on 2 cores; raise `--trials` for tighter
# intervals, `--workers` sets the processes, `--dask tcp://HOST:PORT` sends the trials to
# a Dask cluster.
#
#     python -m aicon_lite.drawer evaluate --controllers aicon state-space belief-space \
#         --conditions nominal uncertain light-disturbance heavy-disturbance \
#         --trials 20 --seed 0 --out data/drawer/eval/fig5
#     python -m aicon_lite.drawer evaluate --controllers aicon aicon-sum aicon-reduced \
#         --conditions start-left start-right start-up task-open10 task-open30 task-close \
#         --trials 5 --seed 0 --out data/drawer/eval/fig6
#     python -m aicon_lite.drawer evaluate --controllers aicon aicon-reduced aicon-sum state-space \
#         belief-space --conditions workspace workspace-uncertain workspace-disturbed \
#         --trials 10 --seed 1000 --out data/drawer/eval/workspace
#     python -m aicon_lite.drawer evaluate --controllers aicon aicon-reduced aicon-sum state-space \
#         belief-space --conditions bearing-uncertain --trials 20 --seed 0 --out data/drawer/eval/bearing
