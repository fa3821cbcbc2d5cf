"""Reusable ipywidgets helpers: toggle active interconnections and the steepest/sum switch, re-run, redraw.

:class:`InterconnectionPanel` is generic: give it a compiled network (its active
interconnections become toggle buttons), a ``run(mode, passive)`` function and
a ``render(result)`` function that draws into the panel's output area, plus a
``summary(result)`` that turns a result into one line of text. Every change of
a toggle re-runs and redraws. :func:`toy_panel` wires it to the toy network of
:mod:`aicon_lite.core.toy`, :func:`blocksworld_panel` to one Blocks World problem and
:func:`drawer_panel` to the MuJoCo drawer (plus the step adaptation, the perception, and
prior-sigma and pixel-noise sliders). The drawer's modules import MuJoCo, so the drawer
helpers import them when called: the toy and Blocks World panels do not need it.

Widgets need a live front end. :meth:`InterconnectionPanel.show` therefore returns
a display object that carries two views of the panel: the live widget, and a PNG
of its first run (the figure with the result line in its title). JupyterLab shows
the widget; a reader without a widget manager (a static HTML page of the notebook,
the HTML book, a viewer that does not run JavaScript) sees the figure. The figure
reaches the widget's output area as data (``Output.outputs``), not as display
messages, so a kernel client without a front end (nbval, nbclient) records it once,
in the cell's result. Widget cells are tagged ``nbval-ignore-output``. The result
line carries the CSS class ``aicon-result`` and the toggles
``aicon-toggle-<connection>`` / ``aicon-mode`` so that a browser test can find them.
"""

from __future__ import annotations

import base64
import html
from typing import Any, Callable, NamedTuple

import matplotlib.pyplot as plt
import numpy as np

from . import fast_mode


def active_interconnections(compiled) -> list[str]:
    """Names of the connections of a compiled network that have a regime (can be made passive), in order."""
    seen: list[str] = []
    for c, _ in compiled.regimes:
        if c not in seen:
            seen.append(c)
    return seen


class InterconnectionPanel:
    """Toggles for each active interconnection + a steepest/sum switch that re-run ``run`` and redraw.

    run(mode: str, passive: tuple[str, ...]) -> result; render(result) draws with
    matplotlib (figures are displayed into the output area and closed);
    summary(result) -> one line of text shown above the figure; connections: the
    interconnections that get a toggle (default: every active one, in order).
    """

    def __init__(self, compiled, run: Callable[[str, tuple], Any], render: Callable[[Any], Any],
                 summary: Callable[[Any], str], title: str = "", connections=None):
        import ipywidgets as W

        self.compiled, self._run, self._render, self._summary = compiled, run, render, summary
        known = active_interconnections(compiled)
        if connections is not None:
            bad = [c for c in connections if c not in known]
            if bad:
                raise ValueError(f"{bad} are not active interconnections of this network; active ones: {known}")
        self.connections = known if connections is None else list(connections)
        self.toggles = {}
        for c in self.connections:
            t = W.ToggleButton(value=True, description=f"{c}: active", tooltip=f"make {c!r} passive",
                               layout=W.Layout(width="auto"))
            t.add_class(f"aicon-toggle-{c}")
            t.observe(self._on_toggle, names="value")
            self.toggles[c] = t
        self.mode = W.ToggleButtons(options=["steepest", "sum"], value="steepest",
                                    description="gradient:", style={"button_width": "80px"})
        self.mode.add_class("aicon-mode")
        self.mode.observe(lambda _: self.update(), names="value")
        self.result = W.HTML(value="")
        self.result.add_class("aicon-result")
        self.out = W.Output()
        head = [W.HTML(f"<b>{html.escape(title)}</b>")] if title else []
        self.widget = W.VBox(head + [W.HBox(list(self.toggles.values()) + [self.mode]), self.result, self.out])
        self.last = None
        self.text = ""  # the result line as plain text
        self.png: bytes | None = None  # the latest run's figure as PNG
        self.busy = False

    # -- state ----------------------------------------------------------------
    @property
    def passive(self) -> tuple[str, ...]:
        return tuple(c for c, t in self.toggles.items() if not t.value)

    def _on_toggle(self, change) -> None:
        t = change["owner"]
        name = next(c for c, w in self.toggles.items() if w is t)
        t.description = f"{name}: {'active' if t.value else 'passive'}"
        self.update()

    # -- running --------------------------------------------------------------
    def update(self) -> None:
        """Re-run with the current toggles and redraw (called on every change)."""
        self.busy = True
        mode, passive = self.mode.value, self.passive
        self.result.value = f"<span>running {mode}, passive={list(passive)} …</span>"
        try:
            self.last = self._run(mode, passive)
            self.text = self._summary(self.last)
            self.png = figure_png(self._render(self.last))
            self.out.outputs = () if self.png is None else (png_output(self.png, self.text),)
            self.result.value = f"<span>{html.escape(self.text, quote=False)}</span>"
        except Exception as e:  # noqa: BLE001 - shown to the reader, then re-raised
            self.result.value = f"<span style='color:#c00'>error: {html.escape(repr(e))}</span>"
            raise
        finally:
            self.busy = False

    def show(self) -> "PanelView":
        """Run once and return the panel for display (a cell's last expression): the live widget, and
        the first run's figure for a reader without a widget manager."""
        self.update()
        return PanelView(self.widget, self.png, self.text)

    def static(self, mode: str = "steepest", passive: tuple = ()):
        """The same run and figure without widgets (what nbval and a static HTML export see)."""
        res = self._run(mode, tuple(passive))
        print(self._summary(res))
        return self._render(res)


