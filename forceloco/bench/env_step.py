"""Env step rate vs the raw physics step of the same model (`Batch.step(nstep=4)` on the CPU
backend, 4 × `mujoco_warp.step` on the warp backend), in one process."""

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


def _raw_rate_warp(num_envs: int, actions: np.ndarray, device: str) -> float:
    """Control steps/s of bare `mujoco_warp.step` × 4 (plus the ctrl copy) on `device`."""
    from forceloco.sim.mujoco_warp import MujocoWarpBackend

    backend = MujocoWarpBackend(num_envs, device)
    wp, mjw, m, d = backend.wp, backend.mjw, backend.m, backend.d

    def step(a: np.ndarray) -> None:
        with wp.ScopedDevice(backend.device):
            d.ctrl.assign(wp.array((go1.Q_NOMINAL + go1.ACTION_SCALE * a).astype(np.float32)))
            for _ in range(go1.SUBSTEPS):
                mjw.step(m, d)
            wp.synchronize()

    for a in actions[:WARMUP_STEPS]:
        step(a)
    start = time.perf_counter()
    for a in actions[WARMUP_STEPS:]:
        step(a)
    return num_envs * (len(actions) - WARMUP_STEPS) / (time.perf_counter() - start)


def _env_rate(
    num_envs: int, actions: np.ndarray, nthread: int, backend: str = "mujoco", device: str = "cpu"
) -> tuple[float, float]:
    """Control steps/s of the full training env step (obs, rewards, disturbances, resets),
    and the share of that time spent in the backend's physics (the env's own states)."""
    env = forceloco.make_env(num_envs, seed=0, mode="train", nthread=nthread, backend=backend, device=device)
    env.reset()
    for a in actions[:WARMUP_STEPS]:
        env.step(a)
    physics = env.backend.physics_s
    start = time.perf_counter()
    for a in actions[WARMUP_STEPS:]:
        env.step(a)
    elapsed = time.perf_counter() - start
    return num_envs * (len(actions) - WARMUP_STEPS) / elapsed, (env.backend.physics_s - physics) / elapsed


def run(
    num_envs: int = 1024,
    steps: int = 200,
    nthread: int = 0,
    json_path: Path | None = None,
    backend: str = "mujoco",
    device: str = "cpu",
) -> dict:
    """Measure both rates with the same pre-drawn random actions U(−1, 1); print and save.

    The raw loop never resets, so its robots fall and lie on the floor with more contacts than
    the env's (which resets them); the physics share inside the env step is the like-for-like
    figure for the env logic's cost."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(steps + WARMUP_STEPS, num_envs, go1.NUM_JOINTS))
    raw = (
        _raw_rate(num_envs, actions, nthread)
        if backend == "mujoco"
        else _raw_rate_warp(num_envs, actions, device)
    )
    raw_peak = peak_rss_mib()
    env, physics_share = _env_rate(num_envs, actions, nthread, backend, device)
    result = {
        "benchmark": "env_step",
        "backend": backend,
        "device": device,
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
        (f"raw physics ({backend}, {device})", f"{raw:,.0f} control steps/s"),
        ("forceloco env.step", f"{env:,.0f} control steps/s"),
        ("ratio env / raw", f"{env / raw:.3f}"),
        ("physics share of env step", f"{physics_share:.3f} (the rest is env logic and copies)"),
        ("peak RSS", f"{result['peak_rss_mib']:.0f} MiB (raw phase {raw_peak:.0f} MiB)"),
    ]
    report("env step benchmark", rows, result, json_path)
    return result
