# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Assignment 5 · The drawer's visibility subgoal: `p_visible`
#
# *Paper §V-A/B, eq. 2.* In the drawer network the camera's bearing updates the handle
# estimate with the weight `w_cam`. In a decision `w_cam` is `p_visible`, the likelihood
# that the handle is in the camera's field of view: `w_cam` is an **active
# interconnection** (eq. 2) and `p_visible` its **regime input**. While the handle is out
# of view, a bearing would tell the robot nothing, so moving the camera *within* the
# regime hardly reduces the handle's uncertainty; what remains is the gradient through
# the regime input, `a_ee → x_ee → p_visible → w_cam → Σ_drawer`: turn the camera
# towards the handle. That path is the **visibility** sub-behaviour of §V-B, a subgoal
# nobody programmed. It exists only if `p_visible` has a gradient where the handle is
# *not* in view, also far from it. In this assignment you write `p_visible` so that it
# does, and check the subgoal in a small network.
#
# **The geometry** (given, `aicon_lite.drawer.aicon.geometry`, imported as `G`):
#
# - `G.centre_angles(x_drawer, x_ee, calib) -> (ax, ay, z)`: the angles (rad) of the
#   camera ray to the point `x_drawer` from the optical axis, horizontal and vertical
#   (`arctan2(v_x, v_z)`, `arctan2(v_y, v_z)` of the point `v` in the camera frame, with
#   `v_z` clamped to at least 1 mm), and its depth `z = v_z` (m, unclamped; negative
#   behind the camera);
# - `G.to_cam(x, x_ee, calib)`: a world point in the camera frame (x right, y down, z
#   along the optical axis). The camera sits on the hand, offset and tilted: its frame
#   is neither the world's nor the hand's;
# - `G.image_bounds(calib) -> (tx, ty, f)`: the image's half extents in normalised image
#   coordinates (`tan` of the half fields of view) and the focal length.
#
# `x_ee = (p, r)` (6,) is the EE position (m) and rotation vector; `calib` (24,) the
# robot's calibration (given below as `CALIB`); `par` the network's
# `DrawerParams` (`par.vis_margin`, `par.vis_soft`, `par.front_min`).
#
# **Your task.** Two functions:
#
# 1. `soft_window(a, half, soft)`: 1 inside `|a| < half`, a heavy (Cauchy) tail outside.
#    With the smooth excess of `|a|` over `half`,
#    `e = softplus(4 (sqrt(a² + 1e-8) − half) / soft) · soft / 4` (about
#    `max(|a| − half, 0)`, smooth at the edge and at `a = 0`), the window is
#    `1 / (1 + (e / soft)²)`.
# 2. `p_visible(x_drawer, x_ee, calib, par=DEFAULT)`: the product of three soft windows:
#    the horizontal angle `ax` with half width `par.vis_margin · arctan(tx)`, the vertical
#    angle `ay` with half width `par.vis_margin · arctan(ty)` (both with softness
#    `par.vis_soft`), and "in front of the camera", the window of
#    `max(par.front_min − z, 0)` with half width 0 and softness 0.03 m (close to 1 for a
#    handle at least `front_min` in front of the camera, small behind it; with half width
#    0 the smooth excess is never quite 0, so `p_visible` peaks at about 0.97).
#
# Use `jax.numpy` (the functions are differentiated); do not call
# `aicon_lite.drawer.aicon.components` (only the hidden tests import it, as the reference).
#
# Before you write it: why a Cauchy tail? The logistic window
# `sigmoid(−(|a| − half) / soft)` looks just as reasonable. Compare the two gradients
# at `|a| = half + 1 rad`.
#
# **Grading** (12 points; a cell scores its points when it runs without error):
#
# 1. `soft_window`: its values, and a gradient that points back inside from far out (3);
# 2. `p_visible`: its values at sampled poses against a reference, symmetric, small
#    behind the camera (3);
# 3. the gradient of `p_visible` w.r.t. the EE position points back into view, also from
#    far outside the field of view (3);
# 4. in a small network: the visibility path is the steepest while the handle is out of
#    view and the belief uncertain, zero in view, gone when `w_cam` is passive; in
#    closed loop the camera turns until the handle is in view (3).

# %% nbgrader={"grade": false, "grade_id": "imports", "locked": true, "schema_version": 3, "solution": false, "task": false}
import functools

import jax
import jax.numpy as jnp
import numpy as np