def figure_png(fig) -> bytes | None:
    """A matplotlib figure as PNG bytes, drawn as the inline backend draws it; the figure is closed."""
    if fig is None:
        return None
    from IPython.core.pylabtools import print_figure

    try:
        return print_figure(fig, "png")
    finally:
        plt.close(fig)


def png_output(png: bytes, text: str = "") -> dict:
    """A display_data output (nbformat) of a PNG with ``text`` as its plain-text form."""
    return {"output_type": "display_data", "metadata": {},
            "data": {"image/png": base64.b64encode(png).decode("ascii"), "text/plain": text or "<figure>"}}


class PanelView:
    """What :meth:`InterconnectionPanel.show` returns: one output with two views of the panel.

    Its MIME bundle holds the widget's view (JupyterLab's widget manager renders it
    live) and the first run's figure as ``image/png``, with the result line as
    ``text/plain``. A front end picks the richest view it can render, so a page
    without a widget manager shows the figure instead of an empty box.
    """

    def __init__(self, widget, png: bytes | None, text: str):
        self.widget, self.png, self.text = widget, png, text

    def _repr_mimebundle_(self, include=None, exclude=None):
        data = dict(self.widget._repr_mimebundle_(include=include, exclude=exclude) or {})
        if self.png is not None:
            data["image/png"] = base64.b64encode(self.png).decode("ascii")
        data["text/plain"] = self.text
        return data

    def __repr__(self) -> str:
        return self.text


# -- tables ------------------------------------------------------------------------
def table(header, rows, fmt: str = "{:.4g}"):
    """A Markdown table for a notebook cell: renders as a table in JupyterLab and HTML exports.

    header: column names; rows: sequences of cells (floats are written with ``fmt``,
    everything else with ``str``; ``|`` in a cell is escaped). Returns an
    :class:`IPython.display.Markdown` object; display it as the cell's last expression.
    """
    from IPython.display import Markdown

    def cell(v) -> str:
        if isinstance(v, (float, np.floating)):
            v = fmt.format(float(v))
        return str(v).replace("|", "\\|").replace("\n", " ")

    header = [cell(h) for h in header]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        r = list(r)
        if len(r) != len(header):
            raise ValueError(f"table: a row has {len(r)} cells, the header {len(header)}: {r!r}")
        lines.append("| " + " | ".join(cell(v) for v in r) + " |")
    return Markdown("\n".join(lines))


