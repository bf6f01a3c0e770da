"""Run logs: TensorBoard scalars and a CSV of the same, one row per iteration."""

from __future__ import annotations

import csv
from pathlib import Path


class RunLogger:
    """Writes `logs/<run>/metrics.csv` and TensorBoard events; appends when a run resumes."""

    def __init__(self, run_dir: Path):
        from torch.utils.tensorboard import SummaryWriter

        self.run_dir = run_dir
        self.csv_path = run_dir / "metrics.csv"
        self.writer = SummaryWriter(str(run_dir))
        self._columns: list[str] | None = None
        if self.csv_path.exists():
            with self.csv_path.open() as f:
                header = f.readline().strip()
            self._columns = header.split(",") if header else None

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


def read_csv(path: Path) -> dict[str, list[float]]:
    """Columns of a metrics.csv as float lists (empty cells become NaN)."""
    with Path(path).open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    return {k: [float(r[k]) if r[k] not in ("", None) else float("nan") for r in rows] for k in rows[0]}
