"""The drawer network's components (eq. 1) and active interconnections (eq. 2), as pure functions.

Every function takes the values of its inputs, ``estimating`` and the
:class:`~.params.DrawerParams`. ``estimating`` is a Python bool the core passes to phased
functions: ``True`` in the estimation tick (the world's measurements), ``False`` in
decisions (predicted measurements: no innovation; covariances shrink as the measurement
models at the candidate pose say). Updates that only negative evidence or robustness
trigger exist in the estimation tick alone and cost the decision's Jacobians nothing.

The handle estimator (``x_drawer``, ``Sigma_drawer``) per tick:

1. *predict*: it moves with the commanded EE velocity by the grasp of the tick before;
   drift noise while free, slip noise while held, and a large noise once when the grasp
   is lost;
2. *negative evidence* (one likelihood, :func:`~.estimators.condition`): the hand closed
   on nothing (the bar is not in the swept finger volume), an open hand blocked by
   contact (the bar is not beyond the grasp point), no detection where the belief says
   the bar is in view;
3. *the hand*: a closed grasp measures the handle at the grasp point;
4. *the camera*: the bearing of the mask's centroid, modelled as the centroid of the
   visible part of the bar (:func:`~.geometry.segment_view`), so a bar cut by the image
   border still counts, also while held; in ``segment`` perception also the bearing of
   the bar's visible end. Both robust (:func:`~.estimators.robust_update`).

The joint estimator (``x_kin = (phi, theta, q, p)``, ``Sigma_kin``) predicts ``q`` from
the commanded pull while grasped and takes, each tick, exactly what the handle estimator
learned in that tick (:func:`~.estimators.information_increment`), so no piece of
information is counted twice and no gate is needed after a release.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from ...core import Gaussian
from ...core import linalg as L
from . import estimators as E
from . import geometry as G
from .params import DrawerParams

Array = jax.Array


def _caps(par: DrawerParams) -> Array:
    return jnp.array([par.v_max] * 3 + [par.w_max] * 3)


def _window(a: Array, half: float, soft: float) -> Array:
    """Soft window, 1 inside ``|a| < half``, outside a Cauchy tail ``1 / (1 + (excess/soft)^2)``:
    its gradient still points back in from far outside (a sigmoid's tail would vanish)."""
    ex = jax.nn.softplus((jnp.sqrt(a * a + 1e-8) - half) / soft * 4.0) * soft / 4.0
    return 1.0 / (1.0 + (ex / soft) ** 2)


# ----------------------------------------------------------------- proprioception
def x_ee(x_prev: Array, a_ee: Array, z_ee: Array, estimating: bool, par: DrawerParams) -> Array:
    """EE pose (6: TCP position, rotation vector w.r.t. the start): prediction from the twist, then proprioception."""
    pred = x_prev + par.dt * a_ee * _caps(par)
    return z_ee if estimating else pred


def x_hand(x_prev: Array, a_hand: Array, z_hand: Array, estimating: bool, par: DrawerParams) -> Array:
    """Hand opening (1: 0 closed .. 1 open): prediction from the rate command, then the measured command."""
    pred = x_prev + par.dt * par.hand_rate * a_hand
    return z_hand if estimating else pred


# ----------------------------------------------------------------- interconnections
def p_visible(x_drawer_prev: Array, x_ee_: Array, calib: Array, par: DrawerParams) -> Array:
    """Likelihood that the handle is in view: the angles of its centre against the field of view.

    The product of two soft windows (horizontal, vertical) on the angle of the believed
    handle centre from the optical axis, and a factor for "in front of the camera".
    """
    ax, ay, z = G.centre_angles(x_drawer_prev, x_ee_, calib)
    tx, ty, _ = G.image_bounds(calib)
    front = _window(jax.nn.relu(par.front_min - z), 0.0, 0.03)
    return front * _window(ax, par.vis_margin * jnp.arctan(tx), par.vis_soft) * \
        _window(ay, par.vis_margin * jnp.arctan(ty), par.vis_soft)


def w_cam(p_vis: Array, w_det: Array, estimating: bool) -> Array:
    """Camera -> handle weight: the detection in estimation ticks, ``p_visible`` in decisions (regime input)."""
    return w_det if estimating else p_vis


def grasp_quality(x_ee_: Array, x_hand_: Array, handle: Gaussian, x_kin_: Array, calib: Array, enclose: Array,
                  par: DrawerParams) -> Array:
    """Expected quality of a grasp from the EE pose under the handle belief ``N(x, Sigma)``.

    Position: a tolerance kernel with covariance ``T`` (tight across the bar, looser along
    it) integrated against the belief, ``sqrt(det T / det(T + Sigma)) / (1 + d' (T+Sigma)^-1 d)``
    (it grows when the belief tightens: the uncertainty-reduction paths run through it);
    orientation: the approach direction against ``-axis`` and the finger axis against the
    bar; hand: ``(h + (1-h) n e)(1 - h/2)``, an open hand far from the bar and a closed one
    around it (``n``: fingers around the bar; ``e``: the fingers can still enclose it, 0
    for a hand closed on nothing, so that only opening helps then).
    """
    p, R = G.ee_pose(x_ee_, calib)
    a = G.axis_of(x_kin_[0], x_kin_[1])
    bar, up = G.grasp_frame(a)
    d = handle.mean - par.grasp_offset * a - p
    T = par.tol_along ** 2 * jnp.outer(a, a) + par.tol_bar ** 2 * jnp.outer(bar, bar) + \
        par.tol_vert ** 2 * jnp.outer(up, up)
    S = T + handle.cov
    m2 = d @ L.solve(S, d)
    k_pos = jnp.sqrt(L.det3(T) / L.det3(S)) / (1.0 + m2)
    e_rot = (1.0 - R[:, 2] @ (-a)) * 2.0 + (R[:, 1] @ bar) ** 2
    k_rot = 1.0 / (1.0 + e_rot / par.tol_rot ** 2)
    n = 1.0 / (1.0 + (d @ d) / par.near ** 2)
    h = jnp.clip(x_hand_, 0.0, 1.0)
    return k_pos * k_rot * (h + (1.0 - h) * n * enclose) * (1.0 - 0.5 * h)


def enclose_of(z_open: Array, z_grip: Array, par: DrawerParams) -> Array:
    """Can the fingers still close around the bar? (not yet closer together than the bar is thick, or holding it)."""
    return jnp.maximum(z_grip, jax.nn.sigmoid((z_open - par.miss_open) / par.open_soft))


def p_grasped(x_ee_: Array, x_hand_: Array, x_drawer_: Array, Sigma_drawer: Array, x_kin_prev: Array,
              z_grip: Array, z_open: Array, calib: Array, estimating: bool, par: DrawerParams) -> Array:
    """Likelihood of holding the handle.

    Estimation ticks: the hand's grasp evidence. Decisions: the expected grasp quality
    (:func:`grasp_quality`), or the evidence if the hand stays closed,
    ``1 - (1 - k)(1 - z_grip (1 - x_hand))``.
    """
    if estimating:
        return z_grip
    k = grasp_quality(x_ee_, x_hand_, Gaussian(x_drawer_, Sigma_drawer), x_kin_prev, calib,
                      enclose_of(z_open, z_grip, par), par)
    keep = z_grip * jnp.clip(1.0 - x_hand_, 0.0, 1.0)
    return 1.0 - (1.0 - k) * (1.0 - keep)


def w_grasp(p: Array) -> Array:
    """EE -> handle / kinematics weight: ``p_grasped`` (regime input)."""
    return p


# ----------------------------------------------------------------- the handle
def release_of(w_grasp_prev: Array, z_grip: Array, estimating: bool) -> Array:
    """How much grasp was lost since the tick before (estimation ticks only)."""
    return jax.nn.relu(w_grasp_prev - z_grip) if estimating else jnp.zeros(())


def handle_predict(x: Array, P: Array, a_ee: Array, axis: Array, w_grasp_prev: Array, release: Array,
                   par: DrawerParams) -> Gaussian:
    """Prediction of the handle: while held (by the grasp of the tick before) it moves with the
    commanded EE velocity along the drawer's axis (the drawer runs on a rail); drift while free,
    slip while held, a large noise once when lost."""
    x = x + w_grasp_prev * par.dt * par.v_max * (axis @ a_ee[:3]) * axis
    q2 = (1.0 - w_grasp_prev) * par.q_handle ** 2 + w_grasp_prev * par.q_slip ** 2 + release * par.q_release ** 2
    return Gaussian(x, P + q2 * jnp.eye(3))


def _negative_evidence(g: Gaussian, x_ee_: Array, axis: Array, w_det: Array, z_grip: Array, z_open: Array,
                       z_block: Array, calib: Array, par: DrawerParams) -> Gaussian:
    """One likelihood for what the hand, the wrist and the camera did *not* sense.

    * closed on nothing (``e_miss``: the fingers are closer together than the bar is wide
      and hold nothing): a bar at ``x`` would lie in the volume the closing fingers swept (between the finger pads across the bar, up to the fingertips along
      the approach, within the bar's length along it): ``L *= 1 - e_miss in_sweep(x)``;
    * blocked (``e_blk``: the wrist feels contact, the hand is open and holds nothing):
      the bar is not further ahead than the grasp point: ``L *= 1 - e_blk ahead(x)``;
    * not detected (``e_nd = 1 - w_det``): ``L *= 1 - e_nd (1 - det_miss) seen(x)``, with
      ``seen`` the visible share of the bar in the image for a handle at ``x``.
    """
    p, R = G.ee_pose(x_ee_, calib)
    n = R[:, 2]
    c_grasp = p - par.grasp_offset * n
    s = par.contact_soft
    closed = jax.nn.sigmoid((par.miss_open - z_open) / par.open_soft)
    e_miss = (1.0 - z_grip) * closed
    e_blk = z_block * (1.0 - z_grip) * (1.0 - closed)
    e_nd = 1.0 - w_det
    tip = par.miss_reach - par.grasp_offset

    def lik(x):
        d = R.T @ (x - c_grasp)          # hand frame: x along the bar, y between the fingers, z the approach
        sweep = jax.nn.sigmoid((par.bar_half + 0.012 - jnp.abs(d[0])) / s) * \
            jax.nn.sigmoid((0.5 * par.max_opening - jnp.abs(d[1])) / s) * jax.nn.sigmoid((tip - d[2]) / s)
        ahead = jax.nn.sigmoid(d[2] / s)
        _, share, _, _ = G.segment_view(x, axis, x_ee_, calib, par.bar_half, par.bar_radius)
        z = G.to_cam(x, x_ee_, calib)[2]
        seen = share * jax.nn.sigmoid((z - par.front_min) / 0.01)
        return (1.0 - e_miss * sweep) * (1.0 - e_blk * ahead) * (1.0 - e_nd * (1.0 - par.det_miss) * seen)

    # most ticks carry no negative evidence: skip the quadrature then
    some = jnp.maximum(jnp.maximum(e_miss, e_blk), e_nd) > 1e-3
    return jax.lax.cond(some, lambda g: E.condition(g, lik, par.outlier_prior, par.outlier_std), lambda g: g, g)


def _grasp_measurement(g: Gaussian, x_ee_: Array, z_grip: Array, calib: Array, par: DrawerParams) -> Gaussian:
    """A closed grasp measures the handle at the grasp point (looser along the approach: the bar may slide)."""
    p, R = G.ee_pose(x_ee_, calib)
    n = R[:, 2]
    Rm = par.r_grasp ** 2 * jnp.eye(3) + (par.r_grasp_along ** 2 - par.r_grasp ** 2) * jnp.outer(n, n)
    return E.iekf_update(g, p - par.grasp_offset * n, lambda y: y, Rm, z_grip, 1.0, iters=1)


def _camera_noise(a: Array, b: Array, share: Array, f: Array, depth: Array, par: DrawerParams) -> Array:
    """Bearing noise (2, 2) of the centroid.

    Pixel noise, inflated for errors correlated over ``corr_ticks``; and the model's own
    error, measured against rendered views: a share of the bar's apparent radius (capsule
    ends, the mask's width; a few tenths of a pixel for a bar in view at 30 cm, several
    pixels at 10 cm) and, along the bar, a share of its image length out of view (tens of
    pixels when only its tip shows). Model errors are systematic (the same view gives the
    same error), so they count as if repeated measurements were independent only once per
    ``model_ticks``: their variance is inflated by that factor.
    """
    pix = (par.pix_std / f) ** 2 * par.corr_ticks
    thick = (par.cap_model * par.bar_radius / jnp.maximum(depth, 0.02)) ** 2 * par.model_ticks
    along = par.seg_model * (1.0 - share) * (b - a) * jnp.sqrt(par.model_ticks)
    return (pix + thick) * jnp.eye(2) + jnp.outer(along, along)


def handle(x_prev: Array, P_prev: Array, x_kin_prev: Array, a_ee: Array, x_ee_: Array, w_cam_: Array,
           w_grasp_prev: Array, z_cam: Array, w_det: Array, z_end: Array, end_side: Array, z_grip: Array,
           z_open: Array, z_block: Array, calib: Array, estimating: bool, par: DrawerParams) -> tuple[Array, Array]:
    """The handle estimator: ``(x_drawer (3,), Sigma_drawer (3, 3))`` of this tick (see the module docstring)."""
    axis = G.axis_of(x_kin_prev[0], x_kin_prev[1])
    g = handle_predict(x_prev, P_prev, a_ee, axis, w_grasp_prev, release_of(w_grasp_prev, z_grip, estimating), par)
    if estimating:
        g = _negative_evidence(g, x_ee_, axis, w_det, z_grip, z_open, z_block, calib, par)
        g = _grasp_measurement(g, x_ee_, z_grip, calib, par)
    _, _, f = G.image_bounds(calib)

    if estimating:
        def centroid(y):
            return G.segment_view(y, axis, x_ee_, calib, par.bar_half, par.bar_radius)[0]

        _, share, a, b = G.segment_view(g.mean, axis, x_ee_, calib, par.bar_half, par.bar_radius)
        Rc = _camera_noise(a, b, share, f, G.to_cam(g.mean, x_ee_, calib)[2], par)
    else:
        # a decision predicts the information of the next view: the centre's bearing, with a bar
        # cut by the image border counted as noise along its visible segment (cheap to differentiate)
        def centroid(y):
            return G.project(G.to_cam(y, x_ee_, calib))

        _, share, a, b = jax.lax.stop_gradient(G.segment_view(g.mean, axis, x_ee_, calib, par.bar_half, par.bar_radius))
        depth = jax.lax.stop_gradient(G.to_cam(g.mean, x_ee_, calib)[2])
        Rc = _camera_noise(a, b, share, f, depth, par) / par.view_ticks
    g = E.robust_update(g, z_cam, centroid, Rc, w_cam_, estimating, par.outlier_prior, par.outlier_std, par.iekf_iters)
    if estimating:
        # segment perception: the bearing of the visible end of a bar cut by a side of the image
        def end(y):
            _, _, ea, eb = G.segment_view(y, axis, x_ee_, calib, par.bar_half, par.bar_radius)
            e = jnp.where((ea[0] - eb[0]) * end_side > 0, ea, eb)
            d = eb - ea
            z = jnp.maximum(G.to_cam(y, x_ee_, calib)[2], 0.02)
            return e + end_side * par.bar_radius / z * d / jnp.sqrt(d @ d + 1e-12) * jnp.sign(d[0] + 1e-12)

        depth = G.to_cam(g.mean, x_ee_, calib)[2]
        Re = _camera_noise(jnp.zeros(2), jnp.zeros(2), 1.0, f, depth, par)
        g = E.robust_update(g, z_end, end, Re, jnp.abs(end_side), estimating, par.outlier_prior, par.outlier_std,
                            par.iekf_iters)
    floor = E.floor_eig if estimating else E.floor_diag
    return g.mean, floor(g.cov, par.sig_min)


# ----------------------------------------------------------------- the kinematic joint
def handle_of(k: Array) -> Array:
    """Handle position of the joint state ``k = (phi, theta, q, p)``: ``p + q axis(phi, theta)``."""
    return k[3:6] + k[2] * G.axis_of(k[0], k[1])


def kin(k_prev: Array, P_prev: Array, a_ee: Array, x_drawer_prev: Array, Sigma_drawer_prev: Array,
        x_drawer_: Array, Sigma_drawer: Array, w_grasp_prev: Array, z_grip: Array, estimating: bool,
        par: DrawerParams) -> tuple[Array, Array]:
    """The joint estimator: ``(x_kin (6,), Sigma_kin (6, 6))`` of this tick.

    Prediction: while grasped (the tick before) ``q`` follows the commanded EE velocity along
    the axis; process noise on the axis and ``q`` while grasped, on ``p`` while free, on
    ``q`` once when the grasp is lost (estimation ticks only: in decisions a noise that grew
    with ``p_grasped`` would be a spurious "do not grasp" gradient). Update: the handle
    estimator's information of this tick, robustly (a handle found where the joint model does
    not expect it widens ``p``: the cabinet moved); the joint limit ``q >= 0`` by projection.
    """
    a = G.axis_of(k_prev[0], k_prev[1])
    k = k_prev.at[2].add(w_grasp_prev * par.dt * par.v_max * (a @ a_ee[:3]))
    release = release_of(w_grasp_prev, z_grip, estimating)
    pred = handle_predict(x_drawer_prev, Sigma_drawer_prev, a_ee, a, w_grasp_prev, release, par)
    post = Gaussian(x_drawer_, Sigma_drawer)
    if not estimating:
        # a decision: the handle's predicted update only gains information, its mean stays.
        # What it gains is read from its posterior; its prediction is held fixed, else the
        # gain would split into two large opposite paths (through the prediction's and the
        # posterior's covariance) of which eq. 4 would pick one.
        pred = jax.lax.stop_gradient(pred)
        gain, _ = E.information_increment(pred, post, split=False)
        return tuple(E.fuse_increment(Gaussian(k, P_prev), handle_of, gain, gain @ x_drawer_, x_drawer_, hold_mean=True))
    wp = w_grasp_prev
    noise = jnp.array([wp * par.q_axis ** 2, wp * par.q_axis ** 2,
                       wp * par.q_q ** 2 + release * par.q_release ** 2 + 1e-9,
                       (1 - wp) * par.q_p ** 2, (1 - wp) * par.q_p ** 2, (1 - wp) * par.q_p ** 2])
    P = P_prev + jnp.diag(noise)
    gain, di = E.information_increment(pred, post)
    # the cabinet may have moved unnoticed (a light disturbance): p is the part that may be wrong
    wide = jnp.zeros((6, 6)).at[3:, 3:].set(par.outlier_std ** 2 * jnp.eye(3))
    k, P = E.robust_fuse_increment(Gaussian(k, P), handle_of, gain, di, x_drawer_, Sigma_drawer, wide,
                                   par.outlier_prior)
    k = k - P[:, 2] * jnp.minimum(k[2], 0.0) / P[2, 2]
    return k, E.floor_eig(P, par.sig_min)


# ----------------------------------------------------------------- goal and nominal action
def goal(x_kin_: Array, target: Array) -> Array:
    """The paper's goal ``g(q) = (q - q*)^2`` of the estimated opening (``q* = 0.20 m``).

    Of the mean, as in the paper's fig. 4, where no gradient path runs through the joint's
    covariance: information is worth gathering only where it makes the grasp likelier
    (``Sigma_drawer -> p_grasped``). At the target every gradient vanishes and the robot holds.
    """
    return (x_kin_[2] - target) ** 2


def nominal_pull(known: dict, par: DrawerParams) -> Array:
    """Nominal ``a_ee`` of the unrolled tick: move the handle along the estimated axis towards the
    target at ``v_pull`` (a linearisation point, never executed; it fades near the target so that
    the nominal step never overshoots it)."""
    k = known["x_kin"]
    s = jnp.tanh((known["target"] - k[2]) / par.pull_soft)
    return jnp.concatenate([s * par.v_pull / par.v_max * G.axis_of(k[0], k[1]), jnp.zeros(3)])
