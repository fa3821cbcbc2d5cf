"""Figures of the drawer showcase (paper §V): they read the network and the run logs, never control.

* :mod:`.network`: fig. 4, the drawer network with one path per sub-behaviour coloured;
* :mod:`.curves`: the network's own ``p_visible`` and ``p_grasped`` as curves, and the
  in-hand camera's view with the detector's pixel and its back-projected ray;
* :mod:`.runs`: one run log over time (winning path, ``q``, ``trace Sigma_drawer``,
  ``p_visible``, ``p_grasped``);
* :mod:`.potential`: fig. 3, the steepest EE direction on an xz grid at moments of a run
  (it runs an episode, so it needs the MuJoCo world);
* :mod:`.results`: success rates and per-trial metrics of an evaluation (figs. 5, 6).

The colours of the sub-behaviours are those of :data:`aicon_lite.drawer.aicon.behaviours.BEHAVIOUR_COLORS`
and the colours of the controllers those of :data:`aicon_lite.drawer.plots.CONTROLLER_COLORS`,
in every figure. Each module is imported on its own (``from aicon_lite.drawer.figures import
network``); none of them chooses the matplotlib backend.
"""
