# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 08 · The experiments (paper figs. 5c, 5d, 6)
#
# *Paper §V-C/D.* Many trials instead of one: AICON against two planners under
# uncertainty and disturbances (figs. 5c/5d), and against its own ablations on other
# start configurations and tasks (fig. 6). All trials run in the MuJoCo drawer world
# through `aicon_lite.drawer.experiments.evaluate`, the same function as the command
# line's `python -m aicon_lite.drawer evaluate`: controllers × conditions × trials, in
# parallel processes, one JSON log per trial, a summary table with 95 % Wilson
# intervals. Trial `i` of every controller and condition uses seed `i` (paired trials).
#
# **Sizes.** Fast mode (the tests) runs 2 trials per cell, which shows the machinery and
# the direction of the effects but proves nothing (2/2 successes has a 95 % interval of
# [0.34, 1]). Full mode runs 10 per cell. A claim about a rate needs ≥ 100 per cell;
# the commands are at the end.

# %%
import matplotlib.pyplot as plt

from aicon_lite import RESULTS_DIR, fast_mode, results_dir
from aicon_lite.drawer import explain as E
from aicon_lite.drawer.experiments import ABLATION_CONDITIONS, CONDITIONS, CONTROLLER_NAMES, summary_table

FAST = fast_mode()
TRIALS = 2 if FAST else 10
PLANNERS = [c for c in ("state-space", "belief-space") if c in CONTROLLER_NAMES]
COMPARE = ["aicon", *PLANNERS]
CONDS = ["nominal", "uncertain", "heavy-disturbance"] if FAST else list(CONDITIONS)
ABLATIONS = [c for c in ("aicon", "aicon-sum", "aicon-reduced") if c in CONTROLLER_NAMES]
ABL_CONDS = ["start-up", "task-open10"] if FAST else list(ABLATION_CONDITIONS)
ABL_TRIALS = 1 if FAST else 5
INFO_CONDS = ["heavy-disturbance"] if FAST else ["uncertain", "heavy-disturbance"]
WORKERS = 1 if FAST else None  # fast: in this kernel (spawning workers costs more than it saves on 2 cores)
PRECOMPUTED = RESULTS_DIR / "drawer" / "eval"  # optional: full-size results.json written by the commands below
print("controllers:", COMPARE, "| conditions:", CONDS, "| trials:", TRIALS)
print("ablations:", ABLATIONS, "| conditions:", ABL_CONDS, "| trials:", ABL_TRIALS)


def trials(name, controllers, conditions, n):
    """Precomputed full-size results (``data/drawer/eval/NAME``) in full mode if present, else run them."""
    d = PRECOMPUTED / name
    if not FAST and (d / "results.json").exists():
        rows = E.load_results(d)
        print("loaded", len(rows), "precomputed trials from", d.relative_to(RESULTS_DIR.parent))
        return rows
    return E.run_evaluation(controllers, conditions, n, seed=0, workers=WORKERS)[0]


def print_counts(rows, controllers, conditions):
    counts = E.success_counts(rows)
    for c in controllers:
        print(f"{c:13s}", "  ".join(f"{cd} {counts.get((c, cd), (0, 0))[0]}/{counts.get((c, cd), (0, 0))[1]}"
                                    for cd in conditions))


def plot_ablation(rows, conditions, title, path_length=True, controllers=ABLATIONS, jerk="jerk_rms"):
    """Success (and its Wilson interval), jerk and optionally path length per condition and variant."""
    fig, axes = plt.subplots(1, 3 if path_length else 2, figsize=(16 if path_length else 11, 3.8))
    E.plot_success(rows, axes[0], conditions, controllers, title=title)
    E.plot_metric(rows, jerk, axes[1], conditions, controllers, title="smoothness",
                  ylabel={"jerk_rms": "jerk rms of the EE command (m/s³)",
                          "jerk_action": "jerk rms of the action (caps/s²)"}[jerk])
    if path_length:
        E.plot_metric(rows, "path_length", axes[2], conditions, controllers, ylabel="EE path length (m)",
                      title="path length")
    fig.tight_layout()
    plt.show()

