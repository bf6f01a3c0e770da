"""Time to walk: train a preset for M minutes of training wall time, saving a checkpoint every
few minutes, then score each saved checkpoint with `forceloco check` (E_vel, falls, worst
±30 N force RMSE). The checks run after the training budget so that they take no CPU time from it;
each row is written to the JSON as soon as it is measured. Or score an existing run folder:
its checkpoints record their training wall time (`wall_s`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from forceloco.bench.common import machine
from forceloco.errors import UsageError
from forceloco.results import write_json
from forceloco.train import checkpoint
from forceloco.train.config import config_from_dict, preset_config
from forceloco.train.runner import Runner, newest_valid


def train_for(minutes: float, every: float, run_dir: Path, preset: str, seed: int) -> list[dict]:
    """Train until `minutes` of training time (collect + update, the `wall_s` its checkpoints
    record; env construction and saves excluded) have passed; save a checkpoint at the first
    iteration boundary past each multiple of `every` minutes and at the end; return (minutes,
    iteration, samples, path) of each saved checkpoint. A run folder that already holds
    checkpoints of this benchmark is continued from its newest one (bit for bit), its clock
    from the training time that checkpoint recorded."""
    if run_dir.exists() and any(run_dir.glob("model_*.pt")):
        ckpt = newest_valid(run_dir)
        runner = Runner(config_from_dict(ckpt["config"]), run_dir)
        runner.restore(ckpt)
    else:
        runner = Runner(preset_config(preset, seed=seed, iterations=10**9, save_interval=10**9), run_dir)
    logger = runner.open_logger()
    saved = []
    mark = _next_mark(runner.wall_s / 60.0, every)
    try:
        while runner.wall_s / 60.0 < minutes:
            runner.iterate(logger)
            elapsed = runner.wall_s / 60.0
            if mark <= elapsed < minutes:
                saved.append(_saved(runner))
                mark = _next_mark(elapsed, every)
            print(f"\r{elapsed:6.1f} min, iteration {runner.iteration}", end="", flush=True)
    finally:
        logger.close()
    saved.append(_saved(runner))
    print()
    return saved


def _next_mark(elapsed: float, every: float) -> float:
    """The first multiple of `every` after `elapsed` (both in minutes)."""
    return (math.floor(elapsed / every + 1e-9) + 1) * every


def from_run(run_dir: Path, minutes: float, every: float) -> list[dict]:
    """For each multiple of `every` up to `minutes`: the first checkpoint of `run_dir` that
    had trained that long (by its recorded training wall time), each checkpoint once."""
    found = []
    for path in checkpoint.all_checkpoints(run_dir):
        ckpt = checkpoint.load(path)
        if "wall_s" not in ckpt:
            raise checkpoint.CheckpointError(f"{path} records no training wall time (wall_s)")
        found.append(
            {
                "wall_min": ckpt["wall_s"] / 60.0,
                "iteration": ckpt["iteration"],
                "samples": ckpt["samples"],
                "checkpoint": str(path),
            }
        )
    picked: list[dict] = []  # oldest first, so by training time too (it only grows)
    for k in range(1, math.floor(minutes / every + 1e-9) + 1):
        first = next((row for row in found if row["wall_min"] >= k * every - 1e-9), None)
        if first is not None and (not picked or first is not picked[-1]):
            picked.append(first)
    if not picked:
        raise UsageError(f"{run_dir} has no checkpoint with {every:g} minutes of training")
    return [{"minutes": round(row.pop("wall_min"), 2), **row} for row in picked]


def _saved(runner: Runner) -> dict:
    path = runner.save()
    return {
        "minutes": round(runner.wall_s / 60.0, 2),
        "iteration": runner.iteration,
        "samples": runner.samples,
        "checkpoint": str(path),
    }


def run(
    minutes: float = 30.0,
    every: float = 5.0,
    seed: int = 7,
    preset: str = "cpu",
    robots: int = 64,
    seconds: float = 30.0,
    force_robots: int = 16,
    out: Path = Path("logs/time_to_walk"),
    json_path: Path | None = None,
    label: str = "",
    existing: Path | None = None,
) -> dict:
    """Train `minutes` (or take the checkpoints of the `existing` run folder), check every
    saved checkpoint; JSON rows and a plot of E_vel."""
    from forceloco.eval.check import check
    from forceloco.eval.settings import CheckSettings

    json_path = json_path or (existing or out) / "time_to_walk.json"
    json_path.parent.mkdir(parents=True, exist_ok=True)  # fails now, not after the training
    if existing is None:
        train_for(minutes, every, out, preset, seed)
        existing = out
    saved = from_run(existing, minutes, every)
    cfg = checkpoint.load(saved[-1]["checkpoint"])["config"]
    preset, seed = cfg["preset"], cfg["seed"]
    result = {
        "benchmark": "time_to_walk",
        "label": label,
        "preset": preset,
        "seed": seed,
        "minutes": minutes,
        "check": {"robots": robots, "seconds": seconds, "force_robots": force_robots},
        "machine": machine(),
        "rows": [],
    }
    done = {}
    if json_path.is_file():  # a continued measurement keeps the rows already checked
        done = {r["iteration"]: r for r in json.loads(json_path.read_text()).get("rows", [])}
    settings = CheckSettings(robots=robots, seconds=seconds, force_robots=force_robots)
    for row in saved:
        if row["iteration"] in done:
            result["rows"].append(done[row["iteration"]])
            continue
        figures = check(Path(row["checkpoint"]), settings, progress=False)
        rmse = figures["force"]["force_rmse_n"]
        result["rows"].append(
            {
                **{k: row[k] for k in ("minutes", "iteration", "samples")},
                "E_vel": round(figures["walking"]["e_vel"], 4),
                "falls": figures["walking"]["falls"],
                "force_rmse_worst": None if not rmse else round(max(rmse.values()), 3),
            }
        )
        write_json(json_path, result)
    plot([json_path], json_path.with_suffix(".png"))
    print(f"wrote {json_path} and {json_path.with_suffix('.png')}")
    return result


def plot(paths: list[Path], out: Path) -> Path:
    """E_vel against wall minutes for one or more time-to-walk JSON files (one line each)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    for path in paths:
        data = json.loads(Path(path).read_text())
        rows = data["rows"]
        label = data.get("label") or Path(path).stem
        ax.plot([r["minutes"] for r in rows], [r["E_vel"] for r in rows], "o-", label=label)
    ax.axhline(0.2, color="grey", ls="--", lw=0.8)
    ax.axhline(0.1, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("wall time (min), 2 threads")
    ax.set_ylabel("E_vel (forceloco check)")
    ax.set_ylim(0, 0.8)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
