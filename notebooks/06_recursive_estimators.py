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
# # 06 · Recursive estimators in JAX
#
# *Paper §III-A (components as Bayesian filters) and §V-B (interactive perception).*
# A component of eq. (1) is a recursive estimator $\mathbf{x}_t = \mathbf{f}(\mathbf{x}_{t-1};
# \mathbf{c}_1, \dots)$. With an extended Kalman filter (EKF) the estimate is a Gaussian
# $\mathcal{N}(\mu, \Sigma)$, and because every step is a differentiable JAX function,
# a goal can depend on the **uncertainty** $\Sigma$ — and its gradient tells the robot
# how to act to learn more.
#
# **What you learn.** Components as Bayesian filters in JAX: the EKF equals the Kalman
# filter on a linear model; a likelihood weight switches a measurement on and off;
# one bearing cannot tell depth; the gradient of the posterior uncertainty with
# respect to the camera's position says where to move to triangulate.
#
# **What you need.** `01`–`02` (components, eq. 3); the Kalman filter's predict and
# update equations (mean, covariance, gain); `jax.grad`.
#
# `aicon_lite.core.estimators` provides:
#
# - `ekf_predict(belief, f, u, Q)` — $\mu' = f(\mu, u)$, $\Sigma' = F \Sigma F^\top + Q$ with $F = \partial f / \partial x$ by `jax.jacfwd`;
# - `ekf_update(belief, z, h, R, weight)` — the measurement update with a likelihood weight $w$ (gain $wK$, Joseph form), which is how an active interconnection such as `p_visible` switches a measurement on and off.

# %%
import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.patches import Ellipse

from aicon_lite.core import Gaussian, descend, ekf_predict, ekf_update, kf_predict, kf_update

# %% [markdown]
# ## 1 · Sanity check: on a linear model the EKF is the Kalman filter
#
# A cart with state (position, velocity), noisy position measurements. The EKF gets
# the models as functions, the Kalman filter as matrices; both must agree.

# %%
dt = 0.1
F = jnp.array([[1.0, dt], [0.0, 1.0]])
B = jnp.array([[0.0], [dt]])
H = jnp.array([[1.0, 0.0]])
Q, R1 = 1e-3 * jnp.eye(2), jnp.array([[0.05]])
rng = np.random.default_rng(0)
zs = jnp.asarray(np.cumsum(np.full(30, 0.1)) + rng.normal(0, 0.2, 30))[:, None]

ekf = kf = Gaussian(jnp.zeros(2), jnp.eye(2))
u = jnp.array([0.0])
err = 0.0
for z in zs:
    ekf = ekf_update(ekf_predict(ekf, lambda x, u: F @ x + B @ u, u, Q), z, lambda x: H @ x, R1)
    kf = kf_update(kf_predict(kf, F, B, u, Q), z, H, R1)
    err = max(err, float(jnp.abs(ekf.mean - kf.mean).max()), float(jnp.abs(ekf.cov - kf.cov).max()))
print("final estimate: position %.2f, velocity %.2f" % tuple(np.asarray(ekf.mean)))

# %% tags=["nbval-check-output"]
print("EKF equals the Kalman filter (max deviation < 1e-4):", err < 1e-4)
w0 = ekf_update(kf, zs[-1], lambda x: H @ x, R1, weight=0.0)
print("weight 0 ignores the measurement:", bool(jnp.allclose(w0.mean, kf.mean) and jnp.allclose(w0.cov, kf.cov)))

# %% [markdown]
# ## 2 · Bearing-only triangulation of a 3-D point
#
# A camera at $\mathbf{c}$ measures only the *direction* to a point $\mathbf{p}$:
# azimuth and elevation, $h(\mathbf{p}) = (\operatorname{atan2}(d_y, d_x),\ \operatorname{atan2}(d_z, \|d_{xy}\|))$
# with $d = \mathbf{p} - \mathbf{c}$. One viewpoint cannot tell depth: the
# measurement Jacobian is blind along the viewing ray. Our prior guesses the right
# direction at the wrong distance.

# %%
P_TRUE = jnp.array([3.0, 1.0, 0.5])
SIGMA_Z = 0.02  # rad
R = SIGMA_Z ** 2 * jnp.eye(2)
prior = Gaussian(jnp.array([1.8, 0.6, 0.3]), 0.5 * jnp.eye(3))


def bearing(p, cam):
    d = p - cam
    return jnp.array([jnp.arctan2(d[1], d[0]), jnp.arctan2(d[2], jnp.hypot(d[0], d[1]))])


