"""The drawer-opening AICON network of paper fig. 3, declared on the core

Quantities (per tick ``t``; ``prev`` = tick ``t-1``)::

    actions     a_ee (6: twist in units of the caps, 0.06 m/s and 0.15 rad/s, world axes)
                a_hand (opening rate in units of 2/s).  Scaling the actions by their limits
                makes eq. 4 compare the goal decrease each candidate can actually achieve.
    sensed      z_ee (6: TCP position + rotation vector w.r.t. the start orientation)
                z_hand (hand opening command 0..1)   z_grip (grasp evidence 0..1, from the
                hand: closed command but fingers stopped at the bar's width)
                z_block (contact evidence: wrist force far from the hand's weight at rest)
                z_cam (2: bearing as normalised image coords x/z, y/z)   w_det (detector
                weight: 1 detected, 0 none or truncated)   z_end, end_side (bearing of the
                bar's visible end, and its side, when the bar is cut by the image side)
                calib (21: start orientation, camera extrinsics)   real (1/0)
    components  x_ee      <- prev x_ee, a_ee, z_ee                     (EKF, proprioception)
                x_hand    <- prev x_hand, a_hand, z_hand
                x_drawer, Sigma_drawer <- prev both, a_ee, x_ee, w_cam, prev w_grasp,
                            z_cam, z_end, end_side, z_grip, z_block  (handle
                            position: camera bearing update weighted by w_cam; a blob cut by
                            the image side gives its centroid as a point on the bar's image
                            line and the bearing of the bar's visible end; moves
                            with the EE by prev w_grasp; EE "measurement" by the grasp
                            evidence; a missed grasp / a blocked open hand truncate the
                            belief beyond the fingertips / behind the grasp point)
                x_kin, Sigma_kin <- prev both, x_drawer, Sigma_drawer, w_grasp, prev w_grasp
                            regime (Sigma_drawer) of Sigma_kin only (x_kin takes no
                            gradient through it: no gain from believing)
                            (phi, theta, q, p): handle = p + q * axis(phi, theta); q, phi,
                            theta get process noise while grasped, p while not)
    connections p_visible <- x_ee, prev x_drawer          (handle angle vs field of view)
                w_cam     <- p_visible, prev w_grasp       regime (p_visible):
                            p_visible * (1 - p_grasped) as the camera weight
                p_grasped <- x_ee, x_hand, x_drawer, Sigma_drawer, prev x_kin, z_grip
                            regime (Sigma_drawer): expected grasp quality under
                            the handle belief
                w_grasp   <- p_grasped                     regime (p_grasped)
    goal        g = E[(q - q*)^2] = (mu_q - q*)^2 + Sigma_q   (q* = sensed 'target', 0.20 m)

How gradients arise (§V-B), all in one differentiable tick unrolled over K=2:

* **pull**: ``a_ee -> x_drawer -> x_kin -> g``: while grasped the handle moves with the
  commanded EE velocity (gain: the grasp of the tick before) and the kinematic EKF turns
  that into ``q``. (A position difference ``x_ee - prev x_ee`` would split this into two
  opposite paths, one of which would win eq. 4 alone.)
* **approach / grasp**: ``a_ee -> x_ee -> p_grasped -> w_grasp => x_drawer -> x_kin -> g``:
  the nominal action of the unrolled tick is "pull along the estimated axis"; it moves
  the handle only in proportion to the grasp established in the tick before, so
  raising ``p_grasped`` (moving to the grasp pose, closing the hand: ``a_hand -> x_hand
  -> p_grasped ...``) lowers g. The pull path of the current tick uses the previous
  tick's (measured) grasp, so an ungrasped EE gets no "pull" gradient.
* **uncertainty reduction**: ``p_grasped`` is the *expected* grasp quality under the handle
  belief, ``sqrt(det T / det(T + Sigma)) / (1 + d^T (T+Sigma)^-1 d)``, so it grows when
  ``Sigma_drawer`` shrinks; ``Sigma_drawer`` after the (predicted, zero-innovation)
  camera update depends on the camera pose through the bearing Jacobian:
  ``a_ee -> x_ee -> Sigma_drawer -> p_grasped -> w_grasp => ...`` moves the camera
  sideways (triangulation, behaviour a); and ``Sigma_drawer -> Sigma_kin -> g`` (the goal
  is the expected cost, so q's variance counts). The joint estimate's *mean* takes its
  gain with the covariances held fixed (:func:`_kin_update`): the expected posterior mean
  does not depend on how informative a measurement will be, so information acts on the
  goal only through covariances and the grasp quality, never by "believing harder".
* **visibility**: ``a_ee -> x_ee -> p_visible -> w_cam -> Sigma_drawer ...`` turns the
  camera back to the handle (behaviour b). Making ``w_cam`` passive deletes it; the
  ``reduced`` ablation (:data:`REDUCED`) also freezes Sigma_drawer where p_grasped and
  Sigma_kin read it, which deletes the uncertainty-reduction paths.

Estimation vs decision: the controller calls ``tick`` with ``real=1`` (the world's
measurements, full innovations); ``decide`` runs with ``real=0``: sensor innovations are
zero (predicted measurements), covariances still shrink as the measurement model at the
candidate pose says, and the grasp evidence is replaced by the predicted grasp quality.
While grasped the handle moves with the commanded EE velocity (a prediction), and the
x_drawer -> x_kin update keeps its innovation, with a gain that does not vary with the
covariances (so the paths ``Sigma_drawer -> x_kin`` and ``Sigma_kin => x_kin``, 40 of the
152, are zero by construction; the path set is structural). Deviation from the paper: the
authors' fig. 3 network differs in detail; the expected-grasp kernel and the nominal pull
in the unrolled tick are our choices.
"""
from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..core import Gaussian, Network, ekf_update, prev

