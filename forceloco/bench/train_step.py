"""End-to-end training throughput: samples/s of full iterations (rollout + update), and the
split between collecting and learning."""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from forceloco.bench.common import peak_rss_mib, report
from forceloco.train.config import preset_config
from forceloco.train.logger import read_csv
from forceloco.train.runner import Runner


def run(
    num_envs: int = 1024,
    iterations: int = 5,
    bf16: bool = True,
    json_path: Path | None = None,
    backend: str = "mujoco",
    device: str = "cpu",
) -> dict:
    """Train `iterations` (+1 warm-up) Ours iterations in a scratch folder and time them."""
    env = {"backend": backend, "device": device}
    if backend == "warp":  # per-world condim and friction cone do not exist in MuJoCo Warp
        env["randomization"] = {"menagerie_share": 0.0}
    cfg = preset_config("cpu", num_envs=num_envs, iterations=iterations + 1, save_interval=10**9, env=env)
    cfg = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, bf16=bf16))
    with tempfile.TemporaryDirectory() as tmp:
        Runner(cfg, Path(tmp)).train(progress=False)
        stats = read_csv(Path(tmp) / "metrics.csv")
    collect = float(np.mean(stats["perf/collect_s"][1:]))
    physics = float(np.mean(stats["perf/physics_s"][1:]))
    update = float(np.mean(stats["perf/update_s"][1:]))
    samples = num_envs * cfg.steps_per_env
    result = {
        "benchmark": "train_iteration",
        "backend": backend,
        "device": device,
        "num_envs": num_envs,
        "steps_per_env": cfg.steps_per_env,
        "bf16": bf16,
        "collect_s": collect,
        "physics_s": physics,
        "collect_overhead_over_physics": (collect - physics) / physics,
        "update_s": update,
        "samples_per_s": samples / (collect + update),
        "collect_share": collect / (collect + update),
        "peak_rss_mib": peak_rss_mib(),
    }
    rows = [
        ("iteration", f"{num_envs} envs × {cfg.steps_per_env} steps, mean of {iterations} after warm-up"),
        ("rollout (env + policy)", f"{collect:.2f} s ({collect / (collect + update):.0%})"),
        ("  of it Batch.step physics", f"{physics:.2f} s"),
        (
            "  rollout − physics",
            f"{collect - physics:.2f} s = {(collect - physics) / physics:.0%} of physics",
        ),
        ("PPO update" + (" (bf16)" if bf16 else " (fp32)"), f"{update:.2f} s"),
        ("end to end", f"{result['samples_per_s']:,.0f} samples/s"),
        ("peak RSS", f"{result['peak_rss_mib']:.0f} MiB"),
    ]
    report("training iteration benchmark", rows, result, json_path)
    return result