@jax.jit
def observe(belief, cam, z):
    return ekf_update(belief, z, lambda p: bearing(p, cam), R)


# %% [markdown]
# ## 3 · The gradient that reduces uncertainty
#
# How uncertain will we be after the next measurement from camera position
# $\mathbf{c}$? The posterior covariance does not depend on the measured value, so
# $\operatorname{tr}\Sigma^+(\mathbf{c})$ is a differentiable function of the camera position,
# and `jax.grad` through the EKF update gives the direction that reduces it most.

# %%
def trace_after(cam, belief):
    return jnp.trace(observe(belief, cam, bearing(belief.mean, cam)).cov)


grad_trace = jax.jit(jax.grad(trace_after))
first = observe(prior, jnp.zeros(3), bearing(P_TRUE, jnp.zeros(3)))
print("after one look: trace(Σ) = %.3f, gradient at the camera:" % float(jnp.trace(first.cov)),
      np.round(np.asarray(grad_trace(jnp.zeros(3), first)), 5))

# %% [markdown]
# At the camera itself the gradient points only along the ray (moving sideways by
# $\pm\delta$ helps equally, so the first-order lateral term vanishes by symmetry).
# Anywhere else, the field of $-\nabla_{\mathbf{c}} \operatorname{tr}\Sigma^+$ turns
# sideways: **move across the line of sight to triangulate**. The gradient's size
# varies over orders of magnitude (it is huge right next to the point), so the arrows
# below all have the same length and show only the direction; the colour gives the
# size on a log scale.

# %%
gx, gy = np.meshgrid(np.linspace(-1.0, 1.5, 11), np.linspace(-1.5, 2.5, 11))
cams = jnp.stack([gx.ravel(), gy.ravel(), jnp.zeros(gx.size)], axis=1)
field = -np.asarray(jax.vmap(grad_trace, in_axes=(0, None))(cams, first))
size = np.linalg.norm(field[:, :2], axis=1)
unit = field[:, :2] / np.maximum(size, 1e-12)[:, None]
fig, ax = plt.subplots(figsize=(6.2, 4.5))
q = ax.quiver(gx.ravel(), gy.ravel(), unit[:, 0], unit[:, 1], size, angles="xy", scale_units="xy", scale=5.0,
              cmap="viridis", norm=LogNorm(vmin=max(size.min(), 1e-6), vmax=size.max()), width=0.006)
fig.colorbar(q, ax=ax, label=r"$|\nabla_c\,\mathrm{tr}\,\Sigma^+|$ (x-y part)")
ax.plot(*P_TRUE[:2], "r*", ms=14, label="true point")
ax.plot([0, P_TRUE[0]], [0, P_TRUE[1]], "k:", lw=1, label="first line of sight")
ax.set_aspect("equal"), ax.set_xlabel("camera x"), ax.set_ylabel("camera y")
ax.set_title(r"$-\nabla_c\,\mathrm{tr}\,\Sigma^+$ (camera at height 0)", fontsize=10)
ax.legend(fontsize=8, loc="lower right")
plt.show()

# %% [markdown]
# ## 4 · Static camera vs. a camera that descends the uncertainty gradient
#
# Fifteen noisy bearings each: once from a camera that stays at the origin, once
# from a camera that moves by eq. (3), $\mathbf{c} \leftarrow \mathbf{c} - k\nabla_{\mathbf{c}}
# \operatorname{tr}\Sigma^+$, with a speed cap of 0.3 per step.
#
# **The gain** `k = 50`. Right after the first noisy bearing the gradient is steep,
# and `k ∇` exceeds the cap for any gain worth using: the camera starts at the cap,
# 0.3 per step. As the point gets localised the gradient shrinks, and from then on
# the step is `k ∇`, so the gain decides how long the camera keeps moving. With
# `k = 50` it moves at the cap for five steps and then slows down, within the plot's
# range; exercise 1 varies it.

# %%
def run(policy, steps=15, seed=0):
    rng = np.random.default_rng(seed)
    belief, cam = prior, jnp.zeros(3)
    beliefs, cams = [], []
    for _ in range(steps):
        z = bearing(P_TRUE, cam) + jnp.asarray(rng.normal(0, SIGMA_Z, 2))
        belief = observe(belief, cam, z)
        beliefs.append(belief), cams.append(np.asarray(cam))
        if policy == "active":
            cam = descend(cam, grad_trace(cam, belief), gain=50.0, max_step=0.3)
    return beliefs, np.array(cams)


