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
    target: Annotated[Literal["env", "learn", "train", "precision"], tyro.conf.arg(help="what to benchmark")],
    /,
    envs: int | None = None,
    steps: int | None = None,
    iterations: int = 5,
    nthread: int = 0,
    json: Path | None = None,
) -> None:
    """Speed and memory benchmarks, measured side by side with a reference.

    Args:
        target: env (env step vs raw Batch.step), learn (PPO update vs rsl-rl-lib), train
            (rollout + update samples/s and their split), precision (fp32 vs bf16 loss curves).
        envs: parallel environments (default: env 1024, learn 4096, train 1024, precision 256).
        steps: env: timed control steps (200); learn: steps per env in the batch (24).
        iterations: train: timed iterations; precision: iterations per run.
        nthread: env: physics threads (0 = all CPUs).
        json: write the figures here.
    """
    if target == "env":
        from forceloco.bench import env_step

        env_step.run(envs or 1024, steps or 200, nthread, json)
    elif target == "learn":
        from forceloco.bench import learn

        learn.run(envs or 4096, steps or 24, json)
    elif target == "train":
        from forceloco.bench import train_step

        train_step.run(envs or 1024, iterations, json_path=json)
    else:
        from forceloco.bench import precision

        png = json.with_suffix(".png") if json is not None else None
        precision.run(envs or 256, iterations, png=png, json_path=json)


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


def curves(
    runs: Annotated[list[str], tyro.conf.arg(help="run folders, optionally LABEL=PATH")],
    /,
    out: Path = Path("training_curves.png"),
    title: str = "",
) -> None:
    """Plot training curves of runs (raw light, Gaussian-smoothed σ = 3 samples solid)."""
    from forceloco.eval.figures import training_curves

    parsed = dict(r.split("=", 1) if "=" in r else (Path(r).name, r) for r in runs)
    for label, path in parsed.items():
        if not (Path(path) / "metrics.csv").is_file() and not Path(path).is_file():
            raise FileNotFoundError(f"{path} holds no metrics.csv (run {label!r})")
    print(f"wrote {training_curves({k: Path(v) for k, v in parsed.items()}, out, title)}")


Protocol = Literal["force", "tracking", "survival", "transient", "payload", "pulls", "payload-walk", "all"]


def evaluate(
    checkpoint: Annotated[
        list[str],
        tyro.conf.UseAppendAction,
        tyro.conf.arg(help="METHOD=PATH (repeat the flag), method one of ours, dr, ia, oracle"),
    ],
    protocol: list[Protocol] = ["all"],  # noqa: B006 (tyro reads the default)
    robots: int = 8,
    survival_robots: int = 32,
    seconds: float = 30.0,
    seed: int = 0,
    out: Path = Path("out/eval"),
    resume: bool = False,
    progress: bool = True,
) -> None:
    """Run the paper's protocols (SPEC §6) and write metrics.csv/json, figures and report.md.

    Args:
        checkpoint: one or more METHOD=PATH (file or run folder).
        protocol: which protocols (all = every one).
        robots: robots per sweep condition (paper: 4096).
        survival_robots: robots per survival case (paper: 1024).
        seconds: rollout length of the sweeps and survival test, s.
        seed: evaluation seed.
        out: output folder.
        resume: skip protocols whose results are already in --out.
        progress: show progress bars.
    """
    from forceloco.eval.evaluate import ORDER, parse_checkpoints
    from forceloco.eval.evaluate import evaluate as run
    from forceloco.eval.protocols import Settings

    names = list(ORDER) if "all" in protocol else list(protocol)
    settings = Settings(
        robots=robots, survival_robots=survival_robots, seconds=seconds, seed=seed, progress=progress
    )
    run(parse_checkpoints(checkpoint), names, settings, out, resume)
    print(f"wrote {out / 'report.md'}")


COMMANDS = {
    "play": play,
    "train": train,
    "check": check,
    "evaluate": evaluate,
    "curves": curves,
    "bench": bench,
}


def main(argv: list[str] | None = None) -> None:
    try:
        tyro.extras.subcommand_cli_from_dict(COMMANDS, args=argv, prog="forceloco")
    except (ValueError, ConfigError, CheckpointError, FileNotFoundError, FileExistsError, RenderError) as err:
        print(f"forceloco: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
