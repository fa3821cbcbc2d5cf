"""The robot's operating limits, shared by the world and every controller.

The world's Cartesian controller accepts twists up to its hard caps (``env.V_MAX``,
``env.W_MAX``); controllers *operate* at the speeds below, those of the paper's authors'
real-robot setup (0.06 m/s, 0.15 rad/s), and open or close the hand at ``HAND_RATE``.
An action in "cap units" (a twist divided by these caps) is what AICON's eq. 3 adjusts,
so that eq. 4 compares the goal decrease each candidate can achieve in one tick.
"""
from __future__ import annotations

from typing import NamedTuple

CONTROL_HZ = 25.0          #: Hz, the world's default control rate
CONTROL_DT = 1.0 / CONTROL_HZ  #: s, one control tick


class SpeedCaps(NamedTuple):
    """Operating speed caps: linear (m/s), angular (rad/s), hand opening rate (1/s)."""

    v: float = 0.06
    w: float = 0.15
    hand: float = 2.0


CAPS = SpeedCaps()
