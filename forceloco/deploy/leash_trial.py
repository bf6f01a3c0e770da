"""Leash trials through the deployment runtime (§IV-F): a tether pulls the simulated Go1
toward a scripted handle, the commands come from the guidance layer on the robot's own
estimate; their summaries (tracking, force error, heading, chatter, stops) and reports."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from forceloco.deploy.runtime import Runtime
from forceloco.deploy.single_robot import Leash, SimGo1, simulate
from forceloco.errors import UsageError
from forceloco.eval import metrics
from forceloco.interaction.guidance import GuidanceConfig
from forceloco.interaction.heading import THRESHOLD, heading_reference
from forceloco.interaction.tether import HandlePath, PathName, distance_to_path
from forceloco.results import write_json
from forceloco.robot import go1
from forceloco.robot.model import Contacts

SETTLE_S = 2.0  # s: metrics skip the start (the robot drops onto its feet)
YAW_ACTIVE = 0.1  # rad/s: yaw-rate commands below this do not count as a sign (chatter metric)
STOP_SETTLE_S = 1.5  # s after the handle stops by which the robot must be at rest


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def summarize(result: dict[str, np.ndarray]) -> dict[str, float | bool]:
    """Tracking score E_vel, mean force RMSE (N), the estimate's bias per base axis (N: mean
    of estimate − true) and, when leashed, heading and path errors."""
    after = result["t"] >= SETTLE_S
    seconds = float(result["t"][-1] + go1.CONTROL_DT)
    if not after.any() and not result["fell"]:
        raise UsageError(
            f"the run ended at {seconds:.2f} s, before the {SETTLE_S:g} s that metrics skip; "
            "give --seconds above that"
        )
    if not after.any():  # it fell before the metrics start: they cover the ticks it had
        after = np.ones_like(after)
    cmd, vel = result["command"][after, None], result["velocity"][after, None]
    summary: dict[str, float | bool] = {
        "fell": bool(result["fell"]),
        "seconds": seconds,
        "e_vel": metrics.pooled_score([metrics.d_vel(cmd, vel, result["yaw_rate"][after, None])]),
        "force_rmse_n": float(
            np.mean(metrics.d_force(result["force_est"][after, None], result["force_true"][after, None]))
        ),
    }
    bias = (result["force_est"][after] - result["force_true"][after]).mean(axis=0)
    summary.update({f"force_bias_{axis}_n": float(b) for axis, b in zip("xyz", bias, strict=True)})
    if "handle_path" in result:
        dist = distance_to_path(result["pos"][after, :2], result["handle_path"])
        summary.update(
            **heading_terms(result, after),
            path_distance_mean_m=float(dist.mean()),
            path_distance_max_m=float(dist.max()),
            final_handle_distance_m=float(np.linalg.norm(result["pos"][-1, :2] - result["handle"][-1, :2])),
            yaw_sign_changes_per_s=yaw_sign_changes(result["command"][after, 2]) / (seconds - SETTLE_S),
        )
        speeds = [stop_speed(result, start, length) for start, length in result.get("stops", ())]
        if speeds:
            summary["stop_speed_max_mps"] = float(max(speeds))
    return summary


def heading_terms(result: dict[str, np.ndarray], after: np.ndarray) -> dict[str, float]:
    """The heading error over the taut ticks in `after` (|f_xy| > THRESHOLD), degrees: its RMSE,
    mean (a steady lag or lead; RMSE² = mean² + std²) and std; and the estimated pull
    direction's error (atan2 of f̂_xy minus that of f_xy, base frame), mean and std. NaN
    without a taut tick."""
    taut = after & (np.hypot(*result["force_true"][:, :2].T) > THRESHOLD)
    heading = np.degrees(_wrap(result["heading_ref_true"] - result["yaw_unwrapped"])[taut])
    est, true = result["force_est"][taut], result["force_true"][taut]
    direction = np.degrees(_wrap(np.arctan2(est[:, 1], est[:, 0]) - np.arctan2(true[:, 1], true[:, 0])))
    if not taut.any():
        heading = direction = np.full(1, np.nan)
    return {
        "heading_rmse_deg": float(np.sqrt(np.mean(heading**2))),
        "heading_error_mean_deg": float(heading.mean()),
        "heading_error_std_deg": float(heading.std()),
        "direction_error_mean_deg": float(direction.mean()),
        "direction_error_std_deg": float(direction.std()),
    }


def leash_line(name: str, summary: dict) -> str:
    """One line of a leash trial's figures, for the terminal."""
    parts = [
        "FELL" if summary["fell"] else "no fall",
        f"heading RMSE {summary['heading_rmse_deg']:.1f}°",
        f"yaw-command sign changes {summary['yaw_sign_changes_per_s']:.2f}/s",
        f"distance to the handle path mean {summary['path_distance_mean_m']:.2f} m "
        f"(max {summary['path_distance_max_m']:.2f} m)",
        f"force RMSE {summary['force_rmse_n']:.2f} N",
    ]
    if "stop_speed_max_mps" in summary:
        parts.append(
            f"speed from {STOP_SETTLE_S:g} s after each stop ≤ {summary['stop_speed_max_mps']:.2f} m/s"
        )
    return f"{name}: " + ", ".join(parts)


