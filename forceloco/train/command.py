"""`forceloco train`, generated from the TrainConfig tree: every field is a typed flag
(``--num-envs 512``, ``--env.commands.resample-s 5``, ``--env.disturbances.no-pushes``,
``--env.randomization.kp-scale 0.9 1.1``, ``--ppo.learning-rate 5e-4``), whose defaults are
those of ``--preset``, or of the run being continued with ``--resume``. tyro checks the kinds
and suggests the closest flag on a typo; the configs' own range checks run on construction.

Torch-free at import (the CLI builds its parser from this module)."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any

import tyro

from forceloco.config import changed_fields, flag_names
from forceloco.errors import UsageError
from forceloco.train.config import PRESETS, TrainConfig, config_from_dict, preset_config

#: with --resume only these may differ from the run's saved config
RESUMABLE = ("iterations", "env")
DEFAULT_PRESET = "cpu"


def flag_value(argv: Sequence[str], name: str) -> str | None:
    """The value of ``--name VALUE`` or ``--name=VALUE`` in `argv` (the last one given)."""
    value = None
    for i, arg in enumerate(argv):
        if arg == name and i + 1 < len(argv):
            value = argv[i + 1]
        elif arg.startswith(name + "="):
            value = arg.partition("=")[2]
    return value


def run_config(log_root: Path, resume: str) -> tuple[Path, TrainConfig]:
    """The run folder named by --resume and the resolved config it saved (config.json)."""
    from forceloco.train.run_folder import existing_run

    run_dir = existing_run(log_root, resume)
    saved = run_dir / "config.json"
    if not saved.is_file():
        raise UsageError(f"{run_dir} has no config.json; is it a forceloco run folder?")
    return run_dir, config_from_dict(json.loads(saved.read_text()))


def command(argv: Sequence[str]) -> Callable[..., None]:
    """The train command for this command line: its flags' defaults come from the run named by
    --resume (so a flag changes exactly what it says) or from the --preset (default cpu)."""
    resume_name, preset = flag_value(argv, "--resume"), flag_value(argv, "--preset")
    log_root = Path(flag_value(argv, "--log-root") or "logs")
    run_dir = None
    if resume_name is not None:
        if preset is not None:
            raise UsageError("--resume continues a run with its own saved config; drop --preset")
        run_dir, base = run_config(log_root, resume_name)
    else:
        base = preset_config(preset if preset in PRESETS else DEFAULT_PRESET)  # tyro names a bad one

    def train(
        config: Annotated[TrainConfig, tyro.conf.arg(name="")] = base,
        run_name: str | None = None,
        resume: str | None = None,
        log_root: Path = Path("logs"),
        progress: bool = True,
    ) -> None:
        """Train a controller (PPO + estimation loss, §III); checkpoints and logs go to
        <log-root>/<run-name>/. Every config field is a flag; --preset sets their defaults.

        Args:
            run_name: run folder name under --log-root (default <variant>_<preset>_s<seed>).
            resume: continue this run (a folder name under --log-root, or a path) from its
                newest readable checkpoint, with its saved config as the defaults; only
                --iterations (the new total) and the --env.* flags may change it.
            log_root: where run folders live.
            progress: show a progress bar (on a terminal; otherwise a line per checkpoint).
        """
        del resume  # read from the command line above, before the parser was built
        last = start(base, config, run_dir, log_root, run_name, progress)
        print(f"last checkpoint: {last}")

    return train


def start(
    base: TrainConfig,
    config: TrainConfig,
    run_dir: Path | None,
    log_root: Path,
    run_name: str | None,
    progress: bool,
) -> Path:
    """Continue `run_dir` with the changes `config` makes to its saved config `base`, or (no
    `run_dir`) start a new run of `config` under `log_root`; the last checkpoint's path."""
    from forceloco.train.run_folder import run_folder
    from forceloco.train.runner import resume, train

    if run_dir is None:
        return train(config, run_folder(log_root, run_name or default_name(config)), progress)
    if run_name is not None:
        raise UsageError("--run-name names a new run; --resume continues the one it names")
    changes: dict[str, Any] = changed_fields(base, config)
    refused = flag_names({k: v for k, v in changes.items() if k not in RESUMABLE})
    if refused:
        raise UsageError(
            f"--resume continues {run_dir} with its saved config; only --iterations and --env.* "
            f"may change, not {', '.join(refused)}"
        )
    return resume(run_dir, changes.get("iterations"), progress, changes.get("env"))


def default_name(config: TrainConfig) -> str:
    return f"{config.variant}_{config.preset}_s{config.seed}"
