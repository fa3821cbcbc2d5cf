"""Every constant of the drawer AICON network, with its name and unit, in one immutable type.

``DrawerParams`` is hashable (a NamedTuple of floats), so a compiled network is cached per
parameter set and a sweep is ``DEFAULT._replace(pix_std=3.0)``. The control period and
the speed caps are not parameters of the network's own: they come from the world
(:mod:`aicon_lite.drawer.limits`), so the world and every controller agree on them.
Geometry of the handle and hand is the scene's (:mod:`aicon_lite.drawer.scene`): the
estimator knows the object it looks for, not where it is.
"""
from __future__ import annotations

from typing import NamedTuple

from .. import limits
from ..scene import HANDLE_HALF_LENGTH, HANDLE_RADIUS, MAX_OPENING


class DrawerParams(NamedTuple):
    """Constants of the drawer network (SI units unless stated; "per tick" = one control period)."""

    # -- world: control period and operating caps (the action is in units of the caps)
    dt: float = limits.CONTROL_DT          #: s, one control tick
    v_max: float = limits.CAPS.v           #: m/s, linear cap (``a_ee[:3] = 1``)
    w_max: float = limits.CAPS.w           #: rad/s, angular cap (``a_ee[3:] = 1``)
    hand_rate: float = limits.CAPS.hand    #: 1/s, hand opening rate for a_hand = 1

    # -- the object and the hand
    bar_half: float = HANDLE_HALF_LENGTH   #: m, half length of the handle bar
    bar_radius: float = HANDLE_RADIUS      #: m, radius of the bar (a capsule)
    max_opening: float = MAX_OPENING       #: m, finger distance of the open hand
    grasp_offset: float = 0.012            #: m, the TCP stands this far past the bar centre (pads on the bar)
    finger_depth: float = 0.022            #: m, depth of the finger pads along the approach (half: around the TCP)

    # -- grasp quality kernel (expected over the handle belief, eq. 2's p_grasped)
    tol_along: float = 0.012               #: m, tolerance along the drawer axis
    tol_bar: float = 0.030                 #: m, tolerance along the bar
    tol_vert: float = 0.010                #: m, tolerance across the bar (fingers above and below it)
    tol_rot: float = 0.15                  #: rad, tolerance of the approach direction
    near: float = 0.012                    #: m, scale of "fingers around the bar" (closing helps only here)
    miss_open: float = 0.013               #: m, fingers closer than this hold nothing between their pads (the
                                           #: bar is 22 mm thick; pinched near the fingertips it reads down to 14 mm)
    open_soft: float = 0.001               #: m, softness of that switch

    # -- camera model (the intrinsics are inputs: ``calib``)
    pix_std: float = 2.0                   #: px, bearing noise of one detection (centroid + detector)
    corr_ticks: float = 4.0                #: ticks over which pixel noise is correlated (noise inflation)
    cap_model: float = 0.15                #: model error of centroid and end, in units of the bar's apparent radius
    seg_model: float = 0.10                #: model error along the bar, per share of its image length out of view
    model_ticks: float = 25.0              #: ticks over which model errors persist (systematic: counted once per second)
    vis_soft: float = 0.08                 #: rad, softness of the field-of-view window (heavy-tailed outside)
    vis_margin: float = 0.9                #: share of the half field of view inside which the centre counts as in view
    det_miss: float = 0.05                 #: probability that the detector misses a handle in view
    front_min: float = 0.06                #: m, a handle closer than this in front of the camera is not seen

    # -- robust updates: a belief may be wrong (a mixture with a broad component, collapsed)
    outlier_prior: float = 0.02            #: prior probability per piece of evidence that the belief is wrong
    outlier_std: float = 0.06              #: m, spread of "the handle is somewhere else"
    iekf_iters: int = 2                    #: Gauss-Newton iterations of the bearing update

    # -- hand evidence
    r_grasp: float = 0.004                 #: m, the held handle is at the grasp point within this, across the pads
    r_grasp_along: float = 0.008           #: m, ... and along the approach (the bar may slide along the pads)
    miss_reach: float = 0.020              #: m, a hand closed on nothing: the bar lies at least this far past the TCP
    contact_soft: float = 0.005            #: m, softness of the contact / miss half-spaces

    # -- process noise (std per sqrt(tick) unless stated)
    q_handle: float = 0.0005               #: m, free handle drift
    q_slip: float = 0.002                  #: m, the held handle slides against the fingers
    q_release: float = 0.10                #: m, handle and opening when the grasp is lost (std, once)
    q_q: float = 0.002                     #: m, opening while grasped
    q_axis: float = 0.01                   #: rad, axis direction while grasped
    q_p: float = 0.0005                    #: m, closed handle position while not grasped
    sig_min: float = 1e-6                  #: m^2 (rad^2), variance floor: no belief is tighter than ~1 mm (1 mrad)

    # -- decision (the unrolled second tick)
    v_pull: float = 0.5                    #: m/s, nominal pull of the unrolled tick (a linearisation point)
    pull_soft: float = 0.05                #: m, the nominal pull fades within this of the target opening
    horizon: int = 2                       #: unrolled ticks
    view_ticks: float = 25.0               #: a decision values a viewpoint by the information of this many
                                           #: ticks of looking from it (1: the next tick's alone)


DEFAULT = DrawerParams()