TARGET_Q = 0.20            #: m, the goal's opening
V_MAX, W_MAX = 0.06, 0.15  #: m/s, rad/s: EE speed caps (the world's limits); a_ee is in units of these
HAND_RATE = 2.0            #: 1/s, hand opening rate for a_hand = 1
EE_CAPS = jnp.array([V_MAX] * 3 + [W_MAX] * 3)
DT = 0.04                  #: s, one control tick of the world (25 Hz)
V_PULL = 0.5               #: m/s, nominal pull in the unrolled tick (a linearisation point, never
                           #: executed): sets how much "being grasped" is worth against pulling now
GRASP_OFFSET = 0.012       #: m, the TCP goes this far past the bar centre (finger pads on the bar)
BAR_HALF = 0.07            #: m, half length of the handle bar (for "fully in view")
TOL_VERT = 0.010           #: m, grasp tolerance across the bar (fingers above/below it)
TOL_BAR = 0.030            #: m, grasp tolerance along the bar
TOL_ALONG = 0.012          #: m, grasp tolerance along the drawer axis
TOL_ROT = 0.15             #: rad, grasp tolerance of the approach direction
ENCLOSE_CMD = 0.10         #: hand command below which an empty hand can no longer enclose the bar
NEAR = 0.012               #: m, scale of "fingers around the bar" (closing helps only here)
MISS_REACH = 0.020         #: m, a hand closed on nothing: the bar centre lies at least this far past
                           #: the TCP (finger boxes reach 9 mm past it, bar radius 11 mm; scene.py)
PIX_STD = 2.0              #: px, assumed bearing noise (centroid + detector)
LINE_GATE = 0.06           #: m, a side-cut centroid is used while sqrt(trace Sigma_drawer) is below
                           #: this (and above END_GATE)
KIN_GATE = 0.03            #: m, x_drawer updates the kinematics while sqrt(trace Sigma_drawer) is below this
END_GATE = 0.02            #: m, the visible end is used while sqrt(trace Sigma_drawer) is below this
BAR_RADIUS = 0.011         #: m, radius of the handle bar (a capsule: its ends are half spheres)
Q_DRAWER = 0.0005          #: m per tick, handle process noise (not grasped)
Q_MISS = 0.01              #: m per tick, handle noise while the closed hand misses the believed handle
IEKF_ITERS = 2             #: iterations of the camera update (bearing-only: linearisation matters)
NIS_GATE = 4.0             #: ~86 % chi^2 (2 dof) bound on the camera innovation before inflating
Q_RELEASE = 0.10           #: m, handle/q uncertainty added when the grasp is lost
Q_Q = 0.002                #: m per tick, q process noise while grasped
Q_AXIS = 0.01              #: rad per tick, axis process noise while grasped
Q_P = 0.001                #: m per tick, closed-position process noise while not grasped
R_GRASP = 0.004            #: m, EE-as-handle measurement noise while grasped
R_KIN = 0.002              #: m, extra noise of x_drawer as a kinematic measurement
SIG_MIN = 1e-7             #: m^2, covariance floor (keeps Sigma positive definite)

STATE = ("x_ee", "x_hand", "x_drawer", "Sigma_drawer", "x_kin", "Sigma_kin", "w_grasp")


# ----------------------------------------------------------------- geometry (JAX)
def rot_exp(r: jax.Array) -> jax.Array:
    """Rodrigues formula, safe (and differentiable) at r = 0."""
    th2 = r @ r + 1e-12
    th = jnp.sqrt(th2)
    K = jnp.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    a = jnp.where(th2 < 1e-8, 1.0 - th2 / 6.0, jnp.sin(th) / th)
    b = jnp.where(th2 < 1e-8, 0.5 - th2 / 24.0, (1.0 - jnp.cos(th)) / th2)
    return jnp.eye(3) + a * K + b * K @ K


def ee_pose(x_ee: jax.Array, calib: jax.Array) -> tuple[jax.Array, jax.Array]:
    """TCP position and rotation from ``x_ee = (p, r)``: ``R = exp(r) R0``."""
    R0 = calib[:9].reshape(3, 3)
    return x_ee[:3], rot_exp(x_ee[3:]) @ R0


def camera_pose(x_ee, calib):
    p, R = ee_pose(x_ee, calib)
    c_pos, c_rot = calib[9:12], calib[12:21].reshape(3, 3)
    return p + R @ c_pos, R @ c_rot


def axis_of(phi, theta):
    """Unit axis from azimuth ``phi`` and elevation ``theta`` (world frame)."""
    return jnp.stack([jnp.cos(theta) * jnp.cos(phi), jnp.cos(theta) * jnp.sin(phi), jnp.sin(theta)])


def to_cam(x, x_ee, calib):
    pc, Rc = camera_pose(x_ee, calib)
    return Rc.T @ (x - pc)