runs = {policy: run(policy) for policy in ("static", "active")}

# %%
def ellipse(belief, color, nsig=2.0):
    vals, vecs = np.linalg.eigh(np.asarray(belief.cov)[:2, :2])
    angle = np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1]))
    w, h = 2 * nsig * np.sqrt(np.maximum(vals[::-1], 1e-12))
    return Ellipse(np.asarray(belief.mean)[:2], w, h, angle=angle, fill=False, color=color, lw=1)


fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
for ax, (policy, (beliefs, cams)), color in zip(axes, runs.items(), ("#888888", "#4281a4")):
    for k, b in enumerate(beliefs[::2]):
        e = ellipse(b, color)
        e.set_alpha(0.3 + 0.7 * k / len(beliefs[::2]))
        ax.add_patch(e)
    ax.plot(cams[:, 0], cams[:, 1], "o-", color="#f5b800", ms=4, label="camera")
    ax.plot(*P_TRUE[:2], "r*", ms=12, label="true point")
    ax.set_xlim(-0.5, 4.0), ax.set_ylim(-2.6, 2.0), ax.set_aspect("equal")
    ax.set_title(f"{policy} camera: 2σ ellipses (x-y)", fontsize=10), ax.legend(fontsize=7)
for policy, (beliefs, _) in runs.items():
    axes[2].semilogy([float(jnp.trace(b.cov)) for b in beliefs], label=policy)
axes[2].set_xlabel("measurement"), axes[2].set_ylabel("trace Σ"), axes[2].legend()
fig.tight_layout()
plt.show()

# %% tags=["nbval-check-output"]
final = {p: b[-1] for p, (b, _) in runs.items()}
err = {p: float(jnp.linalg.norm(b.mean - P_TRUE)) for p, b in final.items()}
print("moving camera ends at least 10x less uncertain:",
      bool(jnp.trace(final["active"].cov) * 10 < jnp.trace(final["static"].cov)))
print("moving camera's estimate within 0.2 of the point:", err["active"] < 0.2,
      "| static camera's:", err["static"] < 0.2)

# %% [markdown]
# The static camera keeps its wrong depth (the ellipse stays a long needle along the
# line of sight); the camera that follows the uncertainty gradient sidesteps, and the
# needle collapses into a point at the right place. In the paper's drawer task (§V-B,
# fig. 3a–c) the same kind of gradient, through `p_visible` and the handle pose
# estimate, moves the in-hand camera to triangulate the handle before grasping —
# interactive perception emerging from gradient descent. Notebooks `07`–`08` build
# this package's drawer network and run it.
#
# ## Exercises
#
# 1. **How far sideways?** Run the active camera with `gain=5.0` and with `gain=500.0`
#    (change `descend(..., gain=...)` in `run`). How does the final `trace Σ` compare
#    with `gain=50`? *Hint:* print `jnp.trace(beliefs[-1].cov)` for each.
# 2. **Switch the camera off.** Use `ekf_update(..., weight=w)` with `w = 0.5` for
#    every measurement of the static camera. Is the final estimate more or less
#    certain, and does its depth error change? *Hint:* the weight scales the gain;
#    a static camera never learns depth, whatever the weight.
# 3. **Why not the entropy?** Replace `jnp.trace(...)` in `trace_after` by
#    `aicon_lite.core.entropy` of the posterior. Does the field still point across
#    the line of sight?
#
# <details><summary>Answers</summary>
#
# 1. The first steps are at the cap for all three gains. With `gain=5` the camera
#    slows down after two steps and ends more uncertain (final `trace Σ` about 0.013
#    against 0.0034 for 50, seed 0); with 500 it stays at the cap for eleven steps,
#    travels much further and ends less uncertain (about 0.0013). A larger gain buys
#    certainty with travel.
# 2. Slightly more uncertain (final `trace Σ` 0.44 against 0.43): each update
#    removes less covariance, but fifteen half-weighted bearings from one place still
#    pin down the direction. The depth error stays about 1.1–1.2: the needle along the
#    line of sight does not shrink with more or stronger looks from the same place.
# 3. Yes: the entropy of a Gaussian is `½ log det Σ` plus a constant, and, like the
#    trace, it shrinks most when the new bearing comes from a different direction.
#    The arrows' sizes differ (log det weighs the small axes more), their directions
#    are similar away from the line of sight.
# </details>
