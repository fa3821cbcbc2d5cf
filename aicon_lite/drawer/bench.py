"""Speed of the drawer world and of the AICON tick (targets: a control step with camera <= 10 ms,
>= 5x real time).

World (:func:`bench`), each measured over a warm run:

* raw physics: ``mj_step`` calls per second (dt = 2 ms);
* control steps per second *with* the in-hand camera rendered and the handle
  detector run (one ``DrawerEnv.step``), and without rendering;
* the real-time factor: simulated seconds per wall-clock second, with sensing.

AICON (:func:`bench_aicon`): ms per network tick (estimation + all path gradients +
selection, one compiled call) on recorded observations, ms per controller step, and the
closed loop's real-time factor.

Speed is reported here, never asserted in tests.
"""
from __future__ import annotations

import os
import time

import jax
import mujoco
import numpy as np

import jax.numpy as jnp

from .aicon.adapters import sensed_from_obs
from .aicon.controller import AiconController, prior_belief
from .conditions import condition_scenario
from .env import DrawerEnv
from .scenario import Scenario


def _twist(k: int) -> np.ndarray:
    """A gentle, varied motion so that IK and rendering do real work."""
    s = 0.05 * np.sin(0.2 * k)
    return np.array([0.0, s, 0.5 * s, 0.0, 0.0, 0.3 * s])


def bench(n_control: int = 250, n_physics: int = 5000, scenario: Scenario | None = None) -> dict:
    sc = scenario or Scenario()
    out = {"scenario": sc.name, "camera": f"{sc.camera_width}x{sc.camera_height}",
           "mujoco": mujoco.__version__, "gl": os.environ.get("MUJOCO_GL", "")}
    env = DrawerEnv(sc, render=True)
    env.reset(0)
    m, d = env.model, env.data
    for _ in range(200):
        mujoco.mj_step(m, d)
    t = time.perf_counter()
    for _ in range(n_physics):
        mujoco.mj_step(m, d)
    out["physics_steps_per_s"] = n_physics / (time.perf_counter() - t)
    for render in (True, False):
        e = env if render else DrawerEnv(sc, render=False)
        e.reset(0)
        for k in range(10):
            e.step(_twist(k), 0.0)
        t = time.perf_counter()
        for k in range(n_control):
            e.step(_twist(k), 0.0)
        wall = time.perf_counter() - t
        key = "with_camera" if render else "no_camera"
        out[f"control_steps_per_s_{key}"] = n_control / wall
        out[f"ms_per_control_step_{key}"] = 1e3 * wall / n_control
        out[f"real_time_factor_{key}"] = n_control * e.dt / wall
        if not render:
            e.close()
    r = env._renderer
    t = time.perf_counter()
    for _ in range(100):
        r.render(d)
    out["ms_per_camera_frame"] = 1e3 * (time.perf_counter() - t) / 100
    env.close()
    out["control_hz"] = 1.0 / env.dt
    out["substeps"] = env.n_substeps
    return out


def format_bench(r: dict) -> str:
    lines = [f"drawer world bench  (mujoco {r['mujoco']}, MUJOCO_GL={r['gl']}, camera {r['camera']}, "
             f"{r['control_hz']:.0f} Hz control, {r['substeps']} substeps of 2 ms)"]
    lines.append(f"  physics           {r['physics_steps_per_s']:10.0f} mj_step/s")
    lines.append(f"  camera frame      {r['ms_per_camera_frame']:10.2f} ms")
    for key in ("with_camera", "no_camera"):
        lines.append(f"  control step {key.replace('_', ' '):<11s} {r[f'ms_per_control_step_{key}']:6.2f} ms"
                     f"  = {r[f'control_steps_per_s_{key}']:7.0f} steps/s"
                     f"  = {r[f'real_time_factor_{key}']:5.1f}x real time")
    ok = r["ms_per_control_step_with_camera"] <= 10 and r["real_time_factor_with_camera"] >= 5
    lines.append(f"  targets (<= 10 ms/step with camera, >= 5x real time): {'met' if ok else 'NOT met'}")
    return "\n".join(lines)


def bench_aicon(ticks: int = 200, seed: int = 0, repeats: int = 5) -> dict:
    """ms per AICON control tick, with and without the world, next to one plain gradient.

    * ``ms_network_tick``: the compiled control tick alone (estimation, every path gradient,
      selection, eq. 3 and the checks: one call), on the observations of a recorded run,
      median over ``repeats`` passes (a shared 2-core machine makes single means jump);
    * ``ms_controller_step``: the controller's whole step in the closed loop (the observation
      adapter, the call, the transfer of its small report);
    * ``ms_total_gradient``: the baseline, ``jax.grad`` of the unrolled goal w.r.t. the action
      (the one gradient the sum ablation needs, without any path split);
    * ``ms_world_step_with_camera`` and the closed loop's real-time factor.
    """
    sc = condition_scenario("nominal")
    env = DrawerEnv(sc, seed=seed)
    obs, info = env.reset(seed, sc)
    ctrl = AiconController()
    ctrl.reset(obs, prior_belief(env.scenario, info))
    ctrl.step(obs)  # compile (or load from the persistent cache)
    sensed, t_world, t_ctrl = [], 0.0, 0.0
    for _ in range(ticks):
        sensed.append(sensed_from_obs(obs, ctrl.R0, ctrl.calib, ctrl.target, ctrl.f_rest))
        t0 = time.perf_counter()
        d = ctrl.step(obs)
        t1 = time.perf_counter()
        obs, info = env.step(d.a_ee, d.a_hand)
        t_ctrl += t1 - t0
        t_world += time.perf_counter() - t1
    env.close()
    dec, state, action, key, steps = ctrl.d, ctrl.state, ctrl.action, ctrl.key, ctrl.steps

    def one_pass(f) -> float:
        t0 = time.perf_counter()
        for s in sensed:
            jax.block_until_ready(f(s))
        return time.perf_counter() - t0

    tick = lambda s: dec.step(state, action, s, ctrl.toggles, True, key, steps)[4]["a"]  # noqa: E731
    net = dec.net
    grad = jax.jit(jax.grad(lambda a, st, s: net.unrolled_goal(a, st, s)))
    zero = {k: jnp.zeros_like(v) for k, v in action.items()}
    total = lambda s: grad(zero, state, s)  # noqa: E731
    total(sensed[0])
    reps = [one_pass(tick) for _ in range(repeats)]
    base = [one_pass(total) for _ in range(repeats)]
    return {"paths": len(net.paths), "ticks": ticks, "ms_network_tick": 1e3 * float(np.median(reps)) / ticks,
            "ms_network_tick_min": 1e3 * min(reps) / ticks, "ms_total_gradient": 1e3 * float(np.median(base)) / ticks,
            "ms_controller_step": 1e3 * t_ctrl / ticks, "ms_world_step_with_camera": 1e3 * t_world / ticks,
            "real_time_factor": env.dt * ticks / (t_ctrl + t_world)}