# %% [markdown]
# The conditions are scenario files of the world (`data/drawer/*.json`):
#
# | condition | what changes |
# |---|---|
# | `nominal` | prior within 1 cm, no noise; cabinet pose drawn per seed (±4 cm, ±10°, axis ±5°) |
# | `uncertain` | prior off by (8, −6, 4) cm with σ = (10, 10, 5) cm, axis off by 11°; pixel, image and FT noise |
# | `light-disturbance` | at t = 2 s the cabinet moves by (2, 3) cm and 6° within 0.5 s, while the robot approaches |
# | `heavy-disturbance` | 0.5 s after the grasp the gripper is forced open and the drawer pushed shut |
#
# The planners (`aicon_lite.drawer.baselines`) read the same observation and the same
# prior and move at the same speed caps:
# **state-space** plans approach → grasp → pull once from the prior and executes it;
# **belief-space** first looks from 3 viewpoints (triangulates the handle) and makes 2
# short exploratory pulls (estimates the axis), then plans and executes. Neither
# re-plans. (Ours is the scripted equivalent of the plan a belief-space planner finds,
# not a 67-D belief-space search: planning time is not compared.)

# %% [markdown]
# ## Figs. 5c / 5d: AICON vs. the planners
#
# (Each trial is an episode of up to 30 s of simulated time, 1–6 s of CPU; the first
# one also compiles the network. Full mode spreads the trials over all cores.)

# %%
rows = trials("fig5", COMPARE, CONDS, TRIALS)

# %%
print_counts(rows, COMPARE, CONDS)

# %%
unc = [c for c in ("nominal", "uncertain") if c in CONDS]
dis = [c for c in ("nominal", "light-disturbance", "heavy-disturbance") if c in CONDS]
fig, axes = plt.subplots(1, 3, figsize=(16, 3.8))
E.plot_success(rows, axes[0], unc, COMPARE, title="fig. 5c: uncertainty")
E.plot_success(rows, axes[1], dis, COMPARE, title="fig. 5d: disturbances")
E.plot_metric(rows, "t_end", axes[2], CONDS, COMPARE, ylabel="time to open (s)", only_success=True,
              title="time of the successful trials")
fig.tight_layout()
plt.show()

# %%
print(summary_table(rows))

# %% [markdown]
# What to look for (paper §V-C): AICON keeps its success rate across the conditions;
# the **belief-space** planner copes with uncertainty (its views triangulate the handle)
# but not with the heavy disturbance (its plan does not include losing the drawer);
# the **state-space** planner fails when the prior is wrong. Compare with the counts
# printed above: with two trials per cell the bars only hint at the effects, and where
# the simulation differs from the real robot (e.g. how hard the simulated heavy
# disturbance is on a plan that simply keeps executing) they may not show at all. Run
# full mode or the commands below for numbers that count.
# Every failure carries its reason (time limit with the true `q`, a diverging
# estimator, ...) in the table above and in each trial's JSON log.
#
# ## Fig. 6: ablations on other starts and tasks
#
# `aicon-sum` descends the **sum** of all path gradients instead of the steepest;
# `aicon-reduced` makes the viewpoint interconnections **passive**: `w_cam` (its regime
# input `p_visible`) and the readers of the handle's uncertainty `Σ_drawer` (`p_grasped`,
# `Σ_kin`). Every path through these regime inputs disappears, 89 of 152: no visibility
# behaviour (b) and no view change for information (a). Of the 63 left, those with a
# gradient are approach, grasp and pull; the 21 that still pass `Σ_drawer` (into the
# joint mean, or the handle's own update) have zero gradient by construction. The
# conditions are defined in `experiments.condition`:
#
# | condition | start / task |
# |---|---|
# | `start-left`, `start-right` | the arm's first joint turned by +0.6 / -0.45 rad: handle out of view to the side |
# | `start-up` | the wrist tilted by 0.6 rad: the handle starts below the camera's view |
# | `task-open10`, `task-open30` | the goal's target is 10 cm / 30 cm instead of 20 cm |
# | `task-close` | the drawer starts open by 20 cm (the robot is told so); the goal is `q* = 0`: grasp and push it shut |
#
# In all three starts the prior is 4 cm off (std 3 cm): the handle must be seen before a
# grasp can work. Every condition draws the cabinet pose per seed over the nominal range,
# so the trials of a cell differ (with one fixed pose, 20 trials would be one trial 20 times).

