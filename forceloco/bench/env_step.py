"""Env step rate vs the raw `Batch.step(nstep=4)` of the same physics model, in one process."""

from __future__ import annotations

import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco.batch import Batch

import forceloco
from forceloco.bench.common import peak_rss_mib, report
from forceloco.robot import go1
from forceloco.robot.model import physics_model

WARMUP_STEPS = 20


def _raw_rate(num_envs: int, actions: np.ndarray, nthread: int) -> float:
    """Control steps/s of bare Batch.step(nstep=4, stage=VEL) driven by the same actions."""
    batch = Batch(physics_model(), num_envs, nthread, persistent=True)
    batch.reset(keyframe=0)
    ctrl = batch.bind("ctrl")
    stage = mujoco.mjtStage.mjSTAGE_VEL
    for k in range(WARMUP_STEPS):
        ctrl[:] = go1.Q_NOMINAL + go1.ACTION_SCALE * actions[k]
        batch.step(nstep=go1.SUBSTEPS, stage=stage)
    start = time.perf_counter()
    for a in actions[WARMUP_STEPS:]:
        ctrl[:] = go1.Q_NOMINAL + go1.ACTION_SCALE * a
        batch.step(nstep=go1.SUBSTEPS, stage=stage)
    elapsed = time.perf_counter() - start
    return num_envs * (len(actions) - WARMUP_STEPS) / elapsed


def _env_rate(num_envs: int, actions: np.ndarray, nthread: int) -> tuple[float, float]:
    """Control steps/s of the full training env step (obs, rewards, disturbances, resets),
    and the share of that time spent inside Batch.step (the physics of the env's own states)."""
    env = forceloco.make_env(num_envs, seed=0, mode="train", nthread=nthread)
    env.reset()
    for a in actions[:WARMUP_STEPS]:
        env.step(a)
    batch = env.backend.batch
    physics = 0.0
    step = batch.step

    def timed_step(*args, **kwargs):
        nonlocal physics
        t = time.perf_counter()
        step(*args, **kwargs)
        physics += time.perf_counter() - t

    batch.step = timed_step
    start = time.perf_counter()
    for a in actions[WARMUP_STEPS:]:
        env.step(a)
    elapsed = time.perf_counter() - start
    return num_envs * (len(actions) - WARMUP_STEPS) / elapsed, physics / elapsed


def run(num_envs: int = 1024, steps: int = 200, nthread: int = 0, json_path: Path | None = None) -> dict:
    """Measure both rates with the same pre-drawn random actions U(−1, 1); print and save.

    The raw loop never resets, so its robots fall and lie on the floor with more contacts than
    the env's (which resets them); the physics share inside the env step is the like-for-like
    figure for the env logic's cost."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(steps + WARMUP_STEPS, num_envs, go1.NUM_JOINTS))
    raw = _raw_rate(num_envs, actions, nthread)
    raw_peak = peak_rss_mib()
    env, physics_share = _env_rate(num_envs, actions, nthread)
    result = {
        "benchmark": "env_step",
        "num_envs": num_envs,
        "steps": steps,
        "raw_batch_steps_per_s": raw,
        "env_steps_per_s": env,
        "ratio_env_over_raw": env / raw,
        "physics_share_of_env_step": physics_share,
        "peak_rss_mib_after_raw": raw_peak,
        "peak_rss_mib": peak_rss_mib(),
    }
    rows = [
        ("envs × steps", f"{num_envs} × {steps}"),
        ("raw Batch.step(nstep=4)", f"{raw:,.0f} control steps/s"),
        ("forceloco env.step", f"{env:,.0f} control steps/s"),
        ("ratio env / raw", f"{env / raw:.3f}"),
        ("Batch.step share of env step", f"{physics_share:.3f} (the rest is env logic)"),
        ("peak RSS", f"{result['peak_rss_mib']:.0f} MiB (raw phase {raw_peak:.0f} MiB)"),
    ]
    report("env step benchmark", rows, result, json_path)
    return result