def bearing(x, x_ee, calib):
    """Normalised image coordinates of world point ``x`` (depth clamped away from 0)."""
    v = to_cam(x, x_ee, calib)
    z = jnp.maximum(v[2], 0.05)
    return v[:2] / z


def _window(a, half, soft):
    """Soft window ~1 inside ``|a| < half``; outside it falls off like a Cauchy tail,
    ``1 / (1 + (excess/soft)^2)``, so its gradient points back in from far outside
    (a sigmoid's exponential tail vanishes there, and so would behaviour b)."""
    ex = jax.nn.softplus((jnp.sqrt(a * a + 1e-8) - half) / soft * 4.0) * soft / 4.0
    return 1.0 / (1.0 + (ex / soft) ** 2)


class NetParams(NamedTuple):
    """Camera field of view (rad) and focal length (px) the estimator assumes."""

    half_fov_x: float = 0.607
    half_fov_y: float = 0.480
    focal_px: float = 92.2


# ----------------------------------------------------------------- components
def f_x_ee(x, a, z, real):
    pred = x + DT * a * EE_CAPS
    return pred + real * (z - pred)


def f_x_hand(x, a, z, real):
    pred = x + DT * HAND_RATE * a
    return pred + real * (z - pred)


def f_p_visible(x_drawer_prev, x_ee, calib, par: NetParams):
    v = to_cam(x_drawer_prev, x_ee, calib)
    z = jnp.maximum(v[2], 1e-3)
    ax, ay = jnp.arctan2(v[0], z), jnp.arctan2(v[1], z)
    # the whole bar must be in view (a truncated blob's centroid is biased and unused)
    half_bar = jnp.arctan(BAR_HALF / z)
    front = _window(jax.nn.relu(0.06 - v[2]), 0.0, 0.03)
    # soft windows (0.08 rad): the gradient must still point back into view from far outside
    return front * _window(jnp.sqrt(ax * ax + 1e-8) + half_bar, 0.95 * par.half_fov_x, 0.08) * \
        _window(ay, 0.9 * par.half_fov_y, 0.08)


def grasp_quality(x_ee, x_hand, x_drawer, Sigma, x_kin, calib, enclose=1.0):
    """Expected grasp quality of the EE pose under the handle belief N(x_drawer, Sigma).

    Position: a tolerance kernel with covariance T (tight across the axis, looser along
    it) integrated against the belief gives ``sqrt(det T / det(T+Sigma))`` times a
    (heavy-tailed) function of the Mahalanobis distance in ``T + Sigma``; orientation: the
    approach direction vs. ``-axis`` and the finger axis vs. the bar. The hand factor
    ``(x_h + (1-x_h) n e)(1 - x_h/2)`` prefers an open hand far from the bar and a closed
    one around it (``n`` = fingers around the bar, heavy-tailed in the distance). ``e``
    ("the fingers can still enclose the bar") is 1 while the measured hand is wider than
    the bar or already holds something, 0 for a hand closed on nothing: then only
    *opening* the hand raises the grasp quality (re-grasp after a miss or a release).
    """
    p, R = ee_pose(x_ee, calib)
    a = axis_of(x_kin[0], x_kin[1])
    target = x_drawer - GRASP_OFFSET * a
    d = target - p
    bar = jnp.cross(a, jnp.array([0.0, 0.0, 1.0]))
    bar = bar / jnp.linalg.norm(bar)
    up = jnp.cross(bar, a)
    T = TOL_ALONG ** 2 * jnp.outer(a, a) + TOL_BAR ** 2 * jnp.outer(bar, bar) + TOL_VERT ** 2 * jnp.outer(up, up)
    S = T + Sigma
    m2 = d @ jnp.linalg.solve(S, d)
    shrink = jnp.sqrt(jnp.linalg.det(T) / jnp.linalg.det(S))
    k_pos = shrink / (1.0 + m2)
    approach, fingers = R[:, 2], R[:, 1]
    e_rot = (1.0 - approach @ (-a)) * 2.0 + (fingers @ bar) ** 2
    k_rot = 1.0 / (1.0 + e_rot / TOL_ROT ** 2)
    near = 1.0 / (1.0 + (d @ d) / NEAR ** 2)
    h = jnp.clip(x_hand, 0.0, 1.0)
    k_hand = (h + (1.0 - h) * near * enclose) * (1.0 - 0.5 * h)
    return k_pos * k_rot * k_hand


def enclose_of(z_hand, z_grip):
    """Measured: can the fingers still close around the bar? (hand wider than the bar, or holding)."""
    return jnp.maximum(z_grip, jax.nn.sigmoid((z_hand - ENCLOSE_CMD) / 0.03))


def f_p_grasped(x_ee, x_hand, x_drawer_prev, Sigma_prev, x_kin_prev, z_grip, z_hand, calib, real):
    """Real ticks: the grasp evidence of the hand. Decisions: predicted grasp quality,
    or the evidence if the hand stays closed (``1 - (1-k)(1 - z_grip (1-x_hand))``)."""
    k = grasp_quality(x_ee, x_hand, x_drawer_prev, Sigma_prev, x_kin_prev, calib, enclose_of(z_hand, z_grip))
    keep = z_grip * jnp.clip(1.0 - x_hand, 0.0, 1.0)
    pred = 1.0 - (1.0 - k) * (1.0 - keep)
    return real * z_grip + (1.0 - real) * pred