def yaw_sign_changes(yaw_rate_cmd: np.ndarray, active: float = YAW_ACTIVE) -> int:
    """How often the yaw-rate command (T,) changes sign, counting only ticks with |ω_z| > active."""
    signs = np.sign(yaw_rate_cmd[np.abs(yaw_rate_cmd) > active])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def stop_speed(result: dict[str, np.ndarray], start: float, length: float) -> float:
    """Largest planar speed (m/s) from STOP_SETTLE_S after a handle stop until it walks on
    (NaN if the run ended before)."""
    window = (result["t"] >= start + STOP_SETTLE_S) & (result["t"] < start + length)
    if not window.any():
        return float("nan")
    return float(np.hypot(*result["velocity"][window, :2].T).max())


def leash_trial(
    runtime: Runtime,
    path: PathName,
    seconds: float,
    contacts: Contacts = "training",
    timestep: float = go1.PHYSICS_DT,
    payload_kg: float = 0.0,
    frames: list[np.ndarray] | None = None,
    guidance: GuidanceConfig | None = None,
    speed: float = HandlePath.speed,
) -> dict[str, np.ndarray]:
    """Leash guidance along a scripted handle path walked at `speed` m/s (`guidance`: the
    layer's settings, default on; `PAPER` for eq. (9) alone); adds handle_path, stops,
    headings (unwrapped)."""
    if not runtime.estimates:
        raise UsageError(
            f"leash guidance needs a force estimate; the {runtime.spec['variant']!r} model has none"
        )
    sim = SimGo1(contacts, timestep, payload_kg, training_cone=runtime.friction_cone)
    leash = Leash(HandlePath(path, speed=speed), guidance=guidance or GuidanceConfig())
    on_tick = None
    if frames is not None:
        from forceloco.render.scene import Go1Renderer

        renderer = Go1Renderer()

        def on_tick(sim: SimGo1, row: dict) -> None:
            if round(row["t"] / go1.CONTROL_DT) % 2 == 0:  # every other tick: 25 fps
                rot = sim.rot
                tether = (sim.base_point(leash.tether.attach_base), row["handle"])
                frames.append(
                    renderer.frame(sim.data.qpos, rot @ row["force_true"], rot @ row["force_est"], tether)
                )

    try:
        result = simulate(runtime, sim, seconds, leash=leash, on_tick=on_tick)
    finally:
        if frames is not None:
            renderer.close()
    result["handle_path"] = leash.path.polyline(seconds, leash.origin)
    result["stops"] = np.array(leash.path.stop_times(), dtype=float).reshape(-1, 2)
    result["yaw_unwrapped"] = np.unwrap(result["yaw"])
    result["heading_ref_est"] = heading_reference(result["yaw_unwrapped"], result["force_est"][:, :2])
    result["heading_ref_true"] = heading_reference(result["yaw_unwrapped"], result["force_true"][:, :2])
    return result


def write_csv(result: dict[str, np.ndarray], out: Path) -> Path:
    """One row per tick: every per-tick series, vectors split into _x/_y/_z columns."""
    columns: dict[str, np.ndarray] = {}
    steps = len(result["t"])
    for key, value in result.items():
        if value.ndim == 0 or value.shape[0] != steps or key == "handle_path":
            continue
        if value.ndim == 1:
            columns[key] = value
        else:
            for i in range(value.shape[1]):
                columns[f"{key}_{'xyz'[i]}"] = value[:, i]
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        writer.writerows(np.stack(list(columns.values()), axis=1).round(6).tolist())
    return out


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """A trial's leash.csv back as series: _x/_y/_z columns joined into (T, 3) arrays."""
    table = np.genfromtxt(path, delimiter=",", names=True)
    names = table.dtype.names
    result: dict[str, np.ndarray] = {}
    for name in names:
        key, _, axis = name.rpartition("_")
        if axis in ("x", "y", "z") and all(f"{key}_{a}" in names for a in "xyz"):
            result.setdefault(key, np.stack([table[f"{key}_{a}"] for a in "xyz"], axis=1))
        else:
            result[name] = table[name]
    return result


def write_leash_report(result: dict[str, np.ndarray], out: Path, title: str, source: dict) -> dict:
    """leash.csv, leash.png (Fig. 10 analogue) and summary.json (with `source`, the checkpoint
    it ran: `Runtime.source`) in `out`; returns the summary."""
    from forceloco.eval.figures import leash_figure

    summary = summarize(result)
    write_csv(result, out / "leash.csv")
    leash_figure(result, out / "leash.png", title)
    write_json(out / "summary.json", {"source": source, **summary})
    return summary