# %%
abl = trials("fig6", ABLATIONS, ABL_CONDS, ABL_TRIALS)

# %%
print_counts(abl, ABLATIONS, ABL_CONDS)

# %%
plot_ablation(abl, ABL_CONDS, "fig. 6: success")

# %%
print(summary_table(abl))

# %% [markdown]
# What to look for (paper §V-D): the full system handles the variations; the **sum**
# often handles them too, but its motion is jerkier (conflicting path gradients add up
# and change with every tick: compare the jerk) and it occasionally fails; making an
# interconnection **passive** costs most where the task needs the behaviour it carried.
# Again, one trial per cell (fast mode) is a smoke test of the experiment, not a result.
#
# What our simulation shows at 20 trials per cell (`data/drawer/eval/fig6/summary.md`,
# loaded above in full mode; every cell draws the cabinet pose per seed): the full
# system succeeds in 95 % / 100 % / 100 % of the three starts and in all trials of the
# three tasks (119 of 120; start-left seed 2, which every variant with the step
# adaptation below fails, is an overconfident depth fix of the rolled camera); `sum` in 114 of 120 (95 / 80 / 100 % on
# the starts, 95–100 % on the tasks: its other failures stop the pull 2–9 cm short, where
# summed paths conflict); `reduced` in 119 of 120, with the same successes as the full
# system trial for trial (109 of the 120 trials end at the identical opening). That is the
# finding of these conditions: none of them needs information gathering. The approach
# itself moves the camera (it rides 6 cm beside the fingers and turns with the hand), the
# handle comes into view on the way, and the information paths, alive but weaker, rarely
# win (in none of the 1392 ticks logged once per second, against 6.6 % in the heavy
# disturbance; the 11 trials that end at another opening with `reduced` are start-up ones).
# The sum is *smoother* than the steepest rule here (jerk rms 8–12 against 15–18 m/s³):
# eq. 4 moves one action group per tick, so the EE command stops or restarts at the
# speed cap whenever the hand takes its turn; the sum moves both groups at once and
# changes direction gradually. The paper reports the opposite for its sum; the next
# cells show where the difference comes from, and that the paper's finding returns
# under the paper's own control law.
#
# ### Where the steepest rule's jerk comes from
#
# One nominal run of each rule, every tick logged. `jerk_sources` charges each step of
# the EE command to what caused it: the hand starting or stopping (under eq. 4 the hand
# and the EE twist are separate candidates, so the EE stands still while the hand
# moves), another path winning, or neither.

# %%
from aicon_lite.drawer.experiments import condition, run_episode
from aicon_lite.drawer.runlog import hand_moving

JERK_SEEDS = [0] if FAST else [0, 1, 2]
nominal_sc, nominal_target = condition("nominal")
jerk_runs = {(c, s): run_episode(c, nominal_sc, seed=s, target=nominal_target)
             for c in ("aicon", "aicon-sum") for s in JERK_SEEDS}