def f_w_cam(p_visible, w_grasp_prev, w_det, real):
    return (1.0 - w_grasp_prev) * (real * w_det + (1.0 - real) * p_visible)


W_LIN = 0.1                #: linear part of the grasp coupling weight


def f_w_grasp(p_grasped):
    """Grasp coupling weight ``w = p (c + (1-c) p)``, ``c = W_LIN``: a weak, uncertain grasp
    barely couples (the pull path ``a_ee -> x_kin`` scales with ``w``, the grasping paths
    with ``dw/dp >= c``), so the hand keeps closing until the grasp evidence is strong
    instead of pulling on a partial grasp; ``c > 0`` keeps the approach gradient alive far
    from the handle (where ``p ~ 0``)."""
    return p_grasped * (W_LIN + (1.0 - W_LIN) * p_grasped)


def _bearing_update(b: Gaussian, z, point, w, x_ee, calib, real, par, along=None) -> Gaussian:
    """One camera bearing of the handle point ``point(x)`` (x: the bar centre), weight ``w``.

    A real innovation inconsistent with the belief (NIS above the gate NIS_GATE) says
    the handle moved (a disturbance): the covariance is first inflated by the
    discrepancy, in all directions (the ray's depth included), so that triangulation is
    worth it again. Then the iterated update; zero innovation in decisions.
    ``along``: a 2-vector in the image; the bearing is then only known across it (a point
    somewhere on that image line: noise ``|along|`` along it).
    """
    def h(y):
        return bearing(point(y), x_ee, calib)

    x, P = b
    r2 = (PIX_STD / par.focal_px) ** 2 * jnp.eye(2)
    if along is not None:
        r2 = r2 + jnp.outer(along, along)

    def inflate(P):
        Hc = jax.jacfwd(h)(x)
        nu = real * (z - h(x))
        nis = nu @ jnp.linalg.solve(Hc @ P @ Hc.T + r2, nu)
        depth = jnp.maximum(to_cam(point(x), x_ee, calib)[2], 0.05)
        return (P + w * jax.nn.relu(1.0 - NIS_GATE / (nis + 1e-9)) * (nu @ nu) * depth ** 2 * jnp.eye(3),)

    (P,) = _in_estimation(real, inflate, P)
    return ekf_update_predicted(Gaussian(x, P), z, h, r2, w, real)


def bar_end(x, s, bar, cam_pos):
    """The point of the bar's silhouette that is extreme in the image at end ``s`` (+-1).

    The bar is a capsule: its end is a half sphere of radius BAR_RADIUS around
    ``x + s BAR_HALF bar``; the silhouette reaches a radius beyond that centre,
    perpendicular to the viewing ray, in the plane of the ray and the bar.
    """
    c = x + s * BAR_HALF * bar
    r = c - cam_pos
    r = r / jnp.linalg.norm(r)
    e = bar - (bar @ r) * r
    return c + s * BAR_RADIUS * e / jnp.sqrt(e @ e + 1e-12)


def _in_estimation(real, f, *operands):
    """``f(*operands)`` in estimation ticks (``real = 1``); the operands unchanged in decisions.

    For the updates whose weights all carry the factor ``real`` (the negative grasp and
    contact evidence, the grasp evidence, the NIS inflation, the side-cut measurements): in
    decisions they are the identity anyway, so the path gradients are the same; skipping
    them there saves their cost in ``decide``.
    """
    return jax.lax.cond(real > 0.5, lambda o: f(*o), lambda o: o, operands)