from aicon_lite.core import Network, descend, prev
from aicon_lite.core import linalg as L
from aicon_lite.drawer.aicon import geometry as G
from aicon_lite.drawer.aicon.params import DEFAULT


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [k for k in range(3) if k != axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


#: the EE orientation at reset: the approach axis (TCP z) along world +x, TCP y up
R0 = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
#: the in-hand camera: 6 cm beside the fingers, 8 cm behind the TCP, tilted 0.2 rad towards the fingers,
#: 128 x 96 px with a 55 deg vertical field of view
_F = 48.0 / np.tan(np.radians(27.5))
CALIB = jnp.asarray(np.concatenate([R0.ravel(), [-0.06, 0.0, -0.08], (_rot(2, np.pi) @ _rot(1, -0.2)).ravel(),
                                    [64.0 / _F, 48.0 / _F, _F]]), jnp.float32)
X_EE = jnp.array([0.35, 0.0, 0.45, 0.0, 0.0, 0.0])     #: an EE pose in front of the cabinet
HALF = (DEFAULT.vis_margin * float(np.arctan(64.0 / _F)), DEFAULT.vis_margin * float(np.arctan(48.0 / _F)))


@jax.jit
def handle_at(ax, ay, depth, x_ee=X_EE) -> jax.Array:
    """The world point (3,) seen at the angles (ax, ay) rad from the optical axis, ``depth`` m from the camera."""
    pc, Rc = G.camera_pose(x_ee, CALIB)
    v = jnp.stack([jnp.tan(ax), jnp.tan(ay), jnp.ones(())])
    return pc + Rc @ (depth * v / jnp.linalg.norm(v))


#: the angles (ax, ay) and depth of a point seen from an EE pose (compiled once)
angles = jax.jit(lambda x, x_ee: G.centre_angles(x, x_ee, CALIB))


# %% nbgrader={"grade": false, "grade_id": "window", "locked": false, "schema_version": 3, "solution": true, "task": false}
def soft_window(a, half, soft):
    """1 inside ``|a| < half``; outside the Cauchy tail ``1 / (1 + (e/soft)^2)`` of the smooth excess ``e``."""
    ### BEGIN SOLUTION
    e = jax.nn.softplus((jnp.sqrt(a * a + 1e-8) - half) / soft * 4.0) * soft / 4.0
    return 1.0 / (1.0 + (e / soft) ** 2)
    ### END SOLUTION


# %% nbgrader={"grade": false, "grade_id": "p_visible", "locked": false, "schema_version": 3, "solution": true, "task": false}
def p_visible(x_drawer, x_ee, calib, par=DEFAULT):
    """Likelihood that the handle centre ``x_drawer`` (3,) is in view of the camera at ``x_ee`` (6,)."""
    ### BEGIN SOLUTION
    ax, ay, z = G.centre_angles(x_drawer, x_ee, calib)
    tx, ty, _ = G.image_bounds(calib)
    front = soft_window(jax.nn.relu(par.front_min - z), 0.0, 0.03)
    return front * soft_window(ax, par.vis_margin * jnp.arctan(tx), par.vis_soft) * \
        soft_window(ay, par.vis_margin * jnp.arctan(ty), par.vis_soft)
    ### END SOLUTION


# %% [markdown]
# ## Look at your window
#
# Your window and its gradient over the angle, next to the logistic window. Where
# does the logistic window's gradient go beyond about half a radian outside?

# %%
import matplotlib.pyplot as plt

_a = jnp.linspace(-2.0, 2.0, 401)
fig, axes = plt.subplots(1, 2, figsize=(9, 3))
for f, lab in ((lambda a: soft_window(a, HALF[0], DEFAULT.vis_soft), "soft_window (Cauchy tail)"),
               (lambda a: jax.nn.sigmoid(-(jnp.abs(a) - HALF[0]) / DEFAULT.vis_soft), "logistic")):
    axes[0].plot(_a, jax.jit(jax.vmap(f))(_a), label=lab)
    axes[1].semilogy(_a, jnp.abs(jax.jit(jax.vmap(jax.grad(f)))(_a)) + 1e-12, label=lab)
axes[0].set_xlabel("horizontal angle (rad)")
axes[0].set_ylabel("window")
axes[1].set_xlabel("horizontal angle (rad)")
axes[1].set_ylabel("|d window / d angle|")
axes[1].set_ylim(1e-8, 10)
axes[0].legend(fontsize=8)
fig.tight_layout()

# %% [markdown]
# ## Tests: the window

# %% nbgrader={"grade": true, "grade_id": "test_window", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
w = jax.jit(jax.vmap(lambda a: soft_window(a, 0.5, 0.08)))
vals = np.asarray(w(jnp.array([0.0, 0.2, -0.3, 0.6, -0.6, 1.5])))
assert np.all(np.abs(vals[:3] - 1.0) < 1e-3), f"inside the window it should be 1, got {vals[:3]}"
assert abs(vals[3] - vals[4]) < 1e-6, f"the window should be symmetric, got {vals[3]} and {vals[4]}"
assert 0.0 < vals[5] < 0.05, f"1 rad outside it should be small but not zero, got {vals[5]}"

# %% nbgrader={"grade": true, "grade_id": "test_window_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: the formula at many angles, widths and softnesses; a gradient that points back inside, also far out
### BEGIN HIDDEN TESTS
def _ref_window(a, half, soft):
    _e = np.logaddexp(0.0, (np.sqrt(a * a + 1e-8) - half) / soft * 4.0) * soft / 4.0
    return 1.0 / (1.0 + (_e / soft) ** 2)


_ws = jax.jit(jax.vmap(soft_window, in_axes=(0, None, None)))
_as = np.linspace(-2.5, 2.5, 51)
for _half, _soft in ((0.5, 0.08), (0.3, 0.02), (0.0, 0.03)):
    _got = np.asarray(_ws(jnp.asarray(_as, jnp.float32), _half, _soft))
    np.testing.assert_allclose(_got, _ref_window(_as, _half, _soft), rtol=1e-4, atol=1e-6)
_dw = jax.jit(jax.grad(lambda a: soft_window(a, 0.5, 0.08)))
for _out in (0.2, 0.5, 1.0, 1.5):
    for _sgn in (1.0, -1.0):
        _g = float(_dw(_sgn * (0.5 + _out)))
        assert -_sgn * _g > 0.15 * 2 * 0.08 ** 2 / _out ** 3, (_out, _sgn, _g)   # the Cauchy tail's slope, roughly
### END HIDDEN TESTS

# %% [markdown]
# ## Tests: `p_visible`

# %% nbgrader={"grade": false, "grade_id": "p_visible_compiled", "locked": true, "schema_version": 3, "solution": false, "task": false}
#: your p_visible with this robot's calibration, compiled once for the tests
p_vis = jax.jit(lambda x, x_ee: p_visible(x, x_ee, CALIB))

# %% nbgrader={"grade": true, "grade_id": "test_p_visible", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
p_on_axis = float(p_vis(handle_at(0.0, 0.0, 0.4), X_EE))
p_side = float(p_vis(handle_at(1.2, 0.0, 0.4), X_EE))
assert p_on_axis > 0.95, f"a handle on the optical axis is in view: got p_visible = {p_on_axis}"
assert 0.0 < p_side < 0.05, f"a handle 1.2 rad to the side is out of view: got p_visible = {p_side}"

# %% nbgrader={"grade": true, "grade_id": "test_p_visible_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: against the reference at random poses (handle and EE), symmetric about the optical axis, small behind
### BEGIN HIDDEN TESTS
from aicon_lite.drawer.aicon.components import p_visible as _ref_p_visible

_rng = np.random.default_rng(5)
_f32 = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
_ee = _f32(np.concatenate([_rng.uniform([0.2, -0.2, 0.3], [0.5, 0.2, 0.6], (300, 3)),
                           _rng.normal(0.0, 0.4, (300, 3))], axis=1))
_x = jax.vmap(handle_at)(_f32(_rng.uniform(-1.3, 1.3, 300)), _f32(_rng.uniform(-1.3, 1.3, 300)),
                         _f32(_rng.uniform(0.1, 0.9, 300)), _ee)
_ref = jax.jit(jax.vmap(lambda x, e: _ref_p_visible(x, e, CALIB, DEFAULT)))(_x, _ee)
np.testing.assert_allclose(np.asarray(jax.vmap(p_vis)(_x, _ee)), np.asarray(_ref), rtol=1e-3, atol=1e-5)
for _ax, _ay in ((0.7, 0.0), (0.0, 0.55), (0.6, 0.5), (1.1, 0.2)):
    _ps = [float(p_vis(handle_at(_sx * _ax, _sy * _ay, 0.35), X_EE)) for _sx in (1, -1) for _sy in (1, -1)]
    assert max(_ps) - min(_ps) < 1e-4 * max(_ps) + 1e-7, (_ax, _ay, _ps)
assert float(p_vis(handle_at(0.0, 0.8, 0.4), X_EE)) < 0.05, "out of view vertically"
_pc, _Rc = G.camera_pose(X_EE, CALIB)
for _d in (-0.3, -0.1, 0.0):
    assert float(p_vis(_pc + _Rc @ jnp.array([0.0, 0.0, _d]), X_EE)) < 0.25, f"behind the camera: {_d}"
### END HIDDEN TESTS

# %% [markdown]
# ## Tests: the gradient points back into view
#
# Moving the EE a small step along `∇_p p_visible` (the EE position) should bring the
# handle's ray closer to the field of view. The reason for the heavy tail: from far
# outside, this gradient must still be large enough to act on.


# %% nbgrader={"grade": false, "grade_id": "test_helpers", "locked": true, "schema_version": 3, "solution": false, "task": false}
def outside(x, x_ee):
    """How far (rad) the ray to ``x`` lies outside the window: the larger excess of the two angles."""
    ax, ay, _ = angles(x, x_ee)
    return max(abs(float(ax)) - HALF[0], abs(float(ay)) - HALF[1])


_grad_position = jax.jit(jax.grad(lambda p, x, x_ee: p_visible(x, jnp.concatenate([p, x_ee[3:]]), CALIB)))


def grad_position(x, x_ee=X_EE):
    """d p_visible / d (EE position) (3,) for the handle at ``x`` (compiled once)."""
    return _grad_position(x_ee[:3], x, x_ee)


def step_along(x, x_ee=X_EE, length=0.01):
    """The EE pose moved ``length`` m along the gradient of p_visible w.r.t. its position."""
    g = grad_position(x, x_ee)
    return x_ee.at[:3].add(length * g / jnp.maximum(jnp.linalg.norm(g), 1e-30))


# %% nbgrader={"grade": true, "grade_id": "test_gradient", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
x_out = handle_at(0.8, 0.0, 0.4)
g = grad_position(x_out)
assert float(jnp.linalg.norm(g)) > 1e-2, f"out of view the gradient should not vanish: {g}"
moved = step_along(x_out)
assert outside(x_out, moved) < outside(x_out, X_EE), "a step along the gradient should bring the handle into view"

# %% nbgrader={"grade": true, "grade_id": "test_gradient_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: from every side, near and far (up to 1.5 rad off the axis), and from another EE pose
### BEGIN HIDDEN TESTS
_other = jnp.array([0.3, 0.1, 0.5, 0.2, -0.3, 0.4])
for _ax, _ay, _ee in ((0.7, 0.0, X_EE), (-0.7, 0.0, X_EE), (0.0, 0.65, X_EE), (0.0, -0.65, X_EE),
                      (1.3, 0.0, X_EE), (-1.5, 0.0, X_EE), (0.0, 1.3, X_EE), (0.9, -0.9, X_EE),
                      (1.2, 0.3, _other), (0.0, -1.4, _other)):
    _xh = handle_at(_ax, _ay, 0.4, _ee)
    _g = grad_position(_xh, _ee)
    assert float(jnp.linalg.norm(_g)) > 1e-3, ("the gradient vanishes", _ax, _ay, _g)
    _moved = step_along(_xh, _ee, 0.005)
    assert outside(_xh, _moved) < outside(_xh, _ee) - 1e-3, ("not back into view", _ax, _ay)
    assert float(p_vis(_xh, _moved)) > float(p_vis(_xh, _ee))
### END HIDDEN TESTS

# %% [markdown]
# ## The subgoal in a network
#
# A network small enough to compile in seconds, with the drawer network's visibility
# chain: the EE pose `x_ee` follows the twist `a_ee`; `p_visible` reads the handle
# belief of the tick before and the EE pose; `w_cam` is the active interconnection
# with the regime input `p_visible` (in this decision-only network, `w_cam = p_visible`;
# the drawer network uses the detector's answer in estimation ticks); the handle belief
# `N(x_drawer, Σ_drawer)` takes the predicted bearing (the two centre angles, noise
# `SIGMA_ANGLE`) with the weight `w_cam`, in information form
# `Σ⁺ = (Σ⁻¹ + w_cam Hᵀ H / σ²)⁻¹`; the goal is `tr Σ_drawer`: *know where the handle is*
# (in the drawer network the same gain in information makes the grasp likelier).
#
# It has two paths: **visibility** through `p_visible → w_cam`, and **view change**
# `x_ee → Σ_drawer` (another viewpoint changes `H`), which a bearing of weight
# `w_cam` scales. Out of view `w_cam` is small, so only the visibility path can pull.

# %% nbgrader={"grade": false, "grade_id": "network", "locked": true, "schema_version": 3, "solution": false, "task": false}
DT, SIGMA_ANGLE = 0.1, 0.02


def angle_jacobian(x, x_ee, calib):
    """H (2, 3): d (ax, ay) / d x_drawer, written out (cheap to differentiate again)."""
    pc, Rc = G.camera_pose(x_ee, calib)
    v = Rc.T @ (x - pc)
    z = jnp.maximum(v[2], 1e-3)
    jx = jnp.array([z, 0.0, -v[0]]) / (v[0] ** 2 + z ** 2)
    jy = jnp.array([0.0, z, -v[1]]) / (v[1] ** 2 + z ** 2)
    return jnp.stack([jx, jy]) @ Rc.T


def handle_view(x, S, x_ee, w_cam, calib):
    """The predicted bearing update of the handle belief (no innovation in a decision: the mean stays)."""
    H = angle_jacobian(x, x_ee, calib)
    return x, L.inv3(L.inv3(S) + w_cam * H.T @ H / SIGMA_ANGLE ** 2)


def look_network(p_visible_fn):
    """The visibility chain of the drawer network with ``p_visible_fn`` as p_visible, compiled (horizon 1)."""
    net = Network()
    net.action("a_ee", (6,), doc="EE twist")
    net.sensed("calib", (24,), doc="the robot's calibration")
    net.component("x_ee", lambda x, a: x + DT * a, inputs=(prev("x_ee"), "a_ee"), shape=(6,))
    net.connection("p_visible", lambda x, e, c: p_visible_fn(x, e, c, DEFAULT),
                   inputs=(prev("x_drawer"), "x_ee", "calib"), shape=())
    net.connection("w_cam", lambda p: p, inputs=("p_visible",), shape=(), regime=("p_visible",))
    net.component(("x_drawer", "Sigma_drawer"), handle_view,
                  inputs=(prev("x_drawer"), prev("Sigma_drawer"), "x_ee", "w_cam", "calib"), shape=((3,), (3, 3)))
    net.goal("g", lambda S: jnp.trace(S), inputs=("Sigma_drawer",))
    return net.build(horizon=1)


def visibility_path(net):
    return [k for k, p in enumerate(net.paths) if "p_visible" in p.quantities]


def path_norms(net, x, sigma, x_ee=X_EE, passive=()):
    """Every path's gradient norm at the state (EE at ``x_ee``, handle belief N(x, sigma^2 I)), at rest."""
    s = {"x_ee": x_ee, "x_drawer": x, "Sigma_drawer": sigma ** 2 * jnp.eye(3)}
    d = net.decide(s, {"a_ee": jnp.zeros(6)}, {"calib": CALIB}, passive=passive)
    return np.asarray(d.selection.norms).max(axis=1)


def look(net, x, sigma=0.05, x_ee=X_EE, passive=(), ticks=20, gain=2000.0, max_step=0.5):
    """Closed loop (eqs. 3-4) with the belief held: ticks until the handle's centre is in view (None: not within
    ``ticks``; the belief is not updated, as if no bearing came until then)."""
    a, S = jnp.zeros(6), sigma ** 2 * jnp.eye(3)
    toggles = net.toggles(passive)
    for t in range(ticks + 1):
        if outside(x, x_ee) < 0 and float(angles(x, x_ee)[2]) > DEFAULT.front_min:
            return t
        d = net.decide({"x_ee": x_ee, "x_drawer": x, "Sigma_drawer": S}, {"a_ee": jnp.zeros(6)}, {"calib": CALIB},
                       enabled=toggles.enabled, flags=toggles.flags)
        a, x_ee = _move(a, x_ee, d.selection.direction["a_ee"], gain, max_step)
    return None


@jax.jit
def _move(a, x_ee, direction, gain, max_step):
    """Eq. (3) with a capped step, actions clipped to the caps, then the EE moves for one tick."""
    a = jnp.clip(descend(a, direction, gain, max_step), -1.0, 1.0)
    return a, x_ee + DT * a


# %% [markdown]
# Build it with your `p_visible` and print its paths.

# %%
net = look_network(p_visible)
for k, label in enumerate(net.path_labels()):
    print(k, label)

# %% nbgrader={"grade": true, "grade_id": "test_network", "locked": true, "points": 1, "schema_version": 3, "solution": false, "task": false}
net = look_network(p_visible)
vis = visibility_path(net)
assert len(vis) == 1, net.path_labels()
n_out = path_norms(net, handle_at(0.8, 0.0, 0.4), 0.05)
assert int(np.argmax(n_out)) == vis[0] and n_out[vis[0]] > 1e-4, f"out of view, uncertain: norms {n_out}"

# %% nbgrader={"grade": true, "grade_id": "test_network_hidden", "locked": true, "points": 2, "schema_version": 3, "solution": false, "task": false}
# hidden: steepest out of view (every side), zero in view, weak for a certain belief, gone when passive; closed loop
### BEGIN HIDDEN TESTS
_vis = visibility_path(net)[0]
for _ax, _ay in ((0.7, 0.0), (-0.9, 0.0), (0.0, 0.6), (0.0, -0.8), (0.65, 0.55)):
    _n = path_norms(net, handle_at(_ax, _ay, 0.4), 0.05)
    assert int(np.argmax(_n)) == _vis and _n[_vis] > 1e-4, (_ax, _ay, _n)
    assert path_norms(net, handle_at(_ax, _ay, 0.4), 0.003)[_vis] < 0.05 * _n[_vis], "a certain belief gains little"
    _np = path_norms(net, handle_at(_ax, _ay, 0.4), 0.05, passive=("w_cam",))
    assert _np[_vis] == 0.0 and not net.enabled(("w_cam",))[_vis], ("passive w_cam", _np)
for _ax, _ay in ((0.0, 0.0), (0.3, -0.2)):
    _n = path_norms(net, handle_at(_ax, _ay, 0.4), 0.05)
    assert _n[_vis] < 1e-3 * _n.max(), ("in view the visibility path is zero", _n)
for _ax, _ay in ((1.0, 0.0), (-1.3, 0.0), (0.0, 1.0), (0.8, -0.8)):
    assert look(net, handle_at(_ax, _ay, 0.4)) is not None, ("the camera did not turn to the handle", _ax, _ay)
assert look(net, handle_at(1.0, 0.0, 0.4), passive=("w_cam",)) is None, "with w_cam passive it should not"
### END HIDDEN TESTS

# %% [markdown]
# ## What breaks when `w_cam` is passive
#
# Making `w_cam` passive freezes its regime input: `p_visible` keeps its value, but no
# gradient runs through it (the reduced ablation of the paper's fig. 6 does this in the
# drawer network). The table shows the two path norms at a few states, with `w_cam`
# active and passive, and whether the closed loop above finds the handle.

# %%
states = {"in view": (0.0, 0.0), "just outside": (0.7, 0.0), "far outside": (1.3, 0.0), "above": (0.0, 0.8)}
print(f"{'state':14s} {'p_visible':>9s} {'visibility':>11s} {'view change':>12s} {'passive: view change':>21s}"
      f" {'look':>6s} {'passive look':>13s}")
for name, (ax, ay) in states.items():
    x = handle_at(ax, ay, 0.4)
    act, pas = path_norms(net, x, 0.05), path_norms(net, x, 0.05, passive=("w_cam",))
    t_act, t_pas = look(net, x), look(net, x, passive=("w_cam",))
    print(f"{name:14s} {float(p_vis(x, X_EE)):9.3f} {act[0]:11.2e} {act[1]:12.2e} {pas[1]:21.2e}"
          f" {str(t_act):>6s} {str(t_pas):>13s}")

# %% [markdown]
# With the reference solution this prints (ticks until in view; `None`: not within 20):
#
# | state | `p_visible` | visibility | view change | passive: view change | look | passive look |
# |---|---|---|---|---|---|---|
# | in view | 0.970 | 0 | 6.3e-05 | 6.3e-05 | 0 | 0 |
# | just outside | 0.206 | 1.1e-03 | 2.2e-04 | 2.2e-04 | 2 | None |
# | far outside | 0.011 | 6.0e-04 | 7.5e-04 | 7.5e-04 | 6 | None |
# | above | 0.044 | 1.4e-03 | 5.6e-04 | 5.6e-04 | 2 | None |
#
# In view, the visibility path is exactly zero (the window is flat inside) and the view
# change does the work. Out of view, the visibility path is the steepest, or close to
# it; with `w_cam` passive it is gone, and the view change that remains is scaled by
# the small `w_cam`: it moves the camera to a viewpoint that *would* be informative if
# the handle were seen, and never turns it towards the handle. In the drawer, that is a
# robot that stops looking for a handle it lost.
#
# **Think about it** (not graded): with a hard window (`|a| < half`), what are both path
# norms out of view? With the logistic window, from how far out does the camera still
# turn back?
