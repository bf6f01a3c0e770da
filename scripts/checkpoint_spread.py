"""How stable is a run's end? `forceloco check` and Table IV survival for the last K saved
checkpoints of a run folder, written as JSON and a Markdown table beside the shipped one.
Each checkpoint's row is written to OUT/rows/ as soon as it is measured and taken by a rerun
with the same checkpoint file and settings, so an interrupted spread continues where it stopped
(and rows can be measured one at a time while the run still trains: `--last 1`).

python scripts/checkpoint_spread.py logs/ours_cpu_s1 checkpoints/ours/spread --last 5 \
    [--survival-robots 1024] [--friction-cone {pyramidal,elliptic}]  (default: the run's own cone)
"""

from __future__ import annotations

import argparse
import functools
import json
from dataclasses import asdict
from pathlib import Path
from typing import get_args

import numpy as np

from forceloco.eval import protocols, records
from forceloco.eval.check import check
from forceloco.eval.controller import Controller
from forceloco.eval.settings import CheckSettings
from forceloco.results import write_json
from forceloco.robot import go1
from forceloco.train import checkpoint
from forceloco.train.config import config_from_dict


def last_saved(run: Path, last: int) -> list[Path]:
    """The run's last `last` checkpoints of its save schedule (every `save_interval` iterations
    and its newest), oldest first. Raises ValueError naming those the folder lacks (a run
    carried to another machine by `scripts/campaign_state.sh` keeps only its newest)."""
    found = {checkpoint.iteration_of(p): p for p in checkpoint.all_checkpoints(run)}
    newest = max(found)
    interval = config_from_dict(json.loads((run / "config.json").read_text())).save_interval
    schedule = sorted({*range(interval, newest + 1, interval), newest})[-last:]
    missing = [i for i in schedule if i not in found]
    if missing:
        present = next((k for k, i in enumerate(reversed(schedule)) if i in missing), len(schedule))
        raise ValueError(
            f"{run} lacks {len(missing)} of its last {len(schedule)} saved checkpoints "
            f"({', '.join(f'model_{i}.pt' for i in missing)}): measure the spread where the run "
            f"trained, or pass --last {present}"
        )
    return [found[i] for i in schedule]


def measure(path: Path, survival: protocols.Settings, settings: CheckSettings) -> dict:
    """`check` (`settings`) and Table IV survival (`survival`) of the checkpoint at `path`."""
    figures = check(path, settings, progress=False)
    controller = Controller.load(path)
    rates = protocols.survival(controller.variant, controller, survival)["summary"][controller.variant]
    rmse = figures["force"]["force_rmse_n"]
    return {
        "iteration": checkpoint.iteration_of(path),
        "E_vel": figures["walking"]["e_vel"],
        "falls": figures["walking"]["falls"],
        "force_rmse_worst": max(rmse.values()) if rmse else None,
        "survival": {k: rates[k] for k in ("x", "y", "z", "mean")},
    }


def spread(
    paths: list[Path], survival: protocols.Settings, settings: CheckSettings, rows_dir: Path
) -> list[dict]:
    """The `measure` row of each checkpoint in `paths`, each written to `rows_dir` as a record
    (`forceloco.eval.records`) as it is measured; a record there of the same checkpoint file
    (SHA-256) and settings is taken as it is."""
    measured_with = {"check": asdict(settings), "survival": {**asdict(survival), "progress": None}}
    return [
        records.measured(
            rows_dir / f"{path.stem}.json",
            checkpoint.source(path),
            measured_with,
            functools.partial(measure, path, survival, settings),
        )["part"]
        for path in paths
    ]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("run", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--last", type=int, default=5)
    parser.add_argument("--survival-robots", type=int, default=1024)
    parser.add_argument("--robots", type=int, default=CheckSettings.robots, help="check: walking robots")
    parser.add_argument("--seconds", type=float, default=CheckSettings.seconds, help="check: walking s")
    parser.add_argument("--force-robots", type=int, default=CheckSettings.force_robots, help="check")
    parser.add_argument("--force-seconds", type=float, default=CheckSettings.force_seconds, help="check")
    parser.add_argument("--survival-seconds", type=float, default=protocols.Settings.seconds)
    parser.add_argument(
        "--friction-cone", choices=get_args(go1.FrictionCone), default=None, help="default: the run's own"
    )
    args = parser.parse_args()
    if not checkpoint.all_checkpoints(args.run) or not (args.run / "config.json").is_file():
        parser.error(f"no model_<iter>.pt and config.json in {args.run}: give a run folder")
    try:
        paths = last_saved(args.run, args.last)
    except ValueError as error:
        parser.error(str(error))
    args.out.mkdir(parents=True, exist_ok=True)
    trained = config_from_dict(json.loads((args.run / "config.json").read_text())).env.friction_cone
    cone = args.friction_cone or trained
    settings = CheckSettings(
        robots=args.robots,
        seconds=args.seconds,
        force_robots=args.force_robots,
        force_seconds=args.force_seconds,
        friction_cone=cone,
    )
    survival = protocols.Settings(
        survival_robots=args.survival_robots,
        seconds=args.survival_seconds,
        friction_cone=cone,
        progress=False,
    )
    rows = spread(paths, survival, settings, args.out / "rows")
    summary = {
        key: {"min": float(np.min(v)), "max": float(np.max(v))}
        for key, v in (
            ("E_vel", [r["E_vel"] for r in rows]),
            ("force_rmse_worst", [r["force_rmse_worst"] for r in rows if r["force_rmse_worst"] is not None]),
            ("survival_mean", [r["survival"]["mean"] for r in rows]),
        )
        if v
    }
    data = {
        "run": str(args.run),
        "survival_robots": args.survival_robots,
        "survival_seconds": args.survival_seconds,
        "friction_cone": cone,
        "rows": rows,
        "spread": summary,
    }
    write_json(args.out / "spread.json", data)
    text = table(rows)
    (args.out / "spread.md").write_text(text)
    print(text, end="")


def table(rows: list[dict]) -> str:
    """The rows of `spread` as a Markdown table ("–" for a variant without a force estimate)."""
    lines = [
        "| iteration | E_vel | falls | worst ±30 N RMSE (N) | survival x / y / z | mean |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        s, rmse = r["survival"], r["force_rmse_worst"]
        rmse_cell = "–" if rmse is None else f"{rmse:.2f}"
        lines.append(
            f"| {r['iteration']} | {r['E_vel']:.3f} | {r['falls']} | {rmse_cell} | "
            f"{100 * s['x']:.1f} / {100 * s['y']:.1f} / {100 * s['z']:.1f} % | {100 * s['mean']:.1f} % |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
