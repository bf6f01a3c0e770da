"""The `forceloco bench` command: one entry point for every benchmark (each module imported
only when it runs, so the CLI stays light)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import tyro

from forceloco.errors import MissingFileError


def bench(
    target: Annotated[
        Literal["env", "learn", "train", "precision", "deploy", "time-to-walk", "kl", "soak"],
        tyro.conf.arg(help="what to benchmark"),
    ],
    /,
    envs: int | None = None,
    steps: int | None = None,
    iterations: int = 5,
    nthread: int = 0,
    checkpoint: Path = Path("checkpoints/ours"),
    minutes: float = 30.0,
    every: float = 5.0,
    seed: int = 7,
    out: Path = Path("logs/time_to_walk"),
    label: str = "",
    env_steps: int = 10_000_000,
    backend: Literal["mujoco", "warp"] = "mujoco",
    device: str = "cpu",
    run: Path | None = None,
    json: Path | None = None,
) -> None:
    """Speed and memory benchmarks, measured side by side with a reference.

    Args:
        target: env (env step vs raw Batch.step), learn (PPO update vs rsl-rl-lib), train
            (rollout + update samples/s and their split), precision (fp32 vs bf16 loss curves),
            deploy (single-tick latency), time-to-walk (train the cpu preset for --minutes,
            then `forceloco check` every checkpoint saved along the way), kl (which
            parameter group's update makes the KL, from a training checkpoint), soak (the runtime
            in a real-time closed loop, then the env under forces up to 140 N).
        envs: parallel environments (default: env 1024, learn 4096, train 1024, precision 256).
        steps: env: timed control steps (200); learn: steps per env in the batch (24).
        iterations: train: timed iterations; precision: iterations per run.
        nthread: env: physics threads (0 = all CPUs).
        checkpoint: deploy: the checkpoint whose exported graph is timed; kl: a run folder's
            model_<iter>.pt (with optimizer state).
        minutes: time-to-walk: wall minutes of training; soak: minutes of the real-time loop.
        env_steps: soak: robot-steps of the env soak (forces up to 140 N).
        backend: env and train: physics backend (mujoco: CPU batch; warp: MuJoCo Warp).
        device: env and train with --backend warp: cpu or cuda.
        every: time-to-walk: minutes between checked checkpoints.
        seed: time-to-walk: training seed.
        out: time-to-walk: run folder of the training.
        label: time-to-walk: legend label of this measurement.
        run: time-to-walk: score this existing run folder's checkpoints (by their recorded
            training wall time) instead of training.
        json: write the figures here.
    """
    if json is not None and not json.parent.is_dir():
        raise MissingFileError(f"--json {json}: folder {json.parent} does not exist")
    if target == "soak":
        from forceloco.bench import soak

        soak.run(checkpoint, minutes, env_steps, json)
    elif target == "kl":
        from forceloco.bench import kl

        kl.run(checkpoint, json_path=json)
    elif target == "time-to-walk":
        from forceloco.bench import time_to_walk

        time_to_walk.run(minutes, every, seed, "cpu", out=out, json_path=json, label=label, existing=run)
    elif target == "env":
        from forceloco.bench import env_step

        env_step.run(envs or 1024, steps or 200, nthread, json, backend, device)
    elif target == "learn":
        from forceloco.bench import learn

        learn.run(envs or 4096, steps or 24, json)
    elif target == "train":
        from forceloco.bench import train_step

        train_step.run(envs or 1024, iterations, json_path=json, backend=backend, device=device)
    elif target == "deploy":
        from forceloco.bench import deploy as deploy_bench

        deploy_bench.run(checkpoint, steps or 2000, json)
    else:
        from forceloco.bench import precision

        png = json.with_suffix(".png") if json is not None else None
        precision.run(envs or 256, iterations, png=png, json_path=json)