def _drawer_update(x, P, a_ee, x_ee, w_cam, w_grasp_prev, z_cam, z_end, end_side, z_grip, z_hand,
                   z_block, calib, real, par):
    # prediction: the handle moves with the commanded EE velocity while grasped (grasp
    # established in the previous tick); noise, more right after the grasp is lost
    x = x + w_grasp_prev * DT * a_ee[:3] * V_MAX
    release = real * jax.nn.relu(w_grasp_prev - z_grip)
    _, R = ee_pose(x_ee, calib)
    z_g = x_ee[:3] - GRASP_OFFSET * R[:, 2]
    # negative grasp evidence (real ticks): the hand is closed where we believe the bar is,
    # and holds nothing -> the handle is not where we think it is
    d = x - z_g
    near = 1.0 / (1.0 + (d @ d) / NEAR ** 2)
    miss = real * (1.0 - z_grip) * jax.nn.sigmoid((ENCLOSE_CMD - z_hand) / 0.03) * near
    P = P + ((1.0 - real * w_grasp_prev) * Q_DRAWER ** 2 + release * Q_RELEASE ** 2
             + miss * Q_MISS ** 2) * jnp.eye(3)

    def contact(x, P):
        # ... not between the closed fingers, and not behind them either (the hand swept
        # that space on its way in): the belief is truncated to the half-space beyond the
        # fingertips plus the bar's radius (moment-matched truncated Gaussian along the
        # approach direction n; inverse Mills ratio lam)
        x, P = truncate_ahead(x, P, x_ee[:3] + MISS_REACH * R[:, 2], R[:, 2], miss)
        # an ungrasped hand blocked by contact (the wrist force far from the hand's weight)
        # has run into the drawer: the bar is not further ahead than the grasp point (with
        # the hand open, near the believed bar only: closed fingertips that touch the bar
        # say it is just ahead, and contact far from the belief is something else)
        blocked = z_block * (1.0 - z_grip) * jax.nn.sigmoid((z_hand - ENCLOSE_CMD) / 0.03)
        return truncate_ahead(x, P, z_g, -R[:, 2], real * blocked * near)

    def grasp(x, P):  # the EE "measures" the handle by the grasp evidence
        return tuple(ekf_update(Gaussian(x, P), z_g, lambda y: y, R_GRASP ** 2 * jnp.eye(3), real * z_grip))

    x, P = _in_estimation(real, lambda x, P: grasp(*contact(x, P)), x, P)
    b = Gaussian(x, P)
    # camera bearing of the bar centre (the blob's centroid, whole bar in view)
    b = _bearing_update(b, z_cam, lambda y: y, w_cam, x_ee, calib, real, par)

    def side_cut(x, P):
        # When the bar is cut by a side of the image (close range), the blob gives two
        # measurements. (1) The bearing of its visible end (:func:`bar_end`) on the side
        # the detector saw (image x = camera x). The camera sits 6 cm to the side of the
        # fingers, so this end's bearing keeps changing with the viewpoint all the way in:
        # parallax that the centroid cannot give. The bar is taken horizontal and across the
        # approach direction (the hand approaches along the estimated axis, which is not
        # re-estimated before the grasp anyway). Association gate: the end is used only to refine a belief that
        # is already tight (sqrt trace below END_GATE); a loose one (e.g. right after a
        # release, the drawer maybe still moving) is first re-localised from the whole bar.
        bar = jnp.cross(R[:, 2], jnp.array([0.0, 0.0, 1.0]))
        bar = bar / jnp.sqrt(bar @ bar + 1e-12)
        pc, Rc = camera_pose(x_ee, calib)
        s = end_side * jnp.sign(Rc[:, 0] @ bar)
        cut = real * jnp.abs(end_side) * (1.0 - w_grasp_prev)  # a side-cut blob, hand not holding it
        tight = jax.nn.sigmoid((END_GATE ** 2 - jnp.trace(P)) / (0.1 * END_GATE ** 2))
        w_end = cut * tight
        b = _bearing_update(Gaussian(x, P), z_end, lambda y: bar_end(y, s, bar, pc), w_end,
                            x_ee, calib, real, par)
        # (2) The cut blob's centroid is the centre of the *visible part* of the bar: a point on
        # the bar's image line, biased along it (up to the half length), unbiased across it.
        # So it is a bearing known across the line only (noise BAR_HALF / depth along it),
        # usable however loose the belief: from a close, side-cut view it still tells the
        # bar's height and, with the viewpoint changing, its depth.
        depth = jnp.maximum(to_cam(b.mean, x_ee, calib)[2], 0.05)
        u = bearing(b.mean + 0.01 * bar, x_ee, calib) - bearing(b.mean - 0.01 * bar, x_ee, calib)
        u = u / jnp.sqrt(u @ u + 1e-12) * BAR_HALF / depth
        # gate: not for the loose belief right after a release (Q_RELEASE), when the drawer
        # may still be moving along the ray and a static target would lock onto a wrong depth
        loose = jnp.trace(P) / LINE_GATE ** 2
        # and not once the belief is tight: then the end measures the bar better, and the
        # line's model (a straight image line, noise BAR_HALF / depth) is the cruder one
        w_line = cut * jax.nn.sigmoid((1.0 - loose) / 0.1) * (1.0 - tight)
        return tuple(_bearing_update(b, z_cam, lambda y: y, w_line, x_ee, calib, real, par, along=u))

    x, P = _in_estimation(real, side_cut, *b)
    return x, P + SIG_MIN * jnp.eye(3)