for (c, s), log in jerk_runs.items():
    j = log.jerk_sources()
    print(f"{c:10s} seed {s}: jerk rms {j['jerk_rms']:5.1f} m/s³ | hand starts/stops {j['hand_switches']:2d} "
          f"({100 * j['ticks_hand_switch']:.0f} % of ticks) carry {100 * j['share_hand_switch']:.0f} % of the "
          f"squared jerk | path switches {j['path_switches']:2d} carry {100 * j['share_path_switch']:.0f} % "
          f"| off the hand's starts/stops: {j['jerk_rms_off_hand']:4.1f} m/s³")

# %% [markdown]
# The EE command's speed over the run, with the ticks in which the hand moves (at 10 % of
# its rate cap or more, as `jerk_sources` counts it) shaded:

# %%
fig, axes = plt.subplots(2, 2, figsize=(12, 5), sharey=True, gridspec_kw={"width_ratios": [2, 1]})
first_hand = None
for row, c in zip(axes, ("aicon", "aicon-sum")):
    log = jerk_runs[(c, JERK_SEEDS[0])]
    t, moving = log.column("t"), hand_moving(log.column("a_hand"))
    speed = [sum(x * x for x in tk["a_ee"][:3]) ** 0.5 for tk in log.ticks]
    first_hand = t[moving.argmax()] if first_hand is None else first_hand  # zoom on aicon's first hand move
    for ax in row:
        ax.plot(t, speed, lw=1.0, color="tab:blue", marker="." if ax is row[1] else None, ms=3)
        ax.fill_between(t, 0, 0.065, where=moving, color="tab:orange", alpha=0.3, step="mid", label="hand moves")
    row[0].set_ylabel("EE command (m/s)")
    row[0].set_title(f"{c}, nominal seed {JERK_SEEDS[0]}", fontsize=10)
    row[1].set_title("zoom: the grasp", fontsize=10)
    row[1].legend(loc="lower right", fontsize=8)
for ax in axes[:, 1]:
    ax.set_xlim(first_hand - 0.4, first_hand + 1.6)
for ax in axes[1]:
    ax.set_xlabel("time (s)")
fig.tight_layout()
plt.show()

# %% [markdown]
# Under the steepest rule the hand and the EE take turns near the grasp: each turn stops
# the EE command from the speed cap (0.06 m/s) to zero in one 40 ms tick and restarts it,
# and those few ticks carry most of the squared jerk. The sum moves the hand while the
# EE keeps going (its hand command chatters at a low rate during the approach, below the
# 10 % that counts as moving). A conflict of path gradients, the paper's reason for a
# jerky sum, would show as direction changes of the sum's command off those turns.
#
# Every trial logs the breakdown (the summary tables' columns "jerk² at hand
# starts/stops", "jerk² at path switches" and "jerk rms off hand starts/stops"). Over the
# committed results: the hand's starts and stops carry 51–68 % of the steepest rule's
# squared jerk in every cell of figs. 5, 6 and fig6-info (under 4 % of the sum's, 40 % in
# task-close), path switches another 1–24 % (the sum, descending one function, has none).
# Off the hand's starts and stops the two rules are close: 9.5–12.8 against
# 8.4–11.3 m/s³, the steepest rule lower in 148 of the 320 paired trials. So here the sum
# is smoother because eq. 4 makes the hand and the EE take turns and switches paths at
# the speed cap; its own conflicting gradients do not make it jerky.
#
# ### Without the step adaptation: the paper's control law
#
# That sum is smooth because of a piece of ours. Eq. 3 runs at the speed cap, and our
# controller halves the step of an action part (linear, angular, hand) whenever the
# same path reverses its direction (`controller.step_scale`, the rule of Rprop); the
# authors' code moves at constant speed. For the sum, which descends one function, every
# reversal counts. Its hand gradient is a sum of many small terms of changing sign, so
# at the cap the hand would chatter open and shut at full rate; the adaptation shrinks
# those steps, down to as little as 1/32. The `-plain` controllers (`aicon-plain`, `aicon-sum-plain`) leave
# the adaptation out, everything else equal. One nominal run of each, and of each rule
# with the adaptation, as above:

# %%
PLAIN = ["aicon-plain", "aicon-sum-plain"]
plain_runs = {c: run_episode(c, nominal_sc, seed=JERK_SEEDS[0], target=nominal_target) for c in PLAIN}
step_runs = {c: jerk_runs[(c, JERK_SEEDS[0])] for c in ("aicon", "aicon-sum")} | plain_runs
for c, log in step_runs.items():
    m = log.meta["motion"]
    print(f"{c:16s} {'opened' if log.success else 'FAILED'} in {log.t_end:4.1f} s | jerk rms: EE "
          f"{m['jerk_rms']:5.1f} m/s³, rotation {m['jerk_rms_ang']:5.1f} rad/s³, hand {m['jerk_rms_hand']:6.0f} /s³ "
          f"| whole action {m['jerk_action']:5.0f} caps/s²")

# %% [markdown]
# The hand command of the four runs (1/s; the cap is 2/s):

# %%
fig, axes = plt.subplots(2, 2, figsize=(12, 4.5), sharex=True, sharey=True)
for ax, (c, log) in zip(axes.T.ravel(), step_runs.items()):
    ax.plot(log.column("t"), log.column("a_hand"), lw=0.6, color="tab:purple")
    ax.set_title(f"{c}: hand jerk rms {log.meta['motion']['jerk_rms_hand']:.0f} /s³", fontsize=10)
for ax in axes[:, 0]:
    ax.set_ylabel("a_hand (1/s)")
for ax in axes[1]:
    ax.set_xlabel("time (s)")
fig.tight_layout()
plt.show()

# %% [markdown]
# The same ablation conditions (20 trials per cell) and the nominal, uncertain and
# heavy-disturbance conditions (100 trials per cell), run with both plain
# controllers: the committed results of
# `evaluate --controllers aicon-plain aicon-sum-plain ...` (commands at the end). The
# jerk here is that of the whole action, each part in units of its cap (linear / 0.06 m/s,
# angular / 0.15 rad/s, hand / 2 /s), so that a chattering hand or wrist counts:

# %%
plain_rows = E.load_results(results_dir("drawer", "eval", "fig6-plain")) + E.load_results(results_dir("drawer", "eval", "fig6-plain-info"))
PLAIN_CONDS = [*ABLATION_CONDITIONS, "nominal", "uncertain", "heavy-disturbance"]
print_counts(plain_rows, PLAIN, PLAIN_CONDS)
plot_ablation(plain_rows, PLAIN_CONDS, "without the step adaptation: success", path_length=False,
              controllers=PLAIN, jerk="jerk_action")

# %%
print(summary_table(plain_rows))

# %% [markdown]
# Without the adaptation the sum is the jerkier rule again, in the hand and the wrist
# rather than in the EE's travel. Its whole action's jerk is higher in every one of the
# 420 paired trials (2208–2936 against 1216–2033 caps/s² per cell): its hand chatters
# (hand jerk 2838–3719 against 406–565 /s³, higher in every pair) and so does its wrist
# (rotation jerk higher in 392 of the 420 pairs). The EE's linear jerk is not
# consistently higher (36–56 against 34–43 m/s³ per cell; higher in 157 of the 420
# pairs: 68 of the 120 start and task pairs, 89 of the 300 others). The paper says only
# "unstable, jerky behavior", not of which part. And the sum fails more: 112 against
# 120 of the 120 start and task trials (start-right 60 %), 288 against 294 of the 300
# nominal, uncertain and heavy-disturbance trials (heavy 89 % against 95 %).
#
# The adaptation earns its place in the main controller on its own: it makes both
# rules' actions smoother, the steepest rule's 3–5 times (402–515 caps/s² per cell),
# the sum's about 10 times (220–301), and the steepest rule stalls less (the opening
# still 0 at the time limit in 1 against 3 of the 420 trials: nominal seed 61 ends at
# the grasp pose with the hand stopped half closed, the EE dithering around the pose;
# start-left seed 2 goes the other way). Success is otherwise about even (on matched
# trials 6 failures only without the adaptation, 3 only with it). The sum's jerk was
# the chatter of reversals, which the adaptation damps, while most of the steepest
# rule's is the hand and the EE taking turns, which it cannot. So the paper's jerky sum
# is consistent with what summing does here at constant speed; with a step that shrinks
# on reversals the sum is the smoother rule (lower action jerk in 315 of the 320 paired
# trials of fig. 6 and fig6-info) and still fails more.

