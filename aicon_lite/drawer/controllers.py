"""The drawer controllers by name, and what the episode loop asks of a controller.

:data:`REGISTRY` is the one list of controller names: the AICON variants of fig. 6
(:data:`aicon_lite.drawer.aicon.controller.VARIANTS`) and the planner baselines of §V-C
(:data:`aicon_lite.drawer.baselines.BASELINES`). The command line's choices are generated
from it, and :func:`make_controller` builds from it; a name not in it is an error.

A controller is anything with the three methods of :class:`Controller`; its decision
carries the twist ``a_ee`` and hand rate ``a_hand`` for the world, the winning ``path``,
and ``stop`` (non-empty: the controller gives up, saying why).
"""
from __future__ import annotations

from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np

from .baselines import BASELINES, make_baseline
from .aicon.controller import VARIANTS, AiconController


class Decision(Protocol):
    """One tick's decision (:class:`aicon_lite.drawer.aicon.controller.Decision` is one)."""

    a_ee: np.ndarray   #: (6,) twist (m/s, rad/s) sent to the world
    a_hand: float      #: 1/s, rate of the hand's opening command
    path: int          #: winning path index (-1: none or the sum)
    norms: np.ndarray  #: every path's gradient norm (may be empty)
    values: dict       #: network values of the tick, for the log (may be empty)
    stop: str          #: non-empty: stop the episode, for this reason
    extra: dict        #: more per-tick fields for the log


@runtime_checkable
class Controller(Protocol):
    """What :func:`aicon_lite.drawer.episode.run_episode` calls.

    ``reset(obs, prior)`` starts an episode from the first observation and the prior
    (:func:`aicon_lite.drawer.aicon.controller.prior_belief`: handle mean and covariance, axis
    angles and covariance, believed opening); ``step(obs)`` returns the tick's
    :class:`Decision`; ``path_labels()`` names the paths that ``Decision.path`` indexes.
    """

    def reset(self, obs, prior) -> None: ...

    def step(self, obs) -> Any: ...

    def path_labels(self) -> list[str]: ...


def _aicon(name: str) -> Callable:
    return lambda seed, target: AiconController.named(name, seed, target=target)


def _baseline(name: str) -> Callable:
    return lambda seed, target: make_baseline(name, seed=seed, target=target)


#: controller name -> factory(seed, target) -> Controller
REGISTRY: dict[str, Callable] = {**{n: _aicon(n) for n in VARIANTS}, **{n: _baseline(n) for n in BASELINES}}
#: every controller name, in the registry's order
CONTROLLER_NAMES = tuple(REGISTRY)


def make_controller(name: str, seed: int = 0, target: float = 0.20) -> Controller:
    """A fresh controller ``name`` (one of :data:`CONTROLLER_NAMES`) for a task with this target opening."""
    if name not in REGISTRY:
        raise ValueError(f"unknown controller {name!r}; choose from {', '.join(CONTROLLER_NAMES)}")
    return REGISTRY[name](seed, float(target))