# -- the toy network ------------------------------------------------------------
def toy_steps() -> int:
    """Tick budget of a toy run: 80 in fast mode (enough to reach the goal and to show waiting), else 200."""
    return 80 if fast_mode() else 200


def toy_summary(mode: str, passive: tuple, log) -> str:
    return (f"{mode}, passive={list(passive)}: {log.reason} after {len(log.x)} ticks "
            f"(x = {log.x[-1]:.2f}, door = {log.door[-1]:.2f})")


def plot_toy_run(log, labels: list[str], title: str = "", axes=None):
    """x(t) and door(t) above, the winning path per tick below (sum mode: one 'sum' row). Returns the figure."""
    from .core.toy import DOOR, TARGET

    if axes is None:
        fig, axes = plt.subplots(2, 1, figsize=(7.5, 4.6), sharex=True, gridspec_kw={"height_ratios": [2, 1.3]})
    else:
        fig = axes[0].figure
    t = np.arange(1, len(log.x) + 1)
    ax = axes[0]
    ax.plot(t, log.x, label="x (position)")
    ax.plot(t, log.door, label="door (openness)")
    ax.axhline(TARGET, color="g", ls=":", lw=1, label="target")
    ax.axhline(DOOR, color="k", ls=":", lw=1, label="door position")
    ax.set_ylim(-0.05, 1.1)
    ax.legend(loc="center right", fontsize=7)
    ax.set_title(title or log.reason, fontsize=9)
    ax = axes[1]
    rows = sorted(set(int(p) for p in log.path))
    names = ["sum of all paths" if p < 0 else labels[p] for p in rows]
    ax.scatter(t, [rows.index(int(p)) for p in log.path], s=8, c="#E03131")
    ax.set_yticks(range(len(rows)), names, fontsize=7)
    ax.set_ylim(-0.5, len(rows) - 0.5)
    ax.set_xlabel("tick")
    ax.set_title("winning path", fontsize=9)
    fig.tight_layout()
    return fig


def toy_panel(steps: int | None = None) -> InterconnectionPanel:
    """The widget panel for the toy network: toggle ``passable``, switch steepest/sum, see the run."""
    from .core.toy import run_toy, toy_network

    net = toy_network()
    labels = net.path_labels()
    steps = toy_steps() if steps is None else steps

    def run(mode, passive):
        return mode, passive, run_toy(mode, passive=passive, steps=steps)

    def render(res):
        mode, passive, log = res
        return plot_toy_run(log, labels, title=toy_summary(mode, passive, log))

    return InterconnectionPanel(net, run, render, lambda r: toy_summary(*r), title="toy: reach the target behind the door")


# -- Blocks World -----------------------------------------------------------------
def blocksworld_summary(goal_kind: str, mode: str, passive: tuple, seed: int, plan, reason: str, moves,
                        optimal: int | None = None) -> str:
    """One line: the settings, the reason, and the plan length (vs optimal)."""
    opt = "" if optimal is None else f" (optimal {optimal})"
    got = f"{len(plan)} moves{opt}" if plan is not None else f"after {len(moves)} moves{opt}"
    return f"{goal_kind}, {mode}, passive={list(passive)}, seed {seed}: {reason}, {got}"


