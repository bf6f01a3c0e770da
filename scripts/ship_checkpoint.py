"""Package a finished run for committing: slim checkpoint, config, curves, training notes.
Shipping another model to a folder removes what was made from the one before (its acceptance/).

python scripts/ship_checkpoint.py logs/RUN checkpoints/ours --command "forceloco train ..." [--iteration N]
"""

from __future__ import annotations

import argparse
import filecmp
import shutil
import tempfile
import textwrap
from pathlib import Path

import numpy as np

from forceloco.eval.figures import training_curves
from forceloco.results import write_json
from forceloco.train import checkpoint
from forceloco.train.logger import csv_up_to, read_csv, time_spent
from forceloco.train.run_folder import SESSIONS_FILE, machine_of, machines, precision_of, read_sessions


def lineage(ckpt: dict, run: Path) -> list[tuple[dict, int, str]]:
    """(config, last iteration, metrics.csv rows up to it) of each run in the chain that
    `ckpt` of `run` ends, oldest first; a run started with --init-from continues the run of
    that checkpoint from its iteration on."""
    cfg, last = ckpt["config"], ckpt["iteration"]
    earlier = []
    if cfg.get("init_from") is not None:
        earlier = lineage(checkpoint.load(Path(cfg["init_from"])), Path(cfg["init_from"]).parent)
    return [*earlier, (cfg, last, csv_up_to((run / "metrics.csv").read_text(), last))]


def joined_metrics(chain: list[tuple[dict, int, str]]) -> str:
    """One metrics.csv over the chain (each run's text already ends where the next starts)."""
    header, rows = None, []
    for *_, text in chain:
        head, *body = text.splitlines(keepends=True)
        if header not in (None, head):
            raise ValueError("the runs of this chain logged different metrics.csv columns")
        header, rows = head, rows + body
    return "".join([header, *rows])


def session_lines(sessions: list[dict[str, str]]) -> list[str]:
    """The model card's lines on each (re)start of the run: where and with what code it trained."""
    if not sessions:
        return []
    lines = ["- trained in these sessions (the run folder's `sessions.csv`):"]
    for r in sessions:
        lines.append(
            f"  - from iteration {r['iteration']} ({r['started_utc']}): `{r['code_version']}`, "
            f"{machine_of(r)}, {precision_of(r)}"
        )
    return lines


def average_lines(ckpt: dict) -> list[str]:
    """The model card's line on the acting weights: the final ones, or a weight average."""
    average = ckpt.get("average")
    if not average or not average["count"]:
        return ["- acting weights: those after the last iteration"]
    return [
        f"- acting weights: the mean of {average['count']} weight sets, after iterations "
        f"{average['first']}–{average['last']} (docs/training.md#weight-averaging)"
    ]


#: what shipping writes; anything else in the folder was made from the model shipped there
SHIPPED = ("model.pt", "config.json", "metrics.csv", "sessions.csv", "training_curves.png", "TRAINING.md")


def clear_earlier_results(dest: Path, model: Path) -> list[str]:
    """Remove what was made from the model shipped to `dest` before (`acceptance/`, …) unless
    `model` is byte for byte that model; returns the names removed."""
    old = dest / "model.pt"
    if old.is_file() and filecmp.cmp(old, model, shallow=False):
        return []
    removed = []
    for item in sorted(dest.iterdir()):
        if item.name in SHIPPED:
            continue
        removed.append(item.name + "/" * item.is_dir())
        if item.is_dir():
            shutil.rmtree(item)
        else:
            item.unlink()
    return removed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("dest", type=Path)
    parser.add_argument("--command", required=True, help="the exact command that trained the run")
    parser.add_argument(
        "--machine", help="where a run without sessions.csv trained (otherwise read from that file)"
    )
    parser.add_argument("--iteration", type=int, help="ship model_<N>.pt instead of the latest")
    args = parser.parse_args()

    src = checkpoint.latest(args.run) if args.iteration is None else args.run / f"model_{args.iteration}.pt"
    ckpt = checkpoint.load(src)
    args.dest.mkdir(parents=True, exist_ok=True)
    chain = lineage(ckpt, args.run)
    with tempfile.TemporaryDirectory() as tmp:
        model = checkpoint.slim(src, Path(tmp) / "model.pt")
        removed = clear_earlier_results(args.dest, model)
        shutil.move(model, args.dest / "model.pt")
    if removed:
        print(f"removed the results of the model shipped to {args.dest} before: {', '.join(removed)}")
    (args.dest / "metrics.csv").write_text(joined_metrics(chain))
    if (args.run / SESSIONS_FILE).is_file():  # `forceloco evaluate` states the precision from it
        shutil.copyfile(args.run / SESSIONS_FILE, args.dest / SESSIONS_FILE)
    else:  # a run from before sessions were recorded: none of the model shipped before
        (args.dest / SESSIONS_FILE).unlink(missing_ok=True)
    write_json(args.dest / "config.json", ckpt["config"])
    label = ckpt["variant"]
    title = "\n".join(textwrap.wrap(f"{label}: {args.command}", 120, break_on_hyphens=False))
    training_curves({label: args.dest}, args.dest / "training_curves.png", title)
    stats = read_csv(args.dest / "metrics.csv")
    seconds = np.asarray(stats["perf/collect_s"]) + np.asarray(stats["perf/update_s"])
    cfg = ckpt["config"]
    samples = checkpoint.samples(ckpt)
    sessions = read_sessions(args.run)
    where = machines(sessions) if sessions else args.machine or "machine not recorded"
    envs = " then ".join(f"{c['num_envs']} envs to {last}" for c, last, _ in chain)
    notes = [
        f"# {label} checkpoint",
        "",
        f"- command: `{args.command}`",
        f"- code: `{ckpt['code_version']}` (forceloco version + git commit it was trained on)",
        f"- iterations: {ckpt['iteration']} ({envs}) × {cfg['steps_per_env']} steps = {samples:,} samples",
        f"- training time ({where}): {time_spent(seconds)}",
        *session_lines(sessions),
        *average_lines(ckpt),
        f"- final logged episode return {stats['episode/return'][-1]:.2f}, "
        f"curriculum scale {stats['curriculum/scale'][-1]:.2f}",
        "- files: `model.pt` (slim: networks and normalizers, no optimizer state), `config.json`, "
        "`metrics.csv` (every logged scalar per iteration), `sessions.csv`, `training_curves.png`",
        "",
    ]
    (args.dest / "TRAINING.md").write_text("\n".join(notes))
    print(f"shipped {src} → {args.dest}")


if __name__ == "__main__":
    main()
