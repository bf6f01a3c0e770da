"""fp32 vs bf16-autocast training: the same seed trained twice, loss curves side by side.

The fast path must not change what is learned: surrogate, value and estimation losses, KL and
the adaptive learning rate should follow the same curves (up to the noise of diverging
trajectories)."""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from forceloco.bench.common import report
from forceloco.eval.figures import gaussian_smooth
from forceloco.train.config import preset_config
from forceloco.train.logger import read_csv
from forceloco.train.runner import Runner

KEYS = ("loss/surrogate", "loss/value", "loss/aux", "loss/kl", "train/learning_rate", "episode/return")


def run(num_envs: int = 256, iterations: int = 40, png: Path | None = None, json_path: Path | None = None):
    curves = {}
    for bf16 in (False, True):
        cfg = preset_config("cpu", num_envs=num_envs, iterations=iterations, save_interval=10**9)
        cfg = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, bf16=bf16))
        with tempfile.TemporaryDirectory() as tmp:
            Runner(cfg, Path(tmp)).train(progress=False)
            curves["bf16" if bf16 else "fp32"] = read_csv(Path(tmp) / "metrics.csv")
    half = iterations // 2
    summary = {key: {name: float(np.nanmean(c[key][half:])) for name, c in curves.items()} for key in KEYS}
    update = {name: float(np.mean(c["perf/update_s"][1:])) for name, c in curves.items()}
    result = {
        "benchmark": "precision",
        "num_envs": num_envs,
        "iterations": iterations,
        "second_half_means": summary,
        "update_s": update,
        "curves": {name: {k: c[k] for k in (*KEYS, "iteration")} for name, c in curves.items()},
    }
    rows = [(key, f"fp32 {v['fp32']:.4g}   bf16 {v['bf16']:.4g}") for key, v in summary.items()] + [
        ("update time", f"fp32 {update['fp32']:.2f} s   bf16 {update['bf16']:.2f} s")
    ]
    if png is not None:
        _plot(curves, png)
        rows.append(("figure", str(png)))
    report(
        f"fp32 vs bf16 training ({num_envs} envs × {iterations} iterations, second-half means)",
        rows,
        result,
        json_path,
    )
    return result


def _plot(curves: dict, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(12, 6))
    for ax, key in zip(axes.flat, KEYS, strict=True):
        for i, (name, c) in enumerate(curves.items()):
            it, y = np.asarray(c["iteration"]), np.asarray(c[key])
            ax.plot(it, y, color=f"C{i}", alpha=0.25, linewidth=0.8)
            ax.plot(it, gaussian_smooth(y), color=f"C{i}", linewidth=1.6, label=name)
        ax.set_title(key, fontsize=10)
        ax.set_xlabel("iteration")
        ax.grid(alpha=0.3)
        if key == "train/learning_rate":
            ax.set_yscale("log")
    axes.flat[0].legend()
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