def _kin_update(k, P, a_ee, x_drawer, Sigma_drawer, w_grasp_prev, z_grip, real):
    # prediction: while grasped (previous tick) the opening follows the commanded EE
    # velocity along the axis; the axis may be refined while grasped, p while not; q gets
    # uncertain when the grasp is lost (the drawer may move on its own then)
    a = axis_of(k[0], k[1])
    k = k.at[2].add(w_grasp_prev * DT * V_MAX * (a @ a_ee[:3]))
    # process noise switched by the grasp only in estimation ticks: in decisions a noise
    # term that grows with p_grasped would be a spurious "do not grasp" gradient
    release = real * jax.nn.relu(w_grasp_prev - z_grip)
    wp = real * w_grasp_prev
    q_noise = jnp.array([wp * Q_AXIS ** 2, wp * Q_AXIS ** 2, wp * Q_Q ** 2 + release * Q_RELEASE ** 2 + 1e-8,
                         (1 - wp) * Q_P ** 2, (1 - wp) * Q_P ** 2, (1 - wp) * Q_P ** 2])
    P = P + jnp.diag(q_noise)

    def h(s):
        return s[3:6] + s[2] * axis_of(s[0], s[1])

    # x_drawer as a kinematic measurement, in estimation ticks only once the handle belief is
    # tight (sqrt trace below KIN_GATE). Right after a release the handle belief keeps its
    # stale mean until the camera finds the handle again; fed in every tick (25 Hz) as if
    # independent, it would collapse q's release noise onto the stale opening, and the
    # re-localised handle would then move p instead of q (a heavy disturbance ending short
    # of the target). Decisions (real = 0) keep the full update: they predict what a tight
    # belief will tell the joint estimator (the covariance paths Sigma_drawer -> Sigma_kin).
    # A ramp, not a sigmoid: exactly 1 for a tight belief (trace below 0.9 KIN_GATE^2), 0 above 1.1.
    tight = jax.lax.stop_gradient(jnp.clip(0.5 + (1.0 - jnp.trace(Sigma_drawer) / KIN_GATE ** 2) / 0.2, 0.0, 1.0))
    w = 1.0 - real * (1.0 - tight)
    R = Sigma_drawer + R_KIN ** 2 * jnp.eye(3)
    b = ekf_update(Gaussian(k, P), x_drawer, h, R, w)
    # No gain from believing: the mean's update takes its gain with the covariances held
    # fixed. The posterior mean is a martingale (its expected change under any action is
    # zero), so how informative a measurement will be must not move the mean in a known
    # direction; only the covariance may depend on it. Otherwise the gain's sensitivity to
    # Sigma_drawer / Sigma_kin times the current residual between handle belief and joint
    # (whose sign is arbitrary) is a gradient of "make the handle certain, so that q
    # jumps towards the target": such paths won far from the handle and alternated.
    sg = jax.lax.stop_gradient
    mean = ekf_update(Gaussian(k, sg(P)), x_drawer, h, sg(R), w).mean
    b = Gaussian(mean, b.cov)
    # the joint limit: a drawer is never further in than closed (q >= 0). A violating
    # estimate is projected onto q = 0 along the covariance (the gain-weighted projection of
    # constrained Kalman filtering), which moves p through its correlation with q: a handle
    # found further away is then explained by the cabinet (p), not by an impossible
    # negative opening. (Re-truncating a consistent belief every tick would bias q upward.)
    k, P = b.mean, b.cov
    k = k - real * P[:, 2] * jnp.minimum(k[2], 0.0) / P[2, 2]
    return k, P + SIG_MIN * jnp.eye(6)


def truncate_ahead(x, P, b, n, weight):
    """Moment-matched N(x, P) conditioned on ``(y - b) . n >= 0``, blended by ``weight``.

    With ``s^2 = n' P n`` and ``a = (b - x) . n / s``: the mean moves by ``P n lam / s`` and
    the variance along ``n`` shrinks by ``1 + a lam - lam^2``, ``lam = phi(a) / (1 - Phi(a))``
    (the standard truncated-normal moments, applied through the regression ``P n / s^2``).
    """
    s = jnp.sqrt(n @ P @ n + 1e-12)
    a = jnp.clip((b - x) @ n / s, -8.0, 5.0)
    lam = jnp.exp(-0.5 * a * a) / jnp.sqrt(2.0 * jnp.pi) / (0.5 * jax.lax.erfc(a / jnp.sqrt(2.0)))
    Pn = P @ n
    return x + weight * Pn * lam / s, P + weight * jnp.outer(Pn, Pn) / (s * s) * (a * lam - lam * lam)


def ekf_update_predicted(belief: Gaussian, z, h, R, weight, real) -> Gaussian:
    """:func:`aicon_lite.core.ekf_update` with the innovation scaled by ``real``.

    Iterated (``IEKF_ITERS``) for the real measurement: with a large prior along the ray a
    single linearisation is overconfident in depth. ``real = 0`` is the predicted measurement ``z = h(x)`` *as a function of everything*
    (also the camera pose), so the mean and its derivatives are untouched while the
    covariance shrinks as the measurement model at the candidate pose says. (Passing
    ``z = stop_gradient(h(x))`` to the core's update would leave a spurious derivative
    of the innovation w.r.t. the camera pose.)
    """
    x, P = belief
    xi = x
    for _ in range(IEKF_ITERS):  # iterated EKF (Gauss-Newton on the bearing); real = 0: xi = x
        H = jax.jacfwd(h)(xi)
        S = H @ P @ H.T + R
        K = weight * jnp.linalg.solve(S, H @ P).T
        xi = x + K @ (real * (z - h(xi) - H @ (x - xi)))
    IKH = jnp.eye(x.shape[0], dtype=P.dtype) - K @ H
    P_new = IKH @ P @ IKH.T + K @ R @ K.T
    return Gaussian(xi, 0.5 * (P_new + P_new.T))


def goal(x_kin, Sigma_kin, target):
    return (x_kin[2] - target) ** 2 + Sigma_kin[2, 2]


def nominal_pull(known):
    """Nominal a_ee in the unrolled tick: move the handle along the estimated axis towards
    the target opening at V_PULL (pull to open, push to close; ~0 at the target)."""
    k = known["x_kin"]
    # tanh scale > DT * V_PULL: the nominal step never overshoots the target (it would
    # flip the sign of dg/dq in the unrolled tick and stall the real pull near the target)
    s = jnp.tanh((known["target"] - k[2]) / 0.05)
    return jnp.concatenate([s * V_PULL / V_MAX * axis_of(k[0], k[1]), jnp.zeros(3)])


