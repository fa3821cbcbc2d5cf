"""The drawer-opening AICON network (paper §V-A/B, fig. 4), declared on the core.

Quantities of one tick (``prev``: the tick before)::

    actions     a_ee (6: EE twist in units of the speed caps, world axes), a_hand (1: hand rate, caps)
    sensed      z_ee (6: TCP position, rotation vector w.r.t. the start), z_hand (hand command),
                z_open (finger opening), z_grip (grasp evidence), z_block (contact evidence), z_cam (2: mask centroid,
                normalised), w_det (1 detected, 0 not), z_end, end_side (visible end of a cut
                bar, segment perception only), calib (24), target (q*)
    components  x_ee, x_hand                   proprioception
                x_drawer, Sigma_drawer         the handle (robust EKF: camera, hand, negative evidence)
                x_kin, Sigma_kin               the joint (phi, theta, q, p): pulls while grasped and what
                                               the handle estimator learns
    connections p_visible  <- x_ee, prev x_drawer                 angle of the handle vs the field of view
                w_cam      <- p_visible, w_det                    regime: p_visible
                p_grasped  <- x_ee, x_hand, x_drawer, Sigma_drawer, prev x_kin, ...   regime: Sigma_drawer
                w_grasp    <- p_grasped                           regime: p_grasped
    goal        g = (q - q*)^2 of the estimated opening

Two ticks are unrolled (``horizon = 2``); the second one applies the nominal pull along the
estimated axis (:func:`~.components.nominal_pull`), so the value of *being grasped* in the
first tick is what a pull would then achieve. The sub-behaviours of §V-B are paths
(fig. 4's coloured ones): **pull** ``a_ee -> x_kin ⇒ x_kin -> g`` (the grasped handle moves
with the EE); **approach** ``a_ee -> x_ee -> p_grasped -> w_grasp ⇒ x_kin -> g``; **grasp**
``a_hand -> x_hand -> p_grasped -> ...``; **view change** ``a_ee -> x_ee -> Sigma_drawer ->
p_grasped -> ...`` (a new viewpoint shrinks the handle's covariance, which raises the
expected grasp quality); **visibility**
``a_ee -> x_ee -> p_visible -> w_cam -> Sigma_drawer -> ...``.
"""
from __future__ import annotations

import functools

import jax.numpy as jnp

from ...core import Network, prev
from . import components as C
from .geometry import CALIB_SIZE
from .params import DEFAULT, DrawerParams

#: The "reduced" ablation (fig. 6): the viewpoint interconnections made passive (their regime
#: inputs frozen): ``w_cam`` (p_visible: behaviour b) and ``p_grasped``'s reading of the
#: handle's uncertainty (Sigma_drawer: the uncertainty-reduction paths, behaviour a).
REDUCED = ("w_cam", "p_grasped")

HANDLE_INPUTS = (prev("x_drawer"), prev("Sigma_drawer"), prev("x_kin"), "a_ee", "x_ee", "w_cam", prev("w_grasp"),
                 "z_cam", "w_det", "z_end", "end_side", "z_grip", "z_open", "z_block", "calib")
KIN_INPUTS = (prev("x_kin"), prev("Sigma_kin"), "a_ee", prev("x_drawer"), prev("Sigma_drawer"), "x_drawer",
              "Sigma_drawer", prev("w_grasp"), "z_grip")


def declare(par: DrawerParams = DEFAULT) -> Network:
    """The network of fig. 4 for the parameters ``par`` (not yet compiled).

    Every function is *phased* (it is told whether it runs in the estimation tick or in a
    decision); each Gaussian estimator is one function with two outputs, its mean and
    covariance, updated together once per tick.
    """
    P = functools.partial
    net = Network()
    net.action("a_ee", (6,), nominal=P(C.nominal_pull, par=par), doc="EE twist in units of the speed caps")
    net.action("a_hand", (1,), nominal=lambda s: jnp.zeros(1), doc="hand opening rate in units of its cap")
    for name, shape, doc in (
            ("z_ee", (6,), "TCP position and rotation vector w.r.t. the start orientation"),
            ("z_hand", (1,), "hand opening command 0..1"),
            ("z_open", (), "measured finger opening (m)"),
            ("z_grip", (), "grasp evidence of the hand 0..1"),
            ("z_block", (), "contact evidence of the wrist force 0..1"),
            ("z_cam", (2,), "mask centroid, normalised image coordinates"),
            ("w_det", (), "1: the handle's colour was detected, 0: not"),
            ("z_end", (2,), "visible end of a bar cut by a side of the image (segment perception)"),
            ("end_side", (), "+1 / -1: that end lies at larger / smaller image x; 0: none"),
            ("calib", (CALIB_SIZE,), "start orientation, camera extrinsics and image bounds"),
            ("target", (), "the task's target opening q* (m)")):
        net.sensed(name, shape, doc=doc)
    net.component("x_ee", P(C.x_ee, par=par), inputs=(prev("x_ee"), "a_ee", "z_ee"), shape=(6,), phased=True,
                  doc="EE pose (proprioception)")
    net.component("x_hand", P(C.x_hand, par=par), inputs=(prev("x_hand"), "a_hand", "z_hand"), shape=(1,),
                  phased=True, doc="hand, 0 closed .. 1 open")
    net.connection("p_visible", P(C.p_visible, par=par), inputs=(prev("x_drawer"), "x_ee", "calib"), shape=(),
                   doc="the handle is in the camera's field of view")
    net.connection("w_cam", C.w_cam, inputs=("p_visible", "w_det"), shape=(), regime=("p_visible",), phased=True,
                   doc="camera -> handle interconnection weight")

    net.component(("x_drawer", "Sigma_drawer"), P(C.handle, par=par), inputs=HANDLE_INPUTS, shape=((3,), (3, 3)), phased=True,
                  doc=("handle position", "handle position covariance"))
    net.connection("p_grasped",
                   lambda xe, xh, xd, S, k, zg, zo, c, estimating: C.p_grasped(xe, xh[0], xd, S, k, zg, zo, c,
                                                                                estimating, par),
                   inputs=("x_ee", "x_hand", "x_drawer", "Sigma_drawer", prev("x_kin"), "z_grip", "z_open", "calib"),
                   shape=(), regime=("Sigma_drawer",), phased=True, doc="likelihood of holding the handle")
    net.connection("w_grasp", C.w_grasp, inputs=("p_grasped",), shape=(), regime=("p_grasped",),
                   doc="EE -> handle / joint interconnection weight")
    net.component(("x_kin", "Sigma_kin"), P(C.kin, par=par), inputs=KIN_INPUTS, shape=((6,), (6, 6)), phased=True,
                  doc=("joint: axis (phi, theta), opening q, closed handle position p", "joint covariance"))
    net.goal("g", C.goal, inputs=("x_kin", "target"), doc="(q - q*)^2")
    return net


@functools.lru_cache(maxsize=4)
def build(par: DrawerParams = DEFAULT):
    """The compiled network for ``par`` (Jacobian-product path gradients; cached per process)."""
    return declare(par).build(horizon=par.horizon, backend="jacobian")
