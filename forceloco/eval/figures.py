"""Figures (matplotlib, headless). Training curves mirror the paper's Fig. 7: Gaussian
smoothing with σ = 3 recorded samples, raw traces lighter."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forceloco.train.logger import read_csv

SMOOTH_SIGMA = 3.0  # recorded samples

CURVE_PANELS = (
    ("episode/return", "episode return"),
    ("reward_terms/tracking_lin_vel", "lin. velocity tracking (episode sum)"),
    ("episode/length_s", "episode length (s)"),
    ("estimation/force_rmse_n", "force estimate RMSE (N)"),
    ("estimation/velocity_rmse_mps", "velocity estimate RMSE (m/s)"),
    ("curriculum/scale", "command range scale"),
)


def gaussian_smooth(values: np.ndarray, sigma: float = SMOOTH_SIGMA) -> np.ndarray:
    """Gaussian-weighted moving average (truncated at 4σ, renormalized at the ends; NaNs skipped)."""
    values = np.asarray(values, dtype=float)
    radius = int(4 * sigma)
    offsets = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (offsets / sigma) ** 2)
    valid = np.isfinite(values)
    padded = np.pad(np.where(valid, values, 0.0), radius)
    weights = np.pad(valid.astype(float), radius)
    num = np.convolve(padded, kernel, mode="valid")
    den = np.convolve(weights, kernel, mode="valid")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)


def training_curves(runs: dict[str, Path], out: Path, title: str = "") -> Path:
    """Plot the CURVE_PANELS of each run's metrics.csv (label → run folder or csv) into `out`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = {}
    for label, path in runs.items():
        path = Path(path)
        data[label] = read_csv(path / "metrics.csv" if path.is_dir() else path)
    panels = [(k, name) for k, name in CURVE_PANELS if any(k in d for d in data.values())]
    cols = 3
    rows = int(np.ceil(len(panels) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax, (key, name) in zip(axes.flat, panels, strict=False):
        for i, (label, d) in enumerate(data.items()):
            if key not in d:
                continue
            color = f"C{i}"
            it, y = np.asarray(d["iteration"]), np.asarray(d[key])
            ax.plot(it, y, color=color, alpha=0.25, linewidth=0.8)
            ax.plot(it, gaussian_smooth(y), color=color, linewidth=1.6, label=label)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("iteration")
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
