"""Run logs: TensorBoard scalars and a CSV of the same, one row per iteration."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


class RunLogger:
    """Writes `logs/<run>/metrics.csv` and TensorBoard events; appends when a run resumes.

    `start_iteration`: the iteration the run (re)starts from. Rows and events logged after it
    by an interrupted process (iterations past its last checkpoint) are dropped, so a resumed
    run logs each iteration once.
    """

    def __init__(self, run_dir: Path, start_iteration: int = 0):
        from torch.utils.tensorboard import SummaryWriter

        self.run_dir = run_dir
        self.csv_path = run_dir / "metrics.csv"
        self.writer = SummaryWriter(str(run_dir), purge_step=start_iteration + 1)
        self._columns: list[str] | None = None
        if self.csv_path.exists():
            old = self.csv_path.read_text()
            text = csv_up_to(old, start_iteration)
            header = text.partition("\n")[0].strip()
            self._columns = header.split(",") if header else None
            if text != old:
                tmp = self.csv_path.with_suffix(".csv.tmp")
                tmp.write_text(text)
                tmp.replace(self.csv_path)

    def log(self, iteration: int, scalars: dict[str, float]) -> None:
        for name, value in scalars.items():
            self.writer.add_scalar(name, value, iteration)
        row = {"iteration": iteration, **scalars}
        new = self._columns is None
        if new:
            self._columns = list(row)
        with self.csv_path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self._columns, extrasaction="ignore")
            if new:
                writer.writeheader()
            writer.writerow(row)

    def close(self) -> None:
        self.writer.close()


def csv_up_to(text: str, last_iteration: int) -> str:
    """A metrics.csv text with one row per iteration up to `last_iteration`; where an
    interrupted process logged an iteration that its resume logged again, the later row wins.
    A row cut short by a crash (no newline, or fewer fields than the header) is dropped."""
    if not text.strip():
        return text
    header, *rows = text.splitlines(keepends=True)
    width = header.count(",")
    whole = [r for r in rows if r.endswith("\n") and r.count(",") == width and r.split(",", 1)[0].isdigit()]
    by_iteration = {int(row.split(",", 1)[0]): row for row in whole}
    return "".join([header, *(row for it, row in sorted(by_iteration.items()) if it <= last_iteration)])


def read_csv(path: Path) -> dict[str, list[float]]:
    """Columns of a metrics.csv as float lists (empty cells become NaN)."""
    with Path(path).open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    return {k: [float(r[k]) if r[k] not in ("", None) else float("nan") for r in rows] for k in rows[0]}


def time_spent(seconds: np.ndarray, slow: float = 3.0) -> str:
    """Model-card wording of a run's logged iteration times `seconds` (s, rollout + update):
    their sum, the run at the median pace, and what the iterations over `slow` × the median
    (the process paused, or the box busy with other work) added."""
    seconds = np.asarray(seconds, dtype=float)
    seconds = seconds[np.isfinite(seconds)]
    median = float(np.median(seconds))
    over = seconds[seconds > slow * median]
    text = (
        f"{seconds.sum() / 60:.1f} min of rollout + update (sum of logged iteration times); "
        f"{median * seconds.size / 60:.1f} min at the median {median:.2f} s per iteration"
    )
    if over.size:
        text += (
            f" ({over.size} iteration{'s' * (over.size > 1)} over {slow:g}× the median, paused or "
            f"slowed by other work, added {(over - median).sum() / 60:.1f} min)"
        )
    return text