# ----------------------------------------------------------------- declaration
def declare(par: NetParams = NetParams()) -> Network:
    net = Network()
    net.action("a_ee", (6,), nominal=nominal_pull, doc="EE twist (m/s, rad/s), world axes")
    net.action("a_hand", (1,), nominal=lambda s: jnp.zeros(1), doc="hand opening rate (1/s)")
    net.sensed("z_ee", (6,), doc="TCP position and rotation vector w.r.t. the start orientation")
    net.sensed("z_hand", (1,), doc="hand opening command 0..1")
    net.sensed("z_grip", (), doc="grasp evidence from the hand (0..1)")
    net.sensed("z_block", (), doc="contact evidence: the wrist force departs from the hand's weight (0..1)")
    net.sensed("z_cam", (2,), doc="handle bearing, normalised image coordinates")
    net.sensed("w_det", (), doc="detector weight (0 none or truncated, 1 detected)")
    net.sensed("z_end", (2,), doc="bearing of the bar's visible end when the blob is cut by a side of the image")
    net.sensed("end_side", (), doc="+1 / -1: that end lies at larger / smaller image x; 0: no visible end")
    net.sensed("calib", (21,), doc="start orientation R0 (9), camera position (3) and rotation (9) in EE")
    net.sensed("target", (), doc="task: target opening q* (m); the paper's goal has 0.20")
    net.sensed("real", (), doc="1: estimation tick with measurements; 0: decision (predicted measurements)")
    net.component("x_ee", f_x_ee, inputs=(prev("x_ee"), "a_ee", "z_ee", "real"), shape=(6,),
                  doc="EE pose (EKF on twists + proprioception)")
    net.component("x_hand", lambda x, a, z, r: f_x_hand(x, a, z[0] * jnp.ones(1), r),
                  inputs=(prev("x_hand"), "a_hand", "z_hand", "real"), shape=(1,), doc="hand 0 closed .. 1 open")
    net.connection("p_visible", functools.partial(f_p_visible, par=par),
                   inputs=(prev("x_drawer"), "x_ee", "calib"), shape=(), doc="handle inside the field of view")
    net.connection("w_cam", f_w_cam, inputs=("p_visible", prev("w_grasp"), "w_det", "real"), shape=(),
                   regime=("p_visible",), doc="camera -> handle interconnection weight")
    drawer_inputs = (prev("x_drawer"), prev("Sigma_drawer"), "a_ee", "x_ee", "w_cam", prev("w_grasp"),
                     "z_cam", "z_end", "end_side", "z_grip", "z_hand", "z_block", "calib", "real")
    def drawer(*a):
        a = list(a)
        a[10] = a[10][0]  # z_hand (1,) -> scalar
        return _drawer_update(*a, par=par)

    net.component("x_drawer", lambda *a: drawer(*a)[0], inputs=drawer_inputs, shape=(3,),
                  doc="handle position")
    net.component("Sigma_drawer", lambda *a: drawer(*a)[1], inputs=drawer_inputs, shape=(3, 3),
                  doc="handle position covariance")
    net.connection("p_grasped",
                   lambda xe, xh, xd, S, k, zg, zh, c, r: f_p_grasped(xe, xh[0], xd, S, k, zg, zh[0], c, r),
                   inputs=("x_ee", "x_hand", "x_drawer", "Sigma_drawer", prev("x_kin"), "z_grip", "z_hand",
                           "calib", "real"), shape=(), regime=("Sigma_drawer",),
                   doc="likelihood of holding the handle")
    net.connection("w_grasp", f_w_grasp, inputs=("p_grasped",), shape=(), regime=("p_grasped",),
                   doc="EE -> handle / kinematics interconnection weight")
    kin_inputs = (prev("x_kin"), prev("Sigma_kin"), "a_ee", "x_drawer", "Sigma_drawer", prev("w_grasp"),
                  "z_grip", "real")
    # Sigma_drawer is a regime input of the joint covariance (how much the handle belief
    # informs the kinematics) and of p_grasped: the paths of behaviour a run through it. The
    # joint *mean* reads it too (the gate and the gain), but takes no gradient through it
    # (no gain from believing, _kin_update): with nothing to make passive, it is no regime
    # input there, so the widgets offer no toggle that would change nothing.
    net.component("x_kin", lambda *a: _kin_update(*a)[0], inputs=kin_inputs, shape=(6,),
                  doc="(phi, theta, q, p): axis, opening, closed handle position")
    net.component("Sigma_kin", lambda *a: _kin_update(*a)[1], inputs=kin_inputs, shape=(6, 6),
                  regime=("Sigma_drawer",), doc="kinematics covariance")
    net.goal("g", goal, inputs=("x_kin", "Sigma_kin", "target"), doc="E[(q - target)^2], target 0.20 m in the paper")
    return net


#: "reduced" ablation (fig. 6): the viewpoint interconnections are made passive (their regime
#: inputs frozen): ``w_cam`` (p_visible: behaviour b) and the readers of the handle's
#: uncertainty, ``p_grasped`` and ``Sigma_kin`` (Sigma_drawer: the uncertainty-reduction
#: paths, behaviour a). 63 of the 152 paths are left; those with a gradient carry approach,
#: grasp and pull. The 21 of them that still pass Sigma_drawer (17 into the joint mean, 4 into
#: the handle's own next update) have zero gradient by construction (tested).
REDUCED = ("w_cam", "p_grasped", "Sigma_kin")


