"""The `forceloco` command. Subcommands are generated from typed functions with tyro."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Literal

import tyro

from forceloco.config import ConfigError
from forceloco.render.play import play
from forceloco.render.scene import RenderError
from forceloco.train.checkpoint import CheckpointError
from forceloco.train.config import Preset, Variant


def bench(
    target: Annotated[Literal["env"], tyro.conf.arg(help="what to benchmark")],
    /,
    envs: int = 1024,
    steps: int = 200,
    nthread: int = 0,
    json: Path | None = None,
) -> None:
    """Speed and memory benchmarks, measured side by side with a reference.

    Args:
        target: "env": full env step vs raw Batch.step(nstep=4) of the same model.
        envs: number of parallel environments.
        steps: timed control steps.
        nthread: physics threads (0 = all CPUs).
        json: write the figures here.
    """
    from forceloco.bench import env_step

    if target == "env":
        env_step.run(envs, steps, nthread, json)


def train(
    variant: Variant = "ours",
    preset: Preset = "cpu",
    envs: int | None = None,
    iterations: int | None = None,
    seed: int | None = None,
    run_name: str | None = None,
    resume: str | None = None,
    log_root: Path = Path("logs"),
    progress: bool = True,
) -> None:
    """Train a controller (PPO + estimation loss); checkpoints and logs go to logs/<run>/.

    Args:
        variant: ours (estimator), dr (current obs only), ia (VAE latent), oracle (true v, ξ).
        preset: smoke (CI-sized), cpu (about an hour on 2 cores), paper (4096 × 24 × 2000).
        envs: override the preset's number of parallel environments.
        iterations: override the preset's iterations (with --resume: the new total).
        seed: override the seed.
        run_name: run folder name under --log-root (default <variant>_<preset>_s<seed>).
        resume: continue this run (a folder name under --log-root, or a path).
        log_root: where run folders live.
        progress: show a progress bar.
    """
    from forceloco.train.config import preset_config
    from forceloco.train.runner import resume as resume_run
    from forceloco.train.runner import train as train_run

    if resume is not None:
        run_dir = Path(resume) if Path(resume).is_dir() else log_root / resume
        if not run_dir.is_dir():
            raise FileNotFoundError(
                f"no run folder {run_dir} to resume; runs in {log_root}: "
                + ", ".join(sorted(p.name for p in log_root.glob("*")))
            )
        last = resume_run(run_dir, iterations, progress)
    else:
        cfg = preset_config(preset, variant=variant, num_envs=envs, iterations=iterations, seed=seed)
        run_dir = log_root / (run_name or f"{cfg.variant}_{cfg.preset}_s{cfg.seed}")
        last = train_run(cfg, run_dir, progress)
    print(f"last checkpoint: {last}")


def check(
    checkpoint: Annotated[Path, tyro.conf.arg(help="checkpoint file or run/checkpoint folder")],
    /,
    robots: int = 64,
    seconds: float = 30.0,
    force_robots: int = 16,
    seed: int = 0,
    json: Path | None = None,
) -> None:
    """Does a checkpoint walk (E_vel ≤ 0.2, no falls) and estimate force (RMSE ≤ 5 N at ±30 N)?

    Args:
        robots: robots in the walking test.
        seconds: walking test length, s.
        force_robots: robots per force condition (±30 N along x, y, z).
        seed: evaluation seed.
        json: also write the figures here.
    """
    from forceloco.eval.check import check as run

    run(checkpoint, robots, seconds, force_robots, seed=seed, json_path=json)


COMMANDS = {"play": play, "train": train, "check": check, "bench": bench}


def main(argv: list[str] | None = None) -> None:
    try:
        tyro.extras.subcommand_cli_from_dict(COMMANDS, args=argv, prog="forceloco")
    except (ValueError, ConfigError, CheckpointError, FileNotFoundError, FileExistsError, RenderError) as err:
        print(f"forceloco: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
