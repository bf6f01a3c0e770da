"""The weight average of a run that did not average while it trained (`average_from` 0): the
mean of the acting weights of its saved checkpoints from iteration FIRST on, added to copies of
the run's last K checkpoints (each averaging FIRST up to it) in a new run folder. Averaging does
not change training, so these are the checkpoints that the same run with `average_from` FIRST
(and checkpoints every `save_interval`) would have written: their config says so, and the folder
resumes, evaluates and ships like one (its metrics and sessions are copied).

With --live instead of --first, the reverse for a run that averaged: copies of its last K
checkpoints acting with their live weights (average dropped, `average_from` 0), the checkpoints
the same run without averaging would have written.

python scripts/average_checkpoints.py logs/ours_ell_s7 logs/ours_cpu_s7 --first 2400 --last 5
python scripts/average_checkpoints.py logs/ours_cpu_s8 logs/ours_cpu_s8_live --live --last 5
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import torch

from forceloco.results import write_json
from forceloco.train import checkpoint
from forceloco.train.average import WeightAverage
from forceloco.train.config import config_from_dict


def new_run_folder(run: Path, out: Path, first: int, last: int) -> list[Path]:
    """The run's checkpoints from iteration `first` on (at least `last` of them), with its
    metrics and sessions copied to the new run folder `out`."""
    paths = [p for p in checkpoint.all_checkpoints(run) if checkpoint.iteration_of(p) >= first]
    if len(paths) < last:
        raise SystemExit(f"{run} has {len(paths)} checkpoints from iteration {first} on; {last} asked for")
    out.mkdir(parents=True, exist_ok=True)
    for name in ("metrics.csv", "sessions.csv"):
        if (run / name).is_file():
            shutil.copy(run / name, out / name)
    return paths


def average_run(run: Path, out: Path, first: int, last: int) -> list[Path]:
    """Write out/model_<iter>.pt for the run's last `last` checkpoints; returns their paths."""
    paths = new_run_folder(run, out, first, last)
    average, reference, written = WeightAverage(), None, []
    for k, path in enumerate(paths):
        ckpt = checkpoint.load(path)
        live = {n: v for n, v in ckpt["model"].items() if n.startswith("normalizers.")}
        if reference is None:
            reference = live
        elif any(not torch.equal(v, reference[n]) for n, v in live.items()):
            raise SystemExit(
                f"{path.name}: its normalizers differ from {paths[0].name}'s; start after they froze"
            )
        average.update(ckpt["model"], ckpt["iteration"])
        if k >= len(paths) - last:
            config = {**ckpt["config"], "average_from": first}
            config_from_dict(config)  # average_from must come after the freeze
            ckpt.update(average=average.state_dict(), config=config)
            written.append(out / path.name)
            checkpoint.write(written[-1], ckpt)
    write_json(out / "config.json", config)
    return written


def live_run(run: Path, out: Path, last: int) -> list[Path]:
    """Write out/model_<iter>.pt for the run's last `last` checkpoints acting with their live
    weights (no average); returns their paths."""
    written = []
    for path in new_run_folder(run, out, 0, last)[-last:]:
        ckpt = checkpoint.load(path)
        config = {**ckpt["config"], "average_from": 0}
        ckpt.update(average=None, config=config)
        written.append(out / path.name)
        checkpoint.write(written[-1], ckpt)
    write_json(out / "config.json", config)
    return written


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("run", type=Path)
    parser.add_argument("out", type=Path)
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--first", type=int, help="first iteration averaged")
    which.add_argument("--live", action="store_true", help="copies acting with their live weights")
    parser.add_argument("--last", type=int, default=5, help="checkpoints written: the run's last saved ones")
    args = parser.parse_args()
    if args.live:
        written = live_run(args.run, args.out, args.last)
    else:
        written = average_run(args.run, args.out, args.first, args.last)
    for path in written:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
