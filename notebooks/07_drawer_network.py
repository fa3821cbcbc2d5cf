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
# # 07 · The drawer network (paper fig. 4)
#
# *Paper §V-A/B.* A Panda with a gripper, an in-hand RGB camera and a wrist
# force-torque sensor must open a drawer by 20 cm. The only goal is
# `g(q) = (q − 0.20 m)²` on the drawer's estimated opening `q`. There is no planner and
# no state machine: every 40 ms the robot moves along the **steepest path gradient** of
# `g` through a network of recursive estimators. This notebook takes the network apart:
# its quantities, its paths and the sub-behaviour each path stands for, which path is
# steepest at a few states of a run, the two likelihoods that switch the paths on and
# off, `p_visible` and `p_grasped`, and a panel that makes interconnections passive.
#
# Everything is computed by `aicon_lite.drawer.aicon` (the network: `network.py`, its
# functions: `components.py`; which path is which behaviour: `behaviours.py`) and drawn
# by `aicon_lite.drawer.figures`.

# %%
import dataclasses

import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

from aicon_lite.drawer.aicon import adapters as A
from aicon_lite.drawer.aicon import behaviours as B
from aicon_lite.drawer.aicon import geometry as G
from aicon_lite.drawer.aicon.controller import prior_belief
from aicon_lite.drawer.aicon.network import REDUCED, build
from aicon_lite.drawer.aicon.params import DEFAULT
from aicon_lite.drawer.env import DrawerEnv
from aicon_lite.drawer.experiments import condition, run_episode
from aicon_lite.drawer.figures import curves as CV
from aicon_lite.drawer.figures import network as FN
from aicon_lite.drawer.perception import detect_handle
from aicon_lite.drawer.scene import HANDLE_RADIUS
from aicon_lite.widgets import drawer_panel

net = build()  # the compiled network (two unrolled ticks), cached per process

# %% [markdown]
# ## The quantities
#
# Components are recursive estimators (`x_ee`: end-effector pose, `x_hand`: hand
# opening, `x_drawer` with `Sigma_drawer`: the handle position, one robust Gaussian
# filter with two outputs; `x_kin` with `Sigma_kin`: the drawer joint `(φ, θ, q, p)`:
# axis direction, opening, closed handle position). Connections are the active
# interconnections: `p_visible` and `p_grasped`, and the weights they set, `w_cam` (how
# much a camera bearing updates the handle) and `w_grasp` (how much the EE's motion
# moves the handle and the joint).

# %% tags=["nbval-check-output"]
for kind in ("action", "sensed", "component", "connection", "goal"):
    print(f"{kind:10s}", ", ".join(q.name for q in net.spec.of_kind(kind)))
print("active interconnections (connection, regime input):", net.regimes)

# %% [markdown]
# ## Fig. 4 regenerated
#
# Squares are actions, diamonds sensors, circles components, hexagons connections, the
# star the goal. Dash-dotted edges are **regime inputs** (what makes an interconnection
# *active*), curved edges read the previous tick. As in the paper the eleven sensed
# inputs are drawn as four sensors: `z_ee` (proprioception), `z_hand` (the hand's
# command, its finger opening and the grasp evidence read from it), `z_ft` (contact
# evidence of the wrist sensor) and `z_rgb` (the camera's detection); the calibration
# and the target `q*` (`calib`, `target`) feed many nodes and are left out. One path
# per sub-behaviour is drawn in colour:

# %%
fig, ax = plt.subplots(figsize=(13, 6.5))
FN.draw_drawer_network(net=net, ax=ax, title="the drawer network with one path per sub-behaviour")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## The paths and what they do
#
# Unrolled over two ticks the network has many paths from an action to `g`; each is a
# product of local Jacobians (eq. 4). `behaviours.behaviour` names the sub-behaviour of
# a path from the quantities it passes in each tick, in the paper's terms (§V-B):

# %% tags=["nbval-check-output"]
table = B.path_table(net)
print(len(table), "paths;", {b: sum(1 for *_, bb in table if bb == b) for b in B.BEHAVIOURS})
reps = B.representative_paths(net)
for b, k in reps.items():
    print(f"\n{b:12s} path {k:3d}: {table[k][1]}\n{'':12s} {B.BEHAVIOUR_TEXT[b]}")