class BlocksWorldPanel(InterconnectionPanel):
    """:class:`InterconnectionPanel` plus a naive/interconnected goal switch and a seed, for one problem.

    Every change re-solves (:func:`aicon_lite.blocksworld.explain.trace`) and
    redraws the plan strip with the winning path of each move. The goal switch
    has the CSS class ``aicon-goal``, the seed ``aicon-seed``.
    """

    def __init__(self, initial, goal, names=None, max_frames: int = 10, title: str = ""):
        import ipywidgets as W

        from .blocksworld.explain import draw_plan_paths, trace
        from .blocksworld.optimal import optimal_length
        from .blocksworld.solver import _network

        self.initial, self.goal_state = np.asarray(initial), np.asarray(goal)
        self.optimal = optimal_length(self.initial, self.goal_state)

        def solve_and_trace(mode, passive, goal_kind, seed):
            plan, reason, moves = trace(self.initial, self.goal_state, goal_kind=goal_kind, mode=mode,
                                        seed=seed, passive=passive)
            return goal_kind, mode, tuple(passive), seed, plan, reason, moves

        def render(res):
            *_, moves = res
            return draw_plan_paths(self.initial, moves, None, names, max_frames=max_frames,
                                   title=self._summary(res))

        self._solve = solve_and_trace
        self.goal_kind = W.ToggleButtons(options=["interconnected", "naive"], value="interconnected",
                                         description="goal:", style={"button_width": "110px"})
        self.goal_kind.add_class("aicon-goal")
        self.seed = W.BoundedIntText(value=0, min=0, max=10_000, description="seed:", layout=W.Layout(width="140px"))
        self.seed.add_class("aicon-seed")
        super().__init__(_network(len(self.initial)),
                         lambda mode, passive: solve_and_trace(mode, passive, self.goal_kind.value, self.seed.value),
                         render, lambda r: blocksworld_summary(*r, optimal=self.optimal), title=title)
        self.goal_kind.observe(lambda _: self.update(), names="value")
        self.seed.observe(lambda _: self.update(), names="value")
        controls = self.widget.children[-3]
        self.widget.children = self.widget.children[:-3] + (
            W.HBox([self.goal_kind, self.seed]), controls) + self.widget.children[-2:]

    def static(self, mode: str = "steepest", passive: tuple = (), goal_kind: str = "interconnected",
               seed: int = 0):
        """The same run and figure without widgets (for nbval and static exports)."""
        res = self._solve(mode, tuple(passive), goal_kind, seed)
        print(self._summary(res))
        return self._render(res)


def blocksworld_panel(initial, goal, names=None, max_frames: int = 10, title: str = "") -> BlocksWorldPanel:
    """Widget panel for one Blocks World problem: goal naive/interconnected, steepest/sum, ``on`` active/passive, seed."""
    return BlocksWorldPanel(initial, goal, names=names, max_frames=max_frames,
                            title=title or "Blocks World: toggle the goal, the gradient and the 'on' interconnection")


# -- the drawer ---------------------------------------------------------------------
#: direction of the prior's mean offset in :func:`drawer_scenario` (the uncertain scenario's, per sigma)
PRIOR_OFFSET_DIR = (0.8, -0.6, 0.4)
#: the detector's two modes (the scenario's ``perception``): the bar's visible end too, or the centroid only
PERCEPTIONS = ("segment", "bearing")


def drawer_time_limit() -> float:
    """Simulated seconds of a drawer panel run: 15 in fast mode (a nominal opening takes ~10 s), else 30."""
    return 15.0 if fast_mode() else 30.0


