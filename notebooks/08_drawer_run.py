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
# # 07 · A full MuJoCo drawer run (paper fig. 4)
#
# *Paper §V-B.* The network of `06_drawer_network` in closed loop: every 40 ms the
# controller updates its estimators from the world's **observation** (joint-space
# proprioception, the hand, the in-hand camera's handle bearing — never the true
# handle), computes every path gradient of `g = (q − 0.20 m)²` and moves along the
# steepest (eq. 4). We watch one episode, read its run log (which path won when,
# `trace Σ_drawer`, `p_visible`, `p_grasped`, the `q` estimate against the true `q`),
# draw the potential field of fig. 4, take a heavy disturbance, and finally play with
# the interconnections in a widget panel.
#
# Fast mode (`AICON_FAST=1`, used by the tests): the nominal scenario. Full mode: the
# *uncertain* scenario (prior off by ~11 cm, σ = 10 cm, pixel and image noise).

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Image, Video, display

from aicon_lite import fast_mode
from aicon_lite.drawer import explain as E
from aicon_lite.drawer.experiments import condition, run_episode
from aicon_lite.widgets import drawer_panel

FAST = fast_mode()
CONDITION = "nominal" if FAST else "uncertain"
TIME_LIMIT = 20.0 if FAST else 30.0  # simulated s; the run stops earlier once the drawer has settled at 20 cm
print("condition:", CONDITION, "| time limit:", TIME_LIMIT, "s of simulation")

# %% [markdown]
# ## One episode, with video
#
# `run_episode` is the evaluation loop: reset the world, hand the controller the
# scenario's *prior* (the true closed handle plus the scenario's stated offset),
# then per tick `controller.step(obs)` → `env.step(twist, hand rate)`. Success: the
# true opening within 2 cm of 20 cm at the end. The video shows the overview camera
# with the in-hand camera (what the detector sees) in the corner. (The first call
# compiles the network: a few seconds.)

# %%
out_dir = Path(tempfile.mkdtemp(prefix="aicon_07_"))
sc, target = condition(CONDITION)
log = run_episode("aicon", sc, seed=0, time_limit=TIME_LIMIT, target=target, video=str(out_dir / "run.mp4"),
                  render_every=3)
print(f"simulated {log.t_end:.1f} s in {log.meta['wall_s']:.1f} s wall")

# %% tags=["nbval-ignore-output"]
video = next(iter(sorted(out_dir.glob("run.*"))))
display(Video(str(video), embed=True, width=640) if video.suffix == ".mp4" else Image(filename=str(video)))

# %%
print(E.describe_run(log))
print("reason:", log.reason)

# %% [markdown]
# ## The run log: which path was steepest, and why
#
# Top: the behaviour of the winning path in every tick (colours as in notebook 06).
# Then the true opening and its estimate, the handle uncertainty and the two
# likelihoods that gate the paths (shaded: the hand truly holds the handle —
# ground truth, for the reader only).

# %%
fig = E.plot_run(log)
plt.show()

# %%
for t0, t1, b in E.behaviour_timeline(log):
    print(f"{t0:5.2f} – {t1:5.2f} s  {b}")
print({b: f"{v:.0%}" for b, v in E.behaviour_shares(log).items()})

# %% [markdown]
# Reading it: the robot **approaches** (the `p_grasped` path) until the EE is at the
# grasp pose, **closes the hand** (the `a_hand` path wins once the fingers are around
# the bar), and **pulls** as soon as `p_grasped` is high — the pull path's gain is the
# grasp of the tick before, so it wins only after the grasp is real. No phase flag
# switched anything: the likelihoods changed the path norms. With an uncertain prior
# (full mode) `trace Σ_drawer` falls tenfold on the way in, before the hand closes: the
# approach itself changes the viewpoint (the camera rides 6 cm beside the fingers and
# turns with the hand). The information paths (view change, visibility: a smaller Σ
# raises the expected grasp quality and lowers the goal's variance term) carry a sizeable
# gradient from the start, but they win only where approaching is worth little: at the
# edge of the view, and after the drawer is taken out of the hand (below).
#
# The same run by its individual paths (all paths that won at least once):

# %%
fig, ax = plt.subplots(figsize=(10, 2.6))
E.plot_path_timeline(log, ax, rows="path")
ax.set_xlabel("t (s)")
fig.tight_layout()
plt.show()

# %% [markdown]
# Fig. 3 with the steepest path coloured, once per phase of the run (the path that won
# most often in that phase):