# %% [markdown]
# - **pull** (`a_ee → x_kin ⇒ x_kin → g`): while the handle is held, the commanded EE
#   velocity moves the joint estimate, with a gain equal to the grasp of the previous
#   tick. An ungrasped robot gets (almost) no pull gradient.
# - **approach** (`a_ee → x_ee → p_grasped → w_grasp ⇒ x_kin → g`): moving the EE
#   towards the grasp pose raises `p_grasped`; the *next* tick's (nominal) pull then
#   moves `q`. This is a subgoal that no one wrote down.
# - **grasp** (`a_hand → x_hand → p_grasped …`): closing the hand raises `p_grasped`
#   only when the fingers are around the bar.
# - **view change** (`a_ee → x_ee → Sigma_drawer → p_grasped …`): the covariance after
#   the next bearing depends on where the camera is; a smaller `Sigma_drawer` raises
#   the *expected* grasp quality. Moving sideways triangulates the handle.
# - **visibility** (`a_ee → x_ee → p_visible → w_cam → Sigma_drawer …`): a bearing only
#   helps if the handle is in view, so turning the camera towards it is worth it.
#
# Every other path is a longer variant of one of these (e.g. through `x_drawer` in the
# second tick instead of `x_kin`). The full list, by behaviour:

# %%
for b in B.BEHAVIOURS:
    print(f"--- {b}")
    for k, label, bb in table:
        if bb == b:
            print(f"{k:4d}  {label}")

# %% [markdown]
# The representative paths, one per panel:

# %%
fig = FN.draw_paths(list(reps.values()), net=net, titles=[f"{b} (path {k})" for b, k in reps.items()], ncols=2)
plt.show()

# %% [markdown]
# ## Which path is steepest, and when
#
# All paths always exist; what changes with the state is their gradient norms. One
# nominal MuJoCo episode (the loop of `08_drawer_run`), and at one tick in the middle of
# each of its phases every path's norm, coloured by its behaviour. The steepest one
# (eq. 4) is outlined: it is the one the robot follows in that tick.

# %%
sc, target = condition("nominal")
log = run_episode("aicon", sc, seed=0, target=target, time_limit=20.0)
print(B.describe_run(log))

# %%
ts = log.column("t")
moments = {}
for t0, t1, b in B.behaviour_timeline(log):
    moments.setdefault(b, int(np.argmin(np.abs(ts - (t0 + t1) / 2))))
colors = [B.BEHAVIOUR_COLORS[b] for *_, b in table]
fig, axes = plt.subplots(len(moments), 1, figsize=(11, 2.1 * len(moments)), sharex=True, squeeze=False)
for ax, (b, i) in zip(axes[:, 0], moments.items()):
    tick = log.ticks[i]
    norms, win = np.maximum(np.asarray(tick["norms"]), 1e-12), int(tick["path"])
    ax.bar(range(len(norms)), norms, color=colors)
    ax.bar([win], [norms[win]], color=colors[win], edgecolor="k", linewidth=1.5)
    ax.set_yscale("log")
    ax.set_ylim(1e-8, None)
    ax.set_ylabel("‖gradient‖")
    ax.set_title(f"t = {tick['t']:.2f} s: steepest path {win}, {B.behaviour(net.paths[win])}", fontsize=9)