@functools.lru_cache(maxsize=4)
def build(par: NetParams = NetParams(), horizon: int = 2):
    """The compiled network (cached per process: compiling takes seconds)."""
    return declare(par).build(horizon=horizon)


# ----------------------------------------------------------------- adapters
def rot_log_np(R: np.ndarray) -> np.ndarray:
    from .kinematics import rot_log

    return rot_log(R)


def calib_vector(R0: np.ndarray, camera) -> np.ndarray:
    return np.concatenate([np.asarray(R0, float).ravel(), np.asarray(camera.ee_to_cam_pos, float),
                           np.asarray(camera.ee_to_cam_rot, float).ravel()]).astype(np.float32)


MAX_OPENING = 0.08         #: m, finger distance of a fully open hand
HAND_BAR = (0.012, 0.030)  #: m, finger opening that says "closed on the bar" (bar diameter 22 mm;
                           #: pinched near the fingertips it reads down to ~14 mm)


def _sig(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, x))))


def grasp_evidence(obs) -> float:
    """Hand evidence of a grasp: the fingers are held open by something of the bar's width.

    The commanded opening is well below the measured one (the fingers were stopped:
    4 mm margin, 0.7 mm soft, so a hand closed on nothing reads < 0.003 -- a few per
    cent of leak here would feed the pull path on an empty hand), and the measured
    opening is about the bar's diameter (22 mm).
    """
    o = obs.gripper_opening
    stopped = _sig((o - obs.hand_command * MAX_OPENING - 0.004) / 0.0007)
    lo, hi = HAND_BAR
    return float(stopped * _sig((o - lo) / 0.001) * _sig((hi - o) / 0.001))


CONTACT_N = (30.0, 3.0)    #: N: wrist force change (vs. the hand's weight at rest) that says "blocked", and its softness


def contact_evidence(obs, f_rest) -> float:
    """Contact evidence from the wrist F/T: the world-frame force departs from the one at
    rest (the hand's weight, read at reset) by well over what pulling the drawer needs."""
    if f_rest is None:
        return 0.0
    df = float(np.linalg.norm(obs.ft_world()[:3] - np.asarray(f_rest, float)))
    return _sig((df - CONTACT_N[0]) / CONTACT_N[1])


def _image_coords(ray) -> np.ndarray:
    """Normalised image coordinates (x/z, y/z) of a camera-frame ray (depth clamped)."""
    r = np.asarray(ray, float)
    return r[:2] / max(r[2], 1e-3)


def sensed_from_obs(obs, R0: np.ndarray, calib: np.ndarray, real: float = 1.0, target: float = TARGET_Q,
                    f_rest=None) -> dict:
    """The network's sensed inputs from one :class:`Observation` (nothing else; ``f_rest``:
    the wrist force at reset, read from an earlier observation)."""
    r = rot_log_np(np.asarray(obs.ee_rot) @ np.asarray(R0).T)
    det = obs.detection
    z_cam, w, z_end, side = np.zeros(2), 0.0, np.zeros(2), 0.0
    if det is not None and det.detected:
        z_cam = _image_coords(det.ray)
        w = 0.0 if det.truncated else 1.0  # truncated: centroid biased (measured: up to 40 px)
        if det.end_ray is not None:
            z_end, side = _image_coords(det.end_ray), float(det.end_side)
    f32 = np.float32
    return {"z_ee": np.concatenate([obs.ee_pos, r]).astype(f32), "z_hand": np.array([obs.hand_command], f32),
            "z_grip": f32(grasp_evidence(obs)), "z_block": f32(contact_evidence(obs, f_rest)),
            "z_cam": z_cam.astype(f32), "w_det": f32(w), "z_end": z_end.astype(f32), "end_side": f32(side),
            "calib": calib, "real": f32(real), "target": f32(target)}


def spherical(axis: np.ndarray) -> tuple[float, float]:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return math.atan2(a[1], a[0]), math.asin(float(np.clip(a[2], -1, 1)))


def initial_state(obs, handle_mean, handle_cov, axis_phi_theta, axis_cov, q0: float = 0.0,
                  q_std: float = 0.001) -> dict:
    """Network state at reset from the robot's own pose and the scenario's *prior* (not the truth).

    The drawer starts at the opening ``q0`` it is said to have (0: closed), std ``q_std``
    = 1 mm: a handle found elsewhere before the first grasp is then explained by the
    closed position ``p = handle - q0 axis``, not by ``q``.
    """
    f32 = np.float32
    phi, th = axis_phi_theta
    Sk = np.zeros((6, 6))
    Sk[:2, :2] = np.asarray(axis_cov, float)
    Sk[2, 2] = q_std ** 2
    Sk[3:, 3:] = np.asarray(handle_cov, float)
    p = np.asarray(handle_mean, float) - q0 * np.asarray(axis_of(phi, th), float)
    return {"x_ee": np.concatenate([obs.ee_pos, np.zeros(3)]).astype(f32),
            "x_hand": np.array([obs.hand_command], f32),
            "x_drawer": np.asarray(handle_mean, f32), "Sigma_drawer": np.asarray(handle_cov, f32),
            "x_kin": np.array([phi, th, q0, *p], f32), "Sigma_kin": Sk.astype(f32),
            "w_grasp": f32(0.0)}
