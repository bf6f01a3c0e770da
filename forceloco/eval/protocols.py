"""The paper's evaluation protocols (§IV-B–§IV-E) on the batched env: each sweep is one rollout.

Every protocol takes the controllers by method name and the settings, and returns a JSON-able
dict: ``rows`` (one per method × condition × metric, for metrics.csv), ``summary`` (the paper's
numbers for this protocol) and ``series`` (traces for the figures).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from forceloco.env import Go1Env
from forceloco.env.config import eval_config
from forceloco.env.spatial import quat_to_rotmat, to_base
from forceloco.eval import metrics, rollout
from forceloco.eval.controller import Controller
from forceloco.eval.settings import Settings
from forceloco.robot import go1
from forceloco.robot.payload import PAYLOAD_MASS, payload_model
from forceloco.sim.mujoco_batch import MujocoBatchBackend

SWEEP_FORCES = np.arange(-50.0, 50.0 + 1e-9, 5.0)  # N, 21 levels
AXES = "xyz"
SURVIVAL = (("x", 80.0), ("y", 60.0), ("z", 80.0))  # N, random sign per robot (Table IV)
TRANSIENT_FORCE = np.array([30.0, 20.0, -30.0])  # N, base frame, from t = 1 s (Fig. 9)
PAYLOAD_FORCE = -49.0  # N: a 5 kg payload (Fig. 4)
PULLS = (("x", -41.0), ("y", -45.0))  # N (Fig. 5)


def _steps(seconds: float) -> int:
    return round(seconds / go1.CONTROL_DT)


def _eval_env(n: int, s: Settings, backend=None, robots: int | None = None) -> Go1Env:
    """Eval env of n robots on the settings' physics (or `backend`); with `robots`,
    consecutive blocks of that many share their random streams (robot r of every condition
    draws alike: common random numbers)."""
    keys = None if robots is None else np.tile(np.arange(robots), n // robots)
    config = dataclasses.replace(eval_config(), backend=s.backend, device=s.device)
    env = Go1Env(n, seed=s.seed, config=config, backend=backend, robot_keys=keys)
    if s.friction is not None:
        env.set_friction(s.friction)
    env.reset()
    return env


def _temporal(values: np.ndarray) -> tuple[float, float]:
    kept = metrics.iqr_filter(values)
    return float(kept.mean()), float(kept.std())


def _rise_time(t: np.ndarray, trace: np.ndarray, onset: float, target: float) -> float | None:
    """Seconds after `onset` until `trace` first covers 90 % of the step to `target`."""
    before = trace[(t <= onset) & (t > onset - 0.5)]
    start = float(before.mean()) if before.size else 0.0
    level = start + 0.9 * (target - start)
    after = (t > onset) & ((trace - level) * np.sign(target - start) >= 0)
    hits = np.flatnonzero(after)
    return float(t[hits[0]] - onset) if hits.size else None


def sweep_conditions(axes: str) -> np.ndarray:
    """(len(axes)·21, 3) base-frame forces: −50…50 N in 5 N steps along each axis."""
    forces = []
    for axis in axes:
        f = np.zeros((SWEEP_FORCES.size, 3))
        f[:, AXES.index(axis)] = SWEEP_FORCES
        forces.append(f)
    return np.concatenate(forces)


def _sweep(controller: Controller, conditions: np.ndarray, s: Settings) -> rollout.Rollout:
    env = _eval_env(len(conditions) * s.robots, s, robots=s.robots)
    env.set_force(np.repeat(conditions, s.robots, axis=0))
    return rollout.run(env, controller, _steps(s.seconds), len(conditions), progress=s.progress)


def force_sweep(controllers: dict[str, Controller], s: Settings) -> dict:
    """Q1 (Fig. 3): d_force per condition, and the model-free contact-force reference."""
    conditions = sweep_conditions(AXES)
    rows, summary, series = [], {}, {"force_n": SWEEP_FORCES.tolist()}
    estimating = {m: c for m, c in controllers.items() if c.policy.context.estimates_targets}
    for i, (method, ctl) in enumerate(estimating.items()):
        res = _sweep(ctl, conditions, s)
        sources = {method: res.d_force}
        if i == 0:  # the robot walked by the first estimating controller carries the reference
            sources["contact-force reference"] = res.d_force_contact
        for name, d in sources.items():
            means, stds = zip(*(_temporal(d[:, c]) for c in range(len(conditions))), strict=True)
            for c, f in enumerate(conditions):
                axis = AXES[c // SWEEP_FORCES.size]  # conditions come in blocks of 21 per axis
                rows.append(_row("force", name, f"{axis}{f.sum():+.0f}N", "d_force_n", means[c], stds[c]))
            summary[name] = {
                "temporal_mean_min_n": min(means),
                "temporal_mean_max_n": max(means),
                "e_force_n": metrics.pooled_score([d[:, c] for c in range(len(conditions))]),
            }
            series[name] = {"mean": list(means), "std": list(stds)}
    return {"rows": rows, "summary": summary, "series": series}


def tracking_sweep(controllers: dict[str, Controller], s: Settings) -> dict:
    """Q2 (Fig. 8): E_vel and E_ori under x-axis forces; reductions of Ours vs DR and IA."""
    conditions = sweep_conditions("x")
    rows, summary, series = [], {}, {"force_n": SWEEP_FORCES.tolist()}
    for method, ctl in controllers.items():
        res = _sweep(ctl, conditions, s)
        entry, curves = {}, {}
        for metric, d in (("vel", res.d_vel), ("ori", res.d_ori)):
            per = [d[:, c] for c in range(len(conditions))]
            entry[f"e_{metric}"] = metrics.pooled_score(per)
            curves[metric] = [_temporal(v)[0] for v in per]
            for c, f in enumerate(conditions):
                rows.append(_row("tracking", method, f"x{f[0]:+.0f}N", f"d_{metric}", *_temporal(per[c])))
        entry["falls"] = int(res.fell.sum())
        summary[method] = entry
        series[method] = curves
    if "ours" in summary:
        for base in ("dr", "ia"):
            if base in summary:
                for metric in ("vel", "ori"):
                    key = f"reduction_{metric}_vs_{base}"
                    summary["ours"][key] = metrics.relative_reduction(
                        summary["ours"][f"e_{metric}"], summary[base][f"e_{metric}"]
                    )
    return {"rows": rows, "summary": summary, "series": series}


def survival(controllers: dict[str, Controller], s: Settings) -> dict:
    """Table IV: 80 N x, 60 N y (standing), 80 N z (resampled commands), random sign, 30 s."""
    r = s.survival_robots
    rows, summary = [], {}
    for method, ctl in controllers.items():
        env = _eval_env(len(SURVIVAL) * r, s, robots=r)
        sign = np.random.default_rng(s.seed).choice([-1.0, 1.0], size=len(SURVIVAL) * r)
        forces = np.zeros((len(SURVIVAL) * r, 3))
        for c, (axis, magnitude) in enumerate(SURVIVAL):
            forces[c * r : (c + 1) * r, AXES.index(axis)] = magnitude
        env.set_force(forces * sign[:, None])
        env.set_command(np.zeros(3), ids=np.arange(2 * r))  # x and y: standing
        res = rollout.run(env, ctl, _steps(s.seconds), len(SURVIVAL), progress=s.progress)
        rates = {axis: metrics.survival_rate(res.fell[c]) for c, (axis, _) in enumerate(SURVIVAL)}
        rates["mean"] = float(np.mean(list(rates.values())))
        rates["down"] = {axis: float(res.down[c].mean()) for c, (axis, _) in enumerate(SURVIVAL)}
        rates["ci95"] = {
            axis: metrics.wilson_interval(int((~res.fell[c]).sum()), r)
            for c, (axis, _) in enumerate(SURVIVAL)
        }
        summary[method] = rates
        for axis, _ in [*SURVIVAL, ("mean", None)]:
            rows.append(_row("survival", method, axis, "survival", rates[axis], 0.0))
    return {"rows": rows, "summary": summary, "series": {}}


def _timeline(controller: Controller, seconds: float, s: Settings, force_at, backend=None, command=None):
    """Standing robots (or a command schedule) under a force schedule `force_at(t) -> (3,)`,
    base frame, or a world-frame payload when it returns (vector, "world")."""
    env = _eval_env(s.robots, s, backend=backend)
    env.set_command(np.zeros(3))

    def schedule(step: int, env: Go1Env) -> None:
        t = step * go1.CONTROL_DT
        if command is not None:
            env.set_command(command(t))
        f, frame = force_at(t)
        if frame == "world":
            rot = quat_to_rotmat(env.backend.qpos[:, 3:7])
            env.set_force(to_base(rot, np.broadcast_to(f, (env.num_envs, 3))))
        else:
            env.set_force(np.asarray(f, dtype=float))

    return rollout.run(env, controller, _steps(seconds), 1, schedule=schedule, progress=s.progress)


def _trace_series(res: rollout.Rollout) -> dict:
    tr = res.traces
    return {
        "time_s": res.time.tolist(),
        "force": tr["force"][:, 0].tolist(),
        "estimate": tr["estimate"][:, 0].tolist(),
        "contact_estimate": tr["contact_estimate"][:, 0].tolist(),
        "lin_vel": tr["lin_vel"][:, 0].tolist(),
        "yaw_rate": tr["ang_vel"][:, 0, 2].tolist(),
        "height": tr["height"][:, 0].tolist(),
        "pitch_deg": np.degrees(tr["pitch"][:, 0]).tolist(),
    }


def transient(controllers: dict[str, Controller], s: Settings) -> dict:
    """Fig. 9: standing, a force from t = 1 s; velocity, yaw rate and estimate over time."""
    rows, summary, series = [], {}, {"force_n": TRANSIENT_FORCE.tolist()}
    for method, ctl in controllers.items():
        res = _timeline(ctl, 6.0, s, lambda t: (TRANSIENT_FORCE if t >= 1.0 else np.zeros(3), "base"))
        entry = {"falls": int(res.fell.sum())}
        speed = np.linalg.norm(res.traces["lin_vel"][:, 0, :2], axis=1)
        entry["max_planar_speed_mps"] = float(speed.max())
        if not np.isnan(res.traces["estimate"]).all():
            est = res.traces["estimate"][:, 0]
            for k, axis in enumerate(AXES):
                entry[f"rise_time_{axis}_s"] = _rise_time(res.time, est[:, k], 1.0, TRANSIENT_FORCE[k])
            late = res.time > 3.0
            entry["steady_rmse_n"] = float(np.sqrt(np.mean((est[late] - TRANSIENT_FORCE) ** 2)))
        summary[method] = entry
        series[method] = _trace_series(res)
        rows += [_row("transient", method, k, k, v, 0.0) for k, v in entry.items() if v is not None]
    return {"rows": rows, "summary": summary, "series": series}


def _steady(res: rollout.Rollout, start: float, end: float, key: str = "estimate") -> np.ndarray:
    window = (res.time > start) & (res.time <= end)
    return res.traces[key][window, 0].mean(axis=0)


def payload(controllers: dict[str, Controller], s: Settings) -> dict:
    """Fig. 4: a 5 kg payload (−49 N vertical, world frame) on the standing robot, 2–6 s."""
    weight = np.array([0.0, 0.0, PAYLOAD_FORCE])
    rows, summary, series = [], {}, {"reference_n": PAYLOAD_FORCE}
    for method, ctl in controllers.items():
        res = _timeline(ctl, 10.0, s, lambda t: (weight if 2.0 <= t < 6.0 else np.zeros(3), "world"))
        entry = {"falls": int(res.fell.sum())}
        for name in ("estimate", "contact_estimate"):
            if np.isnan(res.traces[name]).all():
                continue
            steady = _steady(res, 4.5, 6.0, name)
            label = method if name == "estimate" else f"{method}: contact-force reference"
            entry[f"{name}_steady_n"] = steady.tolist()
            entry[f"{name}_error_z_n"] = float(steady[2] - PAYLOAD_FORCE)
            if name == "estimate":
                z = res.traces[name][:, 0, 2]
                entry["rise_time_on_s"] = _rise_time(res.time, z, 2.0, PAYLOAD_FORCE)
                entry["rise_time_off_s"] = _rise_time(res.time, z, 6.0, 0.0)
            rows.append(_row("payload", label, "z", "steady_estimate_n", float(steady[2]), 0.0))
        summary[method] = entry
        series[method] = _trace_series(res)
    return {"rows": rows, "summary": summary, "series": series}


def pulls(controllers: dict[str, Controller], s: Settings) -> dict:
    """Fig. 5: 41 N along −x (2–8 s), then 45 N along −y (11–17 s), standing."""

    def force_at(t: float):
        f = np.zeros(3)
        if 2.0 <= t < 8.0:
            f[0] = PULLS[0][1]
        elif 11.0 <= t < 17.0:
            f[1] = PULLS[1][1]
        return f, "base"

    rows, summary, series = [], {}, {"reference_n": dict(PULLS)}
    for method, ctl in controllers.items():
        res = _timeline(ctl, 20.0, s, force_at)
        entry = {"falls": int(res.fell.sum())}
        for name in ("estimate", "contact_estimate"):
            if np.isnan(res.traces[name]).all():
                continue
            x = float(_steady(res, 6.0, 8.0, name)[0])
            y = float(_steady(res, 15.0, 17.0, name)[1])
            label = method if name == "estimate" else f"{method}: contact-force reference"
            entry[f"{name}_x_n"], entry[f"{name}_y_n"] = x, y
            rows.append(_row("pulls", label, "x", "steady_estimate_n", x, 0.0))
            rows.append(_row("pulls", label, "y", "steady_estimate_n", y, 0.0))
        summary[method] = entry
        series[method] = _trace_series(res)
    return {"rows": rows, "summary": summary, "series": series}


def payload_walk(controllers: dict[str, Controller], s: Settings) -> dict:
    """Fig. 6: an 8.5 kg body welded under the torso; stand (0–4 s), step forward at 0.5 m/s
    (4–8 s), backward (8–12 s); base height and pitch per method."""

    def command(t: float) -> np.ndarray:
        v = 0.0 if t < 4.0 else (0.5 if t < 8.0 else -0.5)
        return np.array([v, 0.0, 0.0])

    model = payload_model()
    rows, summary, series = [], {}, {"payload_kg": PAYLOAD_MASS}
    for method, ctl in controllers.items():
        backend = MujocoBatchBackend(s.robots, model=model)
        res = _timeline(ctl, 12.0, s, lambda t: (np.zeros(3), "base"), backend=backend, command=command)
        tr = _trace_series(res)
        t = res.time
        height = np.asarray(tr["height"])
        pitch = np.asarray(tr["pitch_deg"])
        entry = {
            "height_at_3s_m": float(height[np.argmin(np.abs(t - 3.0))]),
            "pitch_at_7p5s_deg": float(pitch[np.argmin(np.abs(t - 7.5))]),
            "mean_height_m": float(height.mean()),
            "max_abs_pitch_deg": float(np.abs(pitch).max()),
            "falls": int(res.fell.sum()),
        }
        if not np.isnan(res.traces["estimate"]).all():
            entry["estimate_standing_n"] = _steady(res, 2.0, 4.0).tolist()
        summary[method] = entry
        series[method] = tr
        rows += [_row("payload-walk", method, "", k, v, 0.0) for k, v in entry.items() if np.isscalar(v)]
    return {"rows": rows, "summary": summary, "series": series}


def _row(protocol: str, method: str, condition: str, metric: str, value: float, std: float) -> dict:
    return {
        "protocol": protocol,
        "method": method,
        "condition": condition,
        "metric": metric,
        "value": value,
        "std": std,
    }


PROTOCOLS: dict[str, Callable[[dict[str, Controller], Settings], dict]] = {
    "force": force_sweep,
    "tracking": tracking_sweep,
    "survival": survival,
    "transient": transient,
    "payload": payload,
    "pulls": pulls,
    "payload-walk": payload_walk,
}
