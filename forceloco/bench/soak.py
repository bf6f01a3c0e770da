"""Soak benchmarks (long runs, not timed tests): the deployment runtime in a real-time 50 Hz
closed loop on the simulated Go1, and the training env under forces up to twice the trained
range. They report what a long deployment or a long training run would meet: slow ticks,
missed deadlines, NaN leaking into observations, diverged simulations."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from forceloco.bench.common import report
from forceloco.robot import go1


def closed_loop(runtime, minutes: float, command=(0.5, 0.0, 0.3)) -> dict:
    """`minutes` of real-time 50 Hz ticks: reading → runtime.step → the simulated Go1 (training
    physics) holds q_des for 20 ms. Paced like the Go1 adapter (no catch-up bursts after a
    slow tick). Tick time = the runtime's step, ms; a deadline is missed when a whole tick
    (runtime and simulation) overruns its 20 ms slot."""
    from forceloco.deploy.single_robot import SimGo1

    sim = SimGo1("training", go1.PHYSICS_DT)
    runtime.reset()
    ticks = round(minutes * 60.0 / go1.CONTROL_DT)
    step_ms = np.empty(ticks)
    missed, falls = 0, 0
    cmd = np.asarray(command, dtype=float)
    next_time = time.perf_counter()
    for k in range(ticks):
        t0 = time.perf_counter()
        out = runtime.step(sim.reading(), cmd)
        step_ms[k] = (time.perf_counter() - t0) * 1e3
        sim.tick(out.q_des)
        if sim.overturned():
            falls += 1
            sim.reset()
            runtime.reset()
        next_time += go1.CONTROL_DT
        now = time.perf_counter()
        if now > next_time:
            missed += 1
            next_time = now  # resynchronize, as the adapter does
        time.sleep(max(0.0, next_time - now))
    return {
        "ticks": ticks,
        "tick_ms_p50": float(np.percentile(step_ms, 50)),
        "tick_ms_p99": float(np.percentile(step_ms, 99)),
        "tick_ms_max": float(step_ms.max()),
        "missed_deadlines": missed,
        "falls": falls,
    }


def env_soak(env_steps: int, num_envs: int = 1024, force_max: float = 140.0, seed: int = 0) -> dict:
    """`env_steps` robot-steps of the training env (noise, pushes, randomization of the `cpu`
    preset) with forces U(0, force_max) N and uniform random actions; counts non-finite
    observation values and diverged-simulation resets."""
    import forceloco
    from forceloco.train.config import preset_config

    env_cfg = preset_config("cpu").env
    env = forceloco.make_env(
        num_envs,
        seed=seed,
        mode="train",
        commands=env_cfg.commands,
        randomization=env_cfg.randomization,
        friction_cone=env_cfg.friction_cone,
        disturbances={"force_max": force_max},
    )
    obs = env.reset()
    rng = np.random.default_rng(seed)
    steps = max(1, env_steps // num_envs)
    nan_values, diverged, terminated = 0, 0, 0
    start = time.perf_counter()
    for _ in range(steps):
        obs, _, _, info = env.step(rng.uniform(-1.0, 1.0, size=(num_envs, go1.NUM_JOINTS)))
        nan_values += sum(int((~np.isfinite(v)).sum()) for v in obs.values())
        diverged += info["diverged"]
        terminated += int(info["terminated"].sum())
    return {
        "env_steps": steps * num_envs,
        "num_envs": num_envs,
        "force_max_n": force_max,
        "non_finite_observation_values": nan_values,
        "diverged_resets": diverged,
        "terminations": terminated,
        "seconds": time.perf_counter() - start,
    }


def run(checkpoint: Path, minutes: float = 10.0, env_steps: int = 10_000_000, json_path: Path | None = None):
    """Both soaks, one after the other (never together: the closed loop is timed)."""
    from forceloco.deploy.export import runtime_for

    loop = closed_loop(runtime_for(checkpoint), minutes)
    soak = env_soak(env_steps)
    result = {"benchmark": "soak", "checkpoint": str(checkpoint), "closed_loop": loop, "env": soak}
    rows = [
        ("closed loop", f"{minutes:g} min real time, {loop['ticks']} ticks at 50 Hz"),
        (
            "runtime tick p50 / p99 / max",
            f"{loop['tick_ms_p50']:.3f} / {loop['tick_ms_p99']:.3f} / {loop['tick_ms_max']:.3f} ms",
        ),
        ("missed 50 Hz deadlines", f"{loop['missed_deadlines']} (falls {loop['falls']})"),
        ("env soak", f"{soak['env_steps']:,} env steps, forces up to {soak['force_max_n']:g} N"),
        ("non-finite observation values", f"{soak['non_finite_observation_values']}"),
        ("diverged-sim resets", f"{soak['diverged_resets']} (terminations {soak['terminations']})"),
    ]
    report("soak benchmark", rows, result, json_path)
    return result
