"""The AICON core: declare a network, enumerate its paths, take the steepest gradient.

Paper map: eq. (1) components -> :meth:`Network.component`; eq. (2) active
interconnections -> :meth:`Network.connection`; eq. (3) control law ->
:func:`descend`; eq. (4) steepest gradient -> :func:`select` inside
:meth:`Compiled.decide` and :meth:`Compiled.step`.

Modules: :mod:`.spec` (the declaration and its checks), :mod:`.network` (the
builder), :mod:`.unroll` (ticks, paths, the forward pass), :mod:`.gated` and
:mod:`.jacobian` (the two exact path-gradient backends), :mod:`.paths` (the
compiled network), :mod:`.select` (eq. 3-4), :mod:`.estimators` (EKF parts).
"""

from .estimators import Gaussian, ekf_predict, ekf_update, entropy, kf_predict, kf_update, moving_average
from .network import Network
from .paths import BACKENDS, Compiled, PathGradients, Toggles, compile
from .select import MODES, SUM, STEEPEST, Selection, descend, group_norms, pick_max, select
from .spec import Function, NetworkError, Prev, Quantity, Spec, prev
from .unroll import PathInfo, UnrolledNetwork

__all__ = [
    "BACKENDS", "Compiled", "Function", "Gaussian", "MODES", "Network", "NetworkError", "PathGradients",
    "PathInfo", "Prev", "Quantity", "STEEPEST", "SUM", "Selection", "Spec", "Toggles", "UnrolledNetwork",
    "compile", "descend", "ekf_predict", "ekf_update", "entropy", "group_norms", "kf_predict", "kf_update",
    "moving_average", "pick_max", "prev", "select",
]
