"""Package a finished run for committing: slim checkpoint, config, curves, training notes.

python scripts/ship_checkpoint.py logs/RUN checkpoints/ours --command "forceloco train ..." [--iteration N]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from forceloco.eval.figures import training_curves
from forceloco.train import checkpoint
from forceloco.train.logger import csv_up_to, read_csv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("dest", type=Path)
    parser.add_argument("--command", required=True, help="the exact command that trained the run")
    parser.add_argument("--machine", default="2-core x86_64 CPU, no GPU")
    parser.add_argument("--iteration", type=int, help="ship model_<N>.pt instead of the latest")
    args = parser.parse_args()

    src = checkpoint.latest(args.run) if args.iteration is None else args.run / f"model_{args.iteration}.pt"
    ckpt = checkpoint.load(src)
    args.dest.mkdir(parents=True, exist_ok=True)
    checkpoint.slim(src, args.dest / "model.pt")
    metrics = csv_up_to((args.run / "metrics.csv").read_text(), ckpt["iteration"])
    (args.dest / "metrics.csv").write_text(metrics)
    (args.dest / "config.json").write_text(json.dumps(ckpt["config"], indent=2) + "\n")
    label = ckpt["variant"]
    training_curves({label: args.dest}, args.dest / "training_curves.png", f"{label}: {args.command}")
    stats = read_csv(args.dest / "metrics.csv")
    seconds = float(np.nansum(stats["perf/collect_s"]) + np.nansum(stats["perf/update_s"]))
    cfg = ckpt["config"]
    samples = cfg["num_envs"] * cfg["steps_per_env"] * ckpt["iteration"]
    notes = [
        f"# {label} checkpoint",
        "",
        f"- command: `{args.command}`",
        f"- code: `{ckpt['code_version']}` (forceloco version + git commit it was trained on)",
        f"- iterations: {ckpt['iteration']} × {cfg['num_envs']} envs × {cfg['steps_per_env']} steps "
        f"= {samples:,} samples",
        f"- training time: {seconds / 60:.1f} min of rollout + update (sum of logged iteration times) "
        f"on {args.machine}",
        f"- final logged episode return {stats['episode/return'][-1]:.2f}, "
        f"curriculum scale {stats['curriculum/scale'][-1]:.2f}",
        "- files: `model.pt` (slim: networks and normalizers, no optimizer state), `config.json`, "
        "`metrics.csv` (every logged scalar per iteration), `training_curves.png`",
        "",
    ]
    (args.dest / "TRAINING.md").write_text("\n".join(notes))
    print(f"shipped {src} → {args.dest}")


if __name__ == "__main__":
    main()