axes[-1, 0].set_xlabel("path index")
axes[0, 0].legend(handles=[plt.Rectangle((0, 0), 1, 1, color=B.BEHAVIOUR_COLORS[b]) for b in B.BEHAVIOURS],
                  labels=list(B.BEHAVIOURS), fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
fig.tight_layout()
plt.show()

# %%
for b, i in moments.items():
    tick = log.ticks[i]
    win = int(tick["path"])
    print(f"t = {tick['t']:5.2f} s  p_grasped = {tick['p_grasped']:.2f}  p_visible = {tick['p_visible']:.2f}\n"
          f"   steepest: {table[win][1]}\n   {b}: {B.BEHAVIOUR_TEXT[b]}")

# %% [markdown]
# The sub-behaviours are not programmed phases: the same 80 products of Jacobians are
# evaluated every tick, and the likelihoods decide which is largest. Far from the handle
# `p_grasped` is near zero and so is the pull path's gain (the grasp of the tick
# before): moving the EE towards the grasp pose, which raises `p_grasped`, is steepest.
# At the grasp pose only the hand can still raise `p_grasped`; once the handle is held,
# pulling moves `q` directly.

# %% [markdown]
# ## `p_visible`: is the handle inside the field of view?
#
# `p_visible` compares the angle of the (previous) handle estimate, seen from the
# camera, with the field of view: a product of two soft windows, each `vis_margin` =
# 0.9 of the half field of view wide (0.61 rad horizontally, 0.48 rad vertically for the
# 128 × 96 camera), and a factor for "in front of the lens". Outside the window the value
# falls off like a Cauchy tail, not exponentially: its gradient still points back into
# view from far outside, which is what makes the visibility path work.

# %%
angles = np.linspace(-1.4, 1.4, 281)
hx, hy = CV.visible_window()
fig, axes = plt.subplots(1, 2, figsize=(12, 3.6))
for axis, col, h in (("x", "C0", hx), ("y", "C3", hy)):
    p, dp = CV.p_visible_curve(angles, depth=0.4, axis=axis, grad=True)
    name = "horizontal" if axis == "x" else "vertical"
    axes[0].plot(angles, p, color=col, label=name)
    axes[1].semilogy(angles, np.abs(dp) + 1e-12, color=col, label=name)
    for ax in axes:
        ax.axvline(h, color=col, lw=0.8, alpha=0.5)
        ax.axvline(-h, color=col, lw=0.8, alpha=0.5)
for ax in axes:
    ax.set_xlabel("handle angle from the optical axis (rad)")
axes[0].set_ylabel("p_visible")
axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
axes[1].set_ylabel("|d p_visible / d angle|")
axes[1].set_ylim(1e-4, 1e2)
axes[1].set_title("the gradient never vanishes outside the view (window edges: thin lines)", fontsize=9)
fig.tight_layout()
plt.show()

# %% tags=["nbval-check-output"]
for a in (0.0, 0.3, 0.6, 1.0, 1.3):
    p, dp = CV.p_visible_curve([a], depth=0.4, axis="x", grad=True)
    print(f"angle {a:.1f} rad: p_visible = {p[0]:.3f}, d p / d angle = {round(float(dp[0]), 3) + 0.0:+.3f}")

# %% [markdown]
# In decisions `p_visible` is `w_cam`: a bearing updates the handle only as far as the
# handle is believed in view. In estimation ticks the detector's own flag replaces it.
# That is the **active interconnection** between the camera and the handle estimator:
# its regime input `p_visible` is one of the two that the `reduced` ablation freezes
# (`REDUCED`; the other, `Σ_drawer` in `p_grasped`, follows).

# %% tags=["nbval-check-output"]
print("reduced ablation, made passive:", REDUCED, "| paths left:", int(net.enabled(REDUCED).sum()), "of",
      len(net.paths))

# %% [markdown]
# ## `p_grasped`: how good a grasp would the EE have here?
#
# In a decision, `p_grasped` is the **expected grasp quality** of the EE pose under the
# handle belief `N(x_drawer, Σ_drawer)`: a tolerance kernel `T` (1 cm across the bar,
# 1.2 cm along the axis, 3 cm along the bar) integrated against the belief,
# `sqrt(det T / det(T + Σ)) / (1 + dᵀ (T + Σ)⁻¹ d)`, times an orientation term and a
# hand term (open hand far from the bar, closed hand around it). In estimation ticks
# the hand's evidence replaces it (fingers stopped at the bar's width).
#
# Below, the EE sits at the nominal scenario's grasp pose, in its start orientation,
# and is moved away along three directions; then the belief gets wider; then the hand
# closes.

# %%
sc, _ = condition("nominal")
env = DrawerEnv(sc, seed=0)
obs0, info0 = env.reset(0, sc)
env.close()
setup = CV.grasp_setup(obs0, info0)
d = np.linspace(-0.08, 0.08, 161)
fig, axes = plt.subplots(1, 3, figsize=(15, 3.6))
for name in setup.directions:
    axes[0].plot(d * 100, CV.p_grasped_curve(setup, d, name), label=name)
axes[0].set_title("open hand, certain handle (Σ = 0)", fontsize=9)
for s in (0.0, 0.005, 0.01, 0.02, 0.05):
    axes[1].plot(d * 100, CV.p_grasped_curve(setup, d, "vertical", sigma=s), label=f"σ = {s * 100:.1f} cm")
axes[1].set_title("vertical offset, Σ_drawer = σ² I", fontsize=9)
h = np.linspace(0, 1, 101)
for off in (0.0, 0.005, 0.01, 0.03):
    axes[2].plot(h, CV.p_grasped_curve(setup, off, "vertical", hand=h), label=f"{off * 100:.1f} cm off")
axes[2].set_title("candidate hand state (0 closed .. 1 open)", fontsize=9)
axes[2].set_xlabel("x_hand")
for ax in axes[:2]:
    ax.set_xlabel("distance from the grasp pose (cm)")
for ax in axes:
    ax.set_ylabel("p_grasped (predicted)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
fig.tight_layout()
plt.show()

# %% tags=["nbval-check-output"]
for s in (0.0, 0.01, 0.05):
    p0 = CV.p_grasped_curve(setup, [0.0], sigma=s)[0]
    closed = CV.p_grasped_curve(setup, [0.0], sigma=s, hand=0.0)[0]
    far = CV.p_grasped_curve(setup, [0.03], sigma=s, hand=0.0)[0]
    print(f"σ = {s * 100:3.0f} cm: at the grasp pose open {p0:.3f}, closed {closed:.3f}; closed 3 cm off {far:.4f}")

# %% [markdown]
# Three lessons, each a path of the network:
#
# 1. `p_grasped` rises towards the grasp pose from every direction: its gradient
#    w.r.t. the EE position is the **approach** path.
# 2. With an uncertain handle the peak is low and wide (`σ = 5 cm`): grasping now is
#    worth little, but *shrinking Σ* raises the peak. The camera pose shapes Σ after the
#    next bearing, which is the **view change** path: triangulation, never programmed.
# 3. Closing the hand helps only with the fingers around the bar (right panel): the
#    **grasp** path wins only at the end of the approach.
#
# `p_grasped` then sets `w_grasp`: the gain with which EE motion moves the handle and
# the joint (the **pull** path). That is the second active interconnection.
#
# Lesson 2 makes `Σ_drawer` the regime input of `p_grasped`: the belief's uncertainty
# switches how much a grasp attempt is worth now. The goal reads the joint's *mean*
# only, so a decision values information only where it makes the grasp likelier
# (`Σ_drawer → p_grasped`). The `reduced` ablation freezes `Σ_drawer` in `p_grasped`
# together with `p_visible` in `w_cam`; what remains are the approach, grasp and pull
# paths, with no behaviour that changes the viewpoint for information.

# %% [markdown]
# ## What the camera gives: one bearing, no depth
#
# The world renders the in-hand camera, the detector thresholds the handle's orange,
# takes the mask's centroid and back-projects it to a unit ray in the camera frame
# (`obs.detection`). The estimator only ever sees that ray (and the robot's own pose);
# the world's ground truth (`info`) is drawn here for comparison only. Under the
# *uncertain* scenario's prior (handle off by ~11 cm, σ = 10 cm) the ray passes near
# the true handle, but says nothing about where along it the handle is.

# %%
sc, _ = condition("uncertain")
env = DrawerEnv(sc, seed=0)
obs, info = env.reset(0, sc)
mean, cov, *_ = prior_belief(env.scenario, info)
fig = CV.draw_camera_view(obs, info, prior=(mean, cov))
plt.show()
env.close()

# %% tags=["nbval-check-output"]
det = obs.detection
pc, Rc = obs.camera_pose()
ray_w = Rc @ np.asarray(det.ray)
v = info.handle_pos - pc
perp = np.linalg.norm(v - (v @ ray_w) * ray_w)
print("detected:", det.detected, "| truncated:", det.truncated, "| area (px):", det.area)
print(f"true handle {perp * 100:.1f} cm off the ray at depth {v @ ray_w:.2f} m; "
      f"prior mean {np.linalg.norm(mean - info.handle_pos) * 100:.1f} cm off the truth")

# %% [markdown]
# Depth along the ray is what a second bearing from another viewpoint resolves (see
# `06_recursive_estimators` for bearing-only triangulation and the gradient of
# `tr Σ` w.r.t. the camera). In the drawer network that gradient is the view-change
# path, and it competes with approach, grasp and pull through `p_grasped`.
#
# ## Close up: the bar cut by the image side
#
# Within ~20 cm the in-hand camera no longer sees the whole bar (14 cm): the blob is cut
# by a side of the image. The estimator's camera model
# (`aicon_lite.drawer.aicon.geometry.segment_view`) takes this into account instead of
# discarding the view:
#
# * the mask's centroid is modelled as the centroid of the bar's *visible part*, so a
#   cut bar still gives a bearing that moves with the bar;
# * in `segment` perception the bar's *other* end, still in view, is a known point of a
#   known object: the detector reports the bearing of the blob's extreme pixel on the
#   uncut side (`det.end_ray`, `det.end_side`), and the model's end point (plus the cap's
#   radius) predicts it. Because the camera sits 6 cm to the side of the fingers, that
#   end's ray keeps turning as the hand moves in: parallax that corrects a depth error
#   along the line of sight right up to the grasp.

# %%
env = DrawerEnv(condition("nominal")[0], seed=0)
_, info = env.reset(0)
axis = info.drawer_axis
bar = np.cross(axis, [0.0, 0.0, 1.0])
bar /= np.linalg.norm(bar)
pos = info.handle_pos + 0.10 * axis - 0.06 * bar                 # 10 cm in front, 6 cm to the side
z = -axis
x = np.cross(z, [0.0, 0.0, 1.0])
x /= np.linalg.norm(x)
R = np.column_stack([x, np.cross(z, x), z])                      # looking along the axis, level
img, _, _ = env.render_probe(pos, R)
det = detect_handle(img, env.camera)
probe = dataclasses.replace(env.camera, ee_to_cam_pos=(0.0, 0.0, 0.0), ee_to_cam_rot=tuple(map(tuple, np.eye(3))))
c, share, a, b = G.segment_view(jnp.asarray(info.handle_pos, jnp.float32), jnp.asarray(axis, jnp.float32),
                                jnp.asarray(np.concatenate([pos, np.zeros(3)]), jnp.float32),
                                jnp.asarray(A.calib_vector(R, probe)), DEFAULT.bar_half, DEFAULT.bar_radius)
cam = env.camera
px = lambda n: np.array([cam.fx * float(n[0]) + cam.cx, cam.fy * float(n[1]) + cam.cy])  # noqa: E731
end = px(a) if (px(a)[0] - px(b)[0]) * det.end_side > 0 else px(b)
u = (px(b) - px(a)) / np.linalg.norm(px(b) - px(a)) * np.sign(px(b)[0] - px(a)[0])
end = end + det.end_side * HANDLE_RADIUS / (R.T @ (info.handle_pos - pos))[2] * cam.fx * u
fig, ax = plt.subplots(figsize=(5.5, 4.2))
ax.imshow(img)
ax.plot(*det.pixel, "x", color="w", ms=10, mew=2, label="detected centroid")
ax.plot(*px(c), "+", color="y", ms=14, mew=2, label="model: centroid of the visible part")
ax.plot(*cam.project(np.asarray(det.end_ray)), "o", mfc="none", mec="c", ms=12, mew=2, label="detected visible end")
ax.plot(*end, "+", color="m", ms=14, mew=2, label="model: end at the true handle")
ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
ax.set_title(f"in-hand view 10 cm from the handle ({share:.0%} of the bar in view, as modelled)", fontsize=9)
plt.show()
env.close()

# %% tags=["nbval-check-output"]
print("truncated:", det.truncated, "| visible end on the", "right" if det.end_side > 0 else "left", "side")
print(f"centroid vs model: {np.linalg.norm(np.asarray(det.pixel) - px(c)):.1f} px; "
      f"visible end vs model: {np.linalg.norm(cam.project(np.asarray(det.end_ray)) - end):.1f} px")

# %% [markdown]
# ## Try it: the drawer panel
#
# The panel runs a short nominal episode and redraws its log after every change. The
# toggles make the active interconnections passive: `w_cam` (its regime input
# `p_visible`: the camera's weight no longer depends on where the camera looks) and
# `p_grasped` (its regime input `Σ_drawer`: the grasp quality no longer depends on how
# certain the handle is); both together are the `reduced` ablation. `sum` descends the
# sum of all path gradients instead of the steepest one. The sliders change the handle
# prior's σ (the mean one σ off; 0.10 m is the *uncertain* condition's prior) and the
# detector's pixel noise; `bearing` perception drops the visible end of a cut bar.
# Things to try:
#
# - prior σ 0.10 m: `trace Σ_drawer` falls on the way in, long before the grasp;
# - `w_cam` and `p_grasped` passive: no view-change or visibility path can win;
# - `sum`: all path gradients at once, no single winner;
# - the step adaptation off: every step at the speed cap, and the hand dithers.

# %% tags=["nbval-ignore-output"]
panel = drawer_panel("nominal", seed=0)
panel.show()

# %% [markdown]
# Without a live kernel (a static copy of this notebook) the panel above shows its first
# run as a picture. The sum ablation on the same episode, as a plain figure:

# %%
fig = panel.static(mode="sum")
plt.show()

# %% [markdown]
# Next: `08_drawer_run`: the network in closed loop in MuJoCo, its video, its log, a
# heavy disturbance and the potential field of fig. 3.