def drawer_scenario(condition: str = "nominal", prior_sigma: float | None = None, pixel_std: float | None = None,
                    perception: str | None = None):
    """(Scenario, target) of a named condition with the handle prior, the pixel noise and/or the perception replaced.

    ``prior_sigma`` (m): handle prior covariance ``diag(s², s², (s/2)²)`` with the mean one
    sigma off along :data:`PRIOR_OFFSET_DIR` (``s = 0.1`` is the *uncertain* scenario's prior,
    ``s = 0.01`` about the nominal one); ``pixel_std`` (px): noise on the detector's centroid;
    ``perception``: one of :data:`PERCEPTIONS`.
    """
    from dataclasses import replace

    # the drawer imports MuJoCo: only a drawer panel needs it, not the toy or Blocks World ones
    from .drawer.conditions import condition as get_condition

    sc, target = get_condition(condition)
    if prior_sigma is not None:
        s = float(prior_sigma)
        if not s > 0:
            raise ValueError(f"prior_sigma must be > 0 m, got {prior_sigma}")
        sc = sc.replace(prior=replace(sc.prior, handle_offset=tuple(s * x for x in PRIOR_OFFSET_DIR),
                                      handle_cov=((s * s, 0.0, 0.0), (0.0, s * s, 0.0), (0.0, 0.0, s * s / 4))))
    if pixel_std is not None:
        sc = sc.replace(noise=replace(sc.noise, pixel_std=float(pixel_std)))
    if perception is not None:
        if perception not in PERCEPTIONS:
            raise ValueError(f"perception must be one of {PERCEPTIONS}, got {perception!r}")
        sc = sc.replace(perception=perception)
    return sc, target


class DrawerRun(NamedTuple):
    """One drawer panel run: its settings and the episode's log."""
    mode: str
    passive: tuple
    prior_sigma: float
    pixel_std: float
    log: Any
    step_adapt: bool = True
    perception: str = "segment"


def drawer_summary(run: DrawerRun) -> str:
    """One line: settings, outcome, time, the action's jerk (in units of its caps, see
    :func:`~aicon_lite.drawer.runlog.motion_metrics`) and the share of ticks each
    sub-behaviour's path won."""
    from .drawer.aicon.behaviours import behaviour_shares  # the drawer imports MuJoCo (see drawer_scenario)

    log = run.log
    shares = ", ".join(f"{b} {v:.0%}" for b, v in behaviour_shares(log).items())
    ok = "opened" if log.success else "FAILED"
    steps = "" if run.step_adapt else ", plain steps"
    jerk = log.meta.get("motion", {}).get("jerk_action", float("nan"))
    return (f"{run.mode}, passive={list(run.passive)}{steps}, {run.perception} perception, prior σ = "
            f"{run.prior_sigma * 100:.0f} cm, pixel noise {run.pixel_std:.1f} px: {ok}, q = {log.final_q * 100:.1f} cm "
            f"at t = {log.t_end:.1f} s, action jerk {jerk:.0f} caps/s² | winning paths: {shares}")


