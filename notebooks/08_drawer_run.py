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
# # 08 · A full MuJoCo drawer run (paper fig. 3)
#
# *Paper §V-B.* The network of `07_drawer_network` in closed loop. Every 40 ms the
# controller updates its estimators from the world's **observation** (the arm's joint
# angles, the hand, the wrist force sensor and the in-hand camera; never the true
# handle), computes every path gradient of `g(q) = (q − 0.20 m)²` and moves along the
# steepest one (eq. 4). This notebook watches one episode, reads its run log (which
# path won when, the `q` estimate against the true `q`, `trace Σ_drawer`, `p_visible`,
# `p_grasped`), takes the drawer out of the robot's hand (a heavy disturbance), and
# draws the potential field of fig. 3 from one run.
#
# Fast mode (`AICON_FAST=1`): the *nominal* condition. Full mode: the *uncertain* one
# (the handle prior off by about 11 cm, σ = 10 cm, pixel and image noise).

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Image, Video, display

from aicon_lite import fast_mode
from aicon_lite.drawer.aicon import behaviours as B
from aicon_lite.drawer.env import DrawerEnv
from aicon_lite.drawer.experiments import condition, run_episode
from aicon_lite.drawer.figures import network as FN
from aicon_lite.drawer.figures import potential as PT
from aicon_lite.drawer.figures import runs as RU
from aicon_lite.drawer.render import still

FAST = fast_mode()
CONDITION = "nominal" if FAST else "uncertain"
TIME_LIMIT = 20.0 if FAST else 30.0  # simulated s; the run stops earlier once the drawer has settled at 20 cm
print("condition:", CONDITION, "| time limit:", TIME_LIMIT, "s of simulation")

# %% [markdown]
# ## What the robot sees
#
# The world at reset, from an overview camera (for us), with the in-hand camera's
# 128 × 96 image in the corner (for the robot). The detector finds the handle's orange
# in that image; the estimator gets the bearing of the blob's centroid, not the pixels.

# %%
sc, target = condition(CONDITION)
env = DrawerEnv(sc, seed=0)
obs, info = env.reset(0, sc)
fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [4, 3]})
axes[0].imshow(still(env, 640, 480))
axes[0].set_title("seed 0 at reset: overview, and the in-hand camera (top right)", fontsize=9)
axes[1].imshow(obs.image)
if obs.detection.detected:
    axes[1].plot(*obs.detection.pixel, "x", color="w", ms=10, mew=2)
axes[1].set_title("the in-hand camera's image; ×: the detected centroid", fontsize=9)
for ax in axes:
    ax.set_axis_off()
fig.tight_layout()
plt.show()
env.close()

# %% tags=["nbval-check-output"]
print("observation fields:", ", ".join(f for f in obs.__dataclass_fields__ if f != "camera"))
print("handle detected:", obs.detection.detected, "| in-hand image:", obs.image.shape)

# %% [markdown]
# ## One episode, with video
#
# `run_episode` is the loop of the experiments: reset the world, give the controller
# the condition's *prior* (the true closed handle plus the condition's stated offset),
# then every tick `controller.step(obs)` and `env.step(twist, hand rate)`. Success: the
# true opening within 2 cm of 20 cm at the end. (The first run compiles the network,
# a few seconds; later runs reuse it.)

# %%
out_dir = Path(tempfile.mkdtemp(prefix="aicon_drawer_run_"))
log = run_episode("aicon", sc, seed=0, time_limit=TIME_LIMIT, target=target, video=str(out_dir / "run.mp4"),
                  render_every=3)
print(B.describe_run(log))
print("reason:", log.reason)

# %% [markdown]
# The video: the overview with the in-hand camera in the corner, every third tick; the
# caption under it names the steepest path's sub-behaviour at that moment, in its colour.

# %% tags=["nbval-ignore-output"]
video = next(iter(sorted(out_dir.glob("run.*"))))
display(Video(str(video), embed=True, width=640) if video.suffix == ".mp4" else Image(filename=str(video)))

# %% [markdown]
# ## Estimates against the truth
#
# The run log, top to bottom: the behaviour of the steepest path in every tick
# (colours as in `07`); the true opening and its estimate; the handle's uncertainty;
# the two likelihoods that switch the paths on and off. Shaded: the hand truly holds the
# handle (ground truth, drawn for the reader; the controller never sees it).

# %%
fig = RU.plot_run(log)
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
# ## The steepest path over time
#
# Which sub-behaviour won, as phases (a phase must last 5 ticks; shorter flickers join
# the phase before), and the share of ticks each won:

# %%
for t0, t1, b in B.behaviour_timeline(log):
    print(f"{t0:5.2f} – {t1:5.2f} s  {b}")
print({b: f"{v:.0%}" for b, v in B.behaviour_shares(log).items()})

# %% [markdown]
# Reading it: the robot **approaches** (a path through `p_grasped`) until the EE is at
# the grasp pose, **closes the hand** (the `a_hand` path wins once the fingers are around
# the bar), and **pulls** once `p_grasped` is high: the pull path's gain is the grasp
# of the tick before, so it wins only after the grasp is real. No phase flag switched
# anything; the likelihoods changed the path norms.
#
# The same run by its individual paths (every path that won at least once):

# %%
fig, ax = plt.subplots(figsize=(10, 2.6))
RU.plot_path_timeline(log, ax, rows="path")
ax.set_xlabel("t (s)")
fig.tight_layout()
plt.show()

# %% [markdown]
# Fig. 4 with the steepest path drawn, once per phase of the run (the path that won
# most often in that phase):

# %%
segs = B.segment_paths(log)
fig = FN.draw_paths([p for *_, p in segs], titles=[f"{t0:.1f}–{t1:.1f} s: {b} (path {p})" for t0, t1, b, p in segs],
                    ncols=min(3, len(segs)))
plt.show()

# %% [markdown]
# ## Uncertainty, then a heavy disturbance
#
# The *uncertain-heavy* condition has both: the prior is 10 cm off the handle (the
# `uncertain` condition's prior and sensor noise), and shortly after the grasp, once the
# drawer is a few centimetres open, the world forces the gripper open and pushes the
# drawer shut.
# Nothing in the controller knows about this event. The grasp evidence drops,
# `p_grasped` collapses, the handle and `q` beliefs widen, and the steepest path
# changes: find the handle again, grasp anew, pull (the paper's behaviour e). Whether
# this seed makes it within the 30 s limit is printed below the figure;
# `09_experiments` counts over many seeds.

# %%
sc_h, target_h = condition("uncertain-heavy")
heavy = run_episode("aicon", sc_h, seed=0, target=target_h)
fig = RU.plot_run(heavy)
plt.show()

# %%
m = B.perception_metrics(heavy)
print(B.describe_run(heavy))
print("the disturbance took the handle:", m.regrasped is not None, "| grasped again:", m.regrasped,
      "| handle seen again before that:", m.seen_before_regrasp)
print("outcome:", heavy.reason)

# %% [markdown]
# ## The potential field of fig. 3
#
# Freeze the controller's belief at a moment of a run, move only the EE position over a
# grid in the world xz plane (y and orientation as they are) and ask at every grid
# point: which path is steepest, and where does it send the EE?
# (`aicon_lite.drawer.figures.potential`: the controller's own decision, eq. 4, on the
# estimator's state only.) Arrows are the chosen EE direction in xz, coloured by the
# winning path's behaviour, faint where the gradient is shallow.
#
# As in the paper, the run has uncertainty and a heavy disturbance: the one above (same
# seed, so the same run),
# one panel in the middle of each of its phases, up to seven.

# %%
moments = [round((t0 + t1) / 2, 2) for t0, t1, _ in B.behaviour_timeline(heavy)][:7]
snaps = PT.snapshots("uncertain-heavy", seed=0, moments=moments, n=9 if FAST else 15)
fig = PT.draw_snapshots(snaps, title="fig. 3 regenerated: the steepest EE direction on an xz grid, uncertain "
                                     "prior and heavy disturbance, seed 0")
plt.show()

# %%
for s, (t0, t1, b) in zip(snaps, B.behaviour_timeline(heavy)):
    cells = {x: int((s.B == x).sum()) for x in (*B.BEHAVIOURS, "sum") if (s.B == x).any()}
    print(f"t = {s.t:5.2f} s (phase: {b:11s}) grid cells by behaviour: {cells}")

# %% [markdown]
# The field is not fixed: it is recomputed from the estimates every tick, so it changes
# as the robot learns and as the world changes (the paper's "adaptive potential
# field"). Before the grasp, approach arrows converge on the handle estimate, with
# view-change cells among them while the belief is still wide (panel a); once
# grasped, pull arrows point along the estimated drawer axis everywhere; after the
# drawer is taken away, the grid shows whichever behaviour the widened belief makes
# steepest.
#
# Next: `09_experiments`: many trials, AICON against the planners (figs. 5c/5d) and
# the ablations (fig. 6).
