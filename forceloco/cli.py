"""The `forceloco` command. Subcommands are generated from typed functions with tyro."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Literal

import tyro

from forceloco.config import ConfigError
from forceloco.render.play import play
from forceloco.render.scene import RenderError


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


COMMANDS = {"play": play, "bench": bench}


def main(argv: list[str] | None = None) -> None:
    try:
        tyro.extras.subcommand_cli_from_dict(COMMANDS, args=argv, prog="forceloco")
    except (ValueError, ConfigError, FileNotFoundError, RenderError) as err:
        print(f"forceloco: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
