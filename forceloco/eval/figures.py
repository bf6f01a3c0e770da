"""Figures (matplotlib, headless). Training curves mirror the paper's Fig. 7: Gaussian
smoothing with σ = 3 recorded samples, raw traces lighter."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from forceloco.errors import MissingFileError
from forceloco.eval import paper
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


def labelled_runs(items: list[str]) -> dict[str, Path]:
    """{label: run folder or metrics.csv} from "LABEL=PATH" or "PATH" (label: the folder name);
    each must hold a metrics.csv."""
    runs = {}
    for item in items:
        label, path = item.split("=", 1) if "=" in item else (Path(item).name, item)
        if not (Path(path) / "metrics.csv").is_file() and not Path(path).is_file():
            raise MissingFileError(f"{path} holds no metrics.csv (run {label!r})")
        runs[label] = Path(path)
    return runs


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
    if axes.flat[0].get_legend_handles_labels()[0]:
        axes.flat[0].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    _plt().close(fig)
    return out


def force_sweep_figure(result: dict, out: Path) -> Path:
    """Fig. 3: temporal mean ± std of d_force per condition, one panel per base axis."""
    plt = _plt()
    series = result["series"]
    force = np.asarray(series["force_n"])
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), sharey=True)
    methods = [m for m in series if m != "force_n"]
    for k, ax in enumerate(axes):
        for i, m in enumerate(methods):
            mean = np.asarray(series[m]["mean"])[k * force.size : (k + 1) * force.size]
            std = np.asarray(series[m]["std"])[k * force.size : (k + 1) * force.size]
            style = "--" if "reference" in m else "-"
            ax.plot(force, mean, style, color=f"C{i}", marker="o", markersize=3, label=m)
            ax.fill_between(force, mean - std, mean + std, color=f"C{i}", alpha=0.2)
        ax.set_title(f"force along base {'xyz'[k]}")
        ax.set_xlabel("applied force (N)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("componentwise RMSE d_force (N)")
    axes[0].legend(fontsize=8)
    return _save(fig, out)


def tracking_figure(result: dict, out: Path) -> Path:
    """Fig. 8: temporal means of d_vel and d_ori under x-axis forces, per method."""
    plt = _plt()
    series = result["series"]
    force = np.asarray(series["force_n"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    for i, (m, curves) in enumerate((k, v) for k, v in series.items() if k != "force_n"):
        for ax, metric in zip(axes, ("vel", "ori"), strict=True):
            ax.plot(force, curves[metric], marker="o", markersize=3, color=f"C{i}", label=m)
    for ax, name in zip(axes, ("velocity tracking error d_vel", "orientation error d_ori"), strict=True):
        ax.set_title(name)
        ax.set_xlabel("force along base x (N)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return _save(fig, out)


def timeline_figure(result: dict, out: Path, title: str, reference=None) -> Path:
    """Figs. 4, 5, 9: left planar velocity and yaw rate, right applied vs estimated force."""
    plt = _plt()
    methods = [m for m, v in result["series"].items() if isinstance(v, dict) and "time_s" in v]
    fig, axes = plt.subplots(len(methods), 2, figsize=(11, 2.8 * len(methods)), squeeze=False)
    for row, m in zip(axes, methods, strict=True):
        tr = result["series"][m]
        t = np.asarray(tr["time_s"])
        vel = np.asarray(tr["lin_vel"])
        row[0].plot(t, vel[:, 0], label="v_x (m/s)")
        row[0].plot(t, vel[:, 1], label="v_y (m/s)")
        row[0].plot(t, tr["yaw_rate"], label="ω_z (rad/s)")
        row[0].set_title(f"{m}: base motion")
        force, est = np.asarray(tr["force"]), np.asarray(tr["estimate"], dtype=float)
        contact = np.asarray(tr["contact_estimate"], dtype=float)
        for k in range(3):
            row[1].plot(t, force[:, k], color=f"C{k}", linewidth=2.2, alpha=0.35, label=f"applied {'xyz'[k]}")
            if not np.isnan(est).all():
                row[1].plot(t, est[:, k], color=f"C{k}", label=f"estimate {'xyz'[k]}")
            row[1].plot(t, contact[:, k], color=f"C{k}", linestyle=":", linewidth=0.9)
        if reference is not None:
            row[1].axhline(reference, color="k", linewidth=0.8, linestyle="--")
        row[1].set_title(f"{m}: force, base frame (N); dotted: contact-force reference")
        for ax in row:
            ax.set_xlabel("time (s)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=2)
    fig.suptitle(title)
    return _save(fig, out)


def payload_walk_figure(result: dict, out: Path) -> Path:
    """Fig. 6: base height and pitch with the 8.5 kg payload, per method."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.4))
    for i, (m, tr) in enumerate((k, v) for k, v in result["series"].items() if isinstance(v, dict)):
        axes[0].plot(tr["time_s"], np.asarray(tr["height"]) * 100, color=f"C{i}", label=m)
        axes[1].plot(tr["time_s"], tr["pitch_deg"], color=f"C{i}", label=m)
    for ax, name in zip(axes, ("base height (cm)", "pitch (deg, + nose down)"), strict=True):
        for t in (4.0, 8.0):
            ax.axvline(t, color="k", linewidth=0.6, linestyle=":")
        ax.set_title(name + ": stand | forward 0.5 m/s | backward")
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return _save(fig, out)