# %%
segs = E.segment_paths(log)
ncol = min(3, len(segs))
nrow = -(-len(segs) // ncol)
fig, axes = plt.subplots(nrow, ncol, figsize=(6.2 * ncol, 3.9 * nrow), squeeze=False)
for ax, (t0, t1, b, p) in zip(axes.ravel(), segs):
    E.draw_drawer_network(path=p, ax=ax, title=f"{t0:.1f}–{t1:.1f} s: {b} (path {p})")
for ax in axes.ravel()[len(segs):]:
    ax.set_axis_off()
fig.tight_layout()
plt.show()

# %%
grasped = log.column("grasped") > 0.5
k = int(np.argmax(grasped)) if grasped.any() else len(grasped) - 1
tr = log.column("tr_sigma_drawer")
q, q_est = log.column("true_q"), log.column("q_est")
print("grasped at some point:", bool(grasped.any()))
print("trace Σ_drawer at the first grasp is below its start value:", bool(tr[k] < tr[0]))
print("q estimate within 1 cm of the true q at the end:", bool(abs(q_est[-1] - q[-1]) < 0.01))

# %% [markdown]
# ## The potential field of fig. 4
#
# Freeze the controller's belief at a moment of a run, move only the EE position over
# a grid in the world xz plane (y and orientation as they are), and ask at every grid
# point: which path is steepest, and where does it send the EE?
# (`aicon_lite.drawer.potential.field_at`: the same decision as the controller, eq. 4,
# on the estimator state only). Arrows are the chosen EE direction in xz, coloured by
# the winning path's behaviour. We use the *uncertain* scenario, where all behaviours
# appear.

# %%
moments = (0.0, 1.5, 5.0, 9.0) if FAST else (0.0, 1.0, 2.5, 5.0, 7.5, 10.0)
snaps = E.potential_snapshots("uncertain", seed=0, moments=moments, n=11 if FAST else 15)
labels = log.path_labels
fig, axes = plt.subplots(1, len(snaps), figsize=(4.6 * len(snaps), 4.6))
for i, (ax, s) in enumerate(zip(axes, snaps)):
    E.draw_potential(s, labels, ax, legend=(i == 0))
fig.suptitle("fig. 4 regenerated: steepest EE direction on an xz grid at moments of one uncertain run", fontsize=10)
fig.tight_layout()
plt.show()

# %%
for s in snaps:
    beh = sorted(set(E.grid_behaviours(s["P"], labels).ravel()))
    print(f"t = {s['t']:.1f} s: behaviours on the grid: {', '.join(beh)}")

# %% [markdown]
# At the start (Σ large) **approach** wins over most of the grid; where the handle
# would leave the view (the grid's edge, close to the bar) **visibility** wins, and
# **view change** shows in a cell or two at most (full mode: 20 visibility cells and one
# view-change cell of 225 at t = 0, none from t = 2.5 s on). As Σ falls, approach takes
# over the whole grid and
# its arrows converge on the handle estimate; once grasped, **pull** arrows point along
# the (estimated) drawer axis everywhere. The field is not fixed: it is recomputed from the estimates every tick,
# so it changes as the robot learns (the paper's "adaptive potential field").
#
# ## A heavy disturbance: the drawer is taken out of the hand
#
# In the *heavy-disturbance* scenario, half a second after the grasp (and once the
# drawer is 5 cm open) the world forces the gripper open and pushes the drawer shut.
# Nothing in the controller knows about this event; the grasp evidence drops, the
# handle and `q` covariances are inflated by the lost grasp, `p_grasped` collapses and
# the steepest path changes: find the handle again, re-grasp, pull (the paper's behaviour e). Whether this particular seed makes it within the 30 s limit is printed below
# the figure; `08_experiments` counts over many seeds.

# %%
sc_h, target_h = condition("heavy-disturbance")
heavy = run_episode("aicon", sc_h, seed=0, target=target_h)
fig = E.plot_run(heavy)
plt.show()

# %%
print(E.describe_run(heavy))
print("disturbance happened:", any(t.get("disturbance") for t in heavy.ticks),
      "| pull phases:", sum(1 for *_, b in E.behaviour_timeline(heavy) if b == "pull"))

# %% [markdown]
# ## Try it: the drawer panel
#
# Toggle the active interconnections between active and passive (`w_cam`: camera →
# handle, regime `p_visible`; `w_grasp`: EE → handle and joint, regime `p_grasped`;
# `p_grasped`, `Sigma_kin`: the readers of the handle's uncertainty, regime
# `Sigma_drawer`), switch steepest / sum, turn the step adaptation off (every step at the
# speed cap, as in the authors' code, instead of halving a step whose path reverses), and
# change the handle prior's σ (the mean is one σ off; 0.10 m is the *uncertain* scenario's
# prior, 0.01 m about the nominal one) and the detector's pixel noise. The result line
# reports the action's jerk (rms, in units of the caps; notebook 08).
# Each change re-runs a short episode (a few seconds) and redraws. Things to try:
#
# - prior σ 0.10 m: `trace Σ` falls on the way in, long before the grasp;
# - `w_grasp` passive: no path runs through `p_grasped` any more — no approach, no grasp;
# - `w_cam`, `p_grasped` and `Sigma_kin` passive: the `reduced` ablation of
#   notebook 08 — no view change for information, no visibility behaviour;
# - `sum`: all path gradients at once — smooth here, and usually fine; it fails where
#   paths conflict, e.g. after a heavy disturbance it re-grasps before the handle is
#   re-found and stops short (notebook 08);
# - `sum` with the step adaptation off: the summed hand gradient flips sign tick by tick
#   and the hand chatters at full rate (watch the action jerk); the steepest rule without
#   the adaptation dithers too, but less;
# - pixel noise up: the triangulation needs more views, and eventually fails.

# %% tags=["nbval-ignore-output"]
panel = drawer_panel("nominal", seed=0)
panel.show()

# %% [markdown]
# Without a live kernel (a static copy of this notebook) the panel above is empty; its
# first run, as a plain figure:

# %%
fig = panel.render_last()
plt.show()

# %% [markdown]
# Next: `08_experiments` — many trials: AICON against the planners (figs. 5c/5d) and
# the ablations (fig. 6).