class DrawerPanel(InterconnectionPanel):
    """:class:`InterconnectionPanel` on the drawer network.

    Toggles make the regime interconnections of the ``reduced`` ablation passive (``w_cam``:
    its regime input ``p_visible``; ``p_grasped``: its regime input ``Sigma_drawer``); then
    the steepest/sum switch, the step adaptation (off: the ``-plain`` controllers, every step
    at the cap), the perception (``segment``: the bar's visible end too; ``bearing``: the
    centroid only), and sliders for the handle prior's sigma and the detector's pixel noise.
    Every change re-runs a short MuJoCo episode and redraws the path timeline, q, trace
    Σ_drawer, p_visible and p_grasped. CSS classes: ``aicon-prior``, ``aicon-noise``,
    ``aicon-adapt``, ``aicon-perception``.
    """

    def __init__(self, condition: str = "nominal", seed: int = 0, prior_sigma: float = 0.01,
                 pixel_std: float = 0.0, time_limit: float | None = None, title: str = "",
                 perception: str = "segment"):
        import ipywidgets as W

        # the drawer imports MuJoCo (see drawer_scenario)
        from .drawer.aicon.controller import AiconController
        from .drawer.aicon.network import REDUCED, build
        from .drawer.episode import run_episode
        from .drawer.figures.runs import plot_run

        if perception not in PERCEPTIONS:
            raise ValueError(f"perception must be one of {PERCEPTIONS}, got {perception!r}")
        self.condition, self.seed = condition, seed
        self.time_limit = drawer_time_limit() if time_limit is None else time_limit

        def run_with(mode, passive, sigma, noise, adapt=True, seeing="segment"):
            sc, target = drawer_scenario(condition, sigma, noise, seeing)
            ctrl = AiconController(mode=mode, passive=passive, seed=seed, target=target, step_adapt=adapt)
            ctrl.name = "aicon" if mode == "steepest" and not passive and adapt else \
                f"aicon ({mode}, passive {list(passive)}{'' if adapt else ', plain steps'})"
            log = run_episode(ctrl, sc, seed, time_limit=self.time_limit, target=target)
            return DrawerRun(mode, tuple(passive), float(sigma), float(noise), log, bool(adapt), seeing)

        def render(res):
            fig = plot_run(res.log, title=drawer_summary(res).replace(" | ", "\n"))
            fig.set_size_inches(9, 6.5)
            return fig

        self._solve = run_with
        self.prior = W.FloatSlider(value=prior_sigma, min=0.01, max=0.12, step=0.01, description="prior σ (m):",
                                   continuous_update=False, readout_format=".2f", style={"description_width": "90px"})
        self.prior.add_class("aicon-prior")
        self.noise = W.FloatSlider(value=pixel_std, min=0.0, max=4.0, step=0.5, description="pixel noise:",
                                   continuous_update=False, readout_format=".1f", style={"description_width": "90px"})
        self.noise.add_class("aicon-noise")
        self.adapt = W.Checkbox(value=True, description="step adaptation", indent=False,
                                tooltip="off: every step at the speed cap (the authors' control law)")
        self.adapt.add_class("aicon-adapt")
        self.perception = W.ToggleButtons(options=list(PERCEPTIONS), value=perception, description="perception:",
                                          style={"button_width": "80px"},
                                          tooltips=["the centroid and the visible end of a bar cut by the image side",
                                                    "the centroid's bearing only"])
        self.perception.add_class("aicon-perception")
        super().__init__(build(), lambda mode, passive: run_with(mode, passive, self.prior.value, self.noise.value,
                                                                 self.adapt.value, self.perception.value),
                         render, drawer_summary, title=title, connections=REDUCED)
        for w in (self.prior, self.noise, self.adapt, self.perception):
            w.observe(lambda _: self.update(), names="value")
        controls = self.widget.children[-3]
        self.widget.children = self.widget.children[:-3] + (
            W.HBox([self.prior, self.noise, self.adapt]), W.HBox([self.perception]), controls) + self.widget.children[-2:]

    def static(self, mode: str = "steepest", passive: tuple = (), prior_sigma: float | None = None,
               pixel_std: float | None = None, step_adapt: bool | None = None, perception: str | None = None):
        """The same run and figure without widgets (for nbval and static exports)."""
        res = self._solve(mode, tuple(passive), self.prior.value if prior_sigma is None else prior_sigma,
                          self.noise.value if pixel_std is None else pixel_std,
                          self.adapt.value if step_adapt is None else step_adapt,
                          self.perception.value if perception is None else perception)
        print(self._summary(res))
        return self._render(res)

    def render_last(self):
        """The figure of the latest run again (no re-run): the static copy of what the panel shows."""
        if self.last is None:
            self.update()
        print(self.text)
        return self._render(self.last)


def drawer_panel(condition: str = "nominal", seed: int = 0, prior_sigma: float = 0.01, pixel_std: float = 0.0,
                 time_limit: float | None = None, title: str = "", perception: str = "segment") -> DrawerPanel:
    """Widget panel for the MuJoCo drawer: toggle the regime interconnections, steepest/sum, the step
    adaptation, the perception, prior σ, pixel noise."""
    return DrawerPanel(condition, seed, prior_sigma, pixel_std, time_limit,
                       title=title or "drawer: toggle the interconnections and the gradient, change the prior, the "
                                      "noise and the perception", perception=perception)