def survival_figure(result: dict, out: Path) -> Path:
    """Table IV as bars: survival rate per method and force case, with 95 % Wilson intervals
    and the paper's rate of the same method as a black mark."""
    plt = _plt()
    summary = result["summary"]
    cases = ["x", "y", "z", "mean"]
    fig, ax = plt.subplots(figsize=(7, 3.4))
    width = 0.8 / max(1, len(summary))
    marked = False
    for i, (m, rates) in enumerate(summary.items()):
        x = np.arange(len(cases)) + i * width
        heights = np.array([100 * rates[c] for c in cases])
        ax.bar(x, heights, width, label=m, color=f"C{i}")
        if "ci95" in rates:  # the three force cases; the mean has none
            bounds = 100 * np.array([rates["ci95"][c] for c in "xyz"]).T  # (2, 3): low, high
            errors = np.abs(bounds - heights[:3])
            ax.errorbar(x[:3], heights[:3], yerr=errors, fmt="none", ecolor="0.35", capsize=2, lw=1)
        if m in paper.SURVIVAL:
            ref = paper.SURVIVAL[m]
            values = [100 * ref[c] for c in "xyz"] + [100 * np.mean([ref[c] for c in "xyz"])]
            ax.scatter(x, values, marker="_", s=300, color="k", zorder=3, label=None if marked else "paper")
            marked = True
    ax.set_xticks(np.arange(len(cases)) + 0.4 - width / 2)
    ax.set_xticklabels(["80 N x", "60 N y", "80 N z", "mean"])
    ax.set_ylabel("survival (%)")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8, loc="lower left")
    return _save(fig, out)


def leash_figure(result: dict, out: Path, title: str = "") -> Path:
    """Fig. 10 analogue: trajectory, heading vs reference, leash commands, estimated vs true force."""
    plt = _plt()
    t = result["t"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    a = ax[0, 0]
    a.plot(result["handle_path"][:, 0], result["handle_path"][:, 1], "k--", lw=1, label="handle path")
    a.plot(result["pos"][:, 0], result["pos"][:, 1], color="C0", label="robot base")
    a.set(xlabel="x (m)", ylabel="y (m)", title="trajectory", aspect="equal")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(t, np.degrees(result["yaw_unwrapped"]), color="C0", label="measured yaw")
    a.plot(t, np.degrees(result["heading_ref_est"]), color="C1", label="reference (estimate)")
    a.plot(t, np.degrees(result["heading_ref_true"]), "k:", lw=1, label="reference (true pull)")
    a.set(xlabel="t (s)", ylabel="heading (deg)", title="heading")
    a.legend(fontsize=8)
    a = ax[1, 0]
    for i, (name, unit) in enumerate((("v_x", "m/s"), ("v_y", "m/s"), ("ω_z", "rad/s"))):
        a.plot(t, result["command"][:, i], color=f"C{i}", label=f"{name} cmd ({unit})")
    a.set(xlabel="t (s)", title="leash commands M(ξ̂)")
    a.legend(fontsize=8)
    a = ax[1, 1]
    for i, axis in enumerate("xy"):
        a.plot(t, result["force_true"][:, i], color=f"C{i}", lw=1, ls="--", label=f"true f_{axis}")
        a.plot(t, result["force_est"][:, i], color=f"C{i}", label=f"estimated f_{axis}")
    a.set(xlabel="t (s)", ylabel="force (N, base frame)", title="tether force")
    a.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return _save(fig, out)