# %% [markdown]
# ## Ablations where information is needed
#
# The heavy disturbance of fig. 5 is such a task: the drawer is taken out of the hand,
# the handle belief and `q` become uncertain, the robot must find the handle again by
# looking (visibility, view change) and detect the grasp anew. Here the ablations part:

# %%
info = trials("fig6-info", ABLATIONS, INFO_CONDS, ABL_TRIALS)

# %%
print_counts(info, ABLATIONS, INFO_CONDS)

# %%
plot_ablation(info, INFO_CONDS, "ablations where information is needed: success", path_length=False)

# %% [markdown]
# At 100 trials per cell (`data/drawer/eval/fig6-info/summary.md`): under uncertainty all
# three variants succeed (100 / 100 / 100 %); under the heavy disturbance the full system
# succeeds in 98 %, `reduced` in 59 % and `sum` in 51 %. `reduced` has no path that looks
# for the handle: it re-grasps on the stale belief and its failures end with the opening
# estimate at 0.19 m and the true one at 0.14 m on average. `sum` blends looking with
# re-grasping: it re-grasps before the handle is re-localised, and ends with the
# estimate at 0.20 m but the drawer at 0.17 m. This is the paper's fig. 6 finding (making
# the interconnections passive "results in sharp performance drops, particularly in
# tasks requiring view-point adjustment or grasping"; the sum "occasionally" fails), in
# the one condition of ours that needs the viewpoint interconnections.
#
# ## Full-size results
#
# A rate worth quoting (≥ 100 trials per condition, baselines and
# ablations as the paper reports) needs the full counts. These commands write
# `results.json`, `summary.md` and the library's own `fig5cd.png` / `fig6.png`; with
# `--out data/drawer/eval/fig5`, `.../fig6` and `.../fig6-info` this notebook loads them in full mode
# instead of re-running (only `results.json` is read; the per-trial logs in `trials/`
# need not be kept):
#
#     python -m aicon_lite.drawer evaluate --controllers aicon state-space belief-space \
#         --conditions nominal uncertain light-disturbance heavy-disturbance \
#         --trials 100 --seed 0 --log-every 25 --out data/drawer/eval/fig5
#     python -m aicon_lite.drawer evaluate --controllers aicon aicon-sum aicon-reduced \
#         --conditions start-left start-right start-up task-open10 task-open30 task-close \
#         --trials 20 --seed 0 --log-every 25 --out data/drawer/eval/fig6
#     python -m aicon_lite.drawer evaluate --controllers aicon aicon-sum aicon-reduced \
#         --conditions uncertain heavy-disturbance \
#         --trials 100 --seed 0 --log-every 25 --out data/drawer/eval/fig6-info
#     python -m aicon_lite.drawer evaluate --controllers aicon-plain aicon-sum-plain \
#         --conditions start-left start-right start-up task-open10 task-open30 task-close \
#         --trials 20 --seed 0 --log-every 25 --out data/drawer/eval/fig6-plain
#     python -m aicon_lite.drawer evaluate --controllers aicon-plain aicon-sum-plain \
#         --conditions nominal uncertain heavy-disturbance \
#         --trials 100 --seed 0 --log-every 25 --out data/drawer/eval/fig6-plain-info
#
# A trial takes 1–6 s of CPU (a failing one runs to the 30 s time limit), so the first
# command is about 1200 trials ≈ 30–60 min on 2 cores.
