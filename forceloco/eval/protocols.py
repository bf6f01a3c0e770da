"""The paper's evaluation protocols (§IV-B–§IV-E) on the batched env: each sweep is one rollout.

Every protocol runs one method at a time (a `Protocol`'s `part`: methods never share a rollout,
so a method's numbers do not depend on which others run) and returns a JSON-able dict:
``rows`` (one per method × condition × metric, for metrics.csv), ``summary`` (the paper's
numbers for this protocol, by method) and ``series`` (traces for the figures);
`Protocol.join` merges the methods' parts.
"""

from __future__ import annotations

import copy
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
CONTACT_REFERENCE = "contact-force reference"  # the model-free estimate from foot contact forces


def _steps(seconds: float) -> int:
    return round(seconds / go1.CONTROL_DT)


def _eval_env(n: int, s: Settings, backend=None, robots: int | None = None) -> Go1Env:
    """Eval env of n robots on the settings' physics (or `backend`); with `robots`,
    consecutive blocks of that many share their random streams (robot r of every condition
    draws alike: common random numbers)."""
    keys = None if robots is None else np.tile(np.arange(robots), n // robots)
    config = dataclasses.replace(
        eval_config(), backend=s.backend, device=s.device, friction_cone=s.friction_cone
    )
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


def force_sweep(method: str, ctl: Controller, s: Settings) -> dict:
    """Q1 (Fig. 3): d_force per condition, and the model-free contact-force reference walked
    by the same robots (only a method that estimates ξ has a part)."""
    conditions = sweep_conditions(AXES)
    rows, summary, series = [], {}, {"force_n": SWEEP_FORCES.tolist()}
    if not ctl.policy.context.estimates_targets:
        return {"rows": rows, "summary": summary, "series": series}
    res = _sweep(ctl, conditions, s)
    for name, d in ((method, res.d_force), (CONTACT_REFERENCE, res.d_force_contact)):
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


def tracking_sweep(method: str, ctl: Controller, s: Settings) -> dict:
    """Q2 (Fig. 8): E_vel and E_ori under x-axis forces (`_reductions` adds Ours vs DR, IA)."""
    conditions = sweep_conditions("x")
    res = _sweep(ctl, conditions, s)
    rows, entry, curves = [], {}, {}
    for metric, d in (("vel", res.d_vel), ("ori", res.d_ori)):
        per = [d[:, c] for c in range(len(conditions))]
        entry[f"e_{metric}"] = metrics.pooled_score(per)
        curves[metric] = [_temporal(v)[0] for v in per]
        for c, f in enumerate(conditions):
            rows.append(_row("tracking", method, f"x{f[0]:+.0f}N", f"d_{metric}", *_temporal(per[c])))
    entry["falls"] = int(res.fell.sum())
    return {
        "rows": rows,
        "summary": {method: entry},
        "series": {"force_n": SWEEP_FORCES.tolist(), method: curves},
    }


def _reductions(summary: dict) -> None:
    """Ours' relative reductions of E_vel and E_ori against DR and IA, into its entry."""
    if "ours" not in summary:
        return
    for base in ("dr", "ia"):
        if base in summary:
            for metric in ("vel", "ori"):
                summary["ours"][f"reduction_{metric}_vs_{base}"] = metrics.relative_reduction(
                    summary["ours"][f"e_{metric}"], summary[base][f"e_{metric}"]
                )


def _by_sign(fell: np.ndarray, sign: np.ndarray) -> dict[str, float | None]:
    """Survival of the robots (R,) whose force pointed along + and along − the case's axis
    (None where no robot drew that sign)."""
    return {
        key: metrics.survival_rate(fell[sign == value]) if (sign == value).any() else None
        for key, value in (("+", 1.0), ("-", -1.0))
    }


def survival_signs(seed: int, robots: int) -> np.ndarray:
    """(len(SURVIVAL)·robots,) ±1: each survival robot's force sign along its case's axis, drawn
    from the evaluation seed alone, so robot r of a case meets the same sign under every method."""
    return np.random.default_rng(seed).choice([-1.0, 1.0], size=len(SURVIVAL) * robots)


def survival(method: str, ctl: Controller, s: Settings) -> dict:
    """Table IV: 80 N x, 60 N y (standing), 80 N z (resampled commands), random sign, 30 s."""
    r = s.survival_robots
    env = _eval_env(len(SURVIVAL) * r, s, robots=r)
    sign = survival_signs(s.seed, r)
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
        axis: metrics.wilson_interval(int((~res.fell[c]).sum()), r) for c, (axis, _) in enumerate(SURVIVAL)
    }
    # robot by robot, for the paired test: robot r meets the same draws under every method
    rates["survived"] = {axis: metrics.pack_outcomes(~res.fell[c]) for c, (axis, _) in enumerate(SURVIVAL)}
    # +80 N x pushes the robot forward, −80 N x pulls it back: the two fail differently
    rates["by_sign"] = {
        axis: _by_sign(res.fell[c], sign[c * r : (c + 1) * r]) for c, (axis, _) in enumerate(SURVIVAL)
    }
    cases = [*(axis for axis, _ in SURVIVAL), "mean"]
    rows = [_row("survival", method, axis, "survival", rates[axis], 0.0) for axis in cases]
    return {"rows": rows, "summary": {method: rates}, "series": {}}


def _timeline(
    controller: Controller, seconds: float, s: Settings, force_at, backend=None, command=None, per_robot=False
):
    """Standing robots (or a command schedule) under a force schedule `force_at(t) -> (3,)`,
    base frame, or a world-frame payload when it returns (vector, "world"); `per_robot` keeps
    each robot's traces for the claims' robot-by-robot tests."""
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

    return rollout.run(
        env, controller, _steps(seconds), 1, schedule=schedule, progress=s.progress, per_robot=per_robot
    )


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


def _transient_at(t: float):
    """Fig. 9's schedule: TRANSIENT_FORCE from t = 1 s, base frame."""
    return (TRANSIENT_FORCE if t >= 1.0 else np.zeros(3)), "base"


def transient(method: str, ctl: Controller, s: Settings) -> dict:
    """Fig. 9: standing, a force from t = 1 s; velocity, yaw rate and estimate over time."""
    res = _timeline(ctl, 6.0, s, _transient_at, per_robot=True)
    entry = {"falls": int(res.fell.sum())}
    speed = np.linalg.norm(res.traces["lin_vel"][:, 0, :2], axis=1)
    entry["max_planar_speed_mps"] = float(speed.max())
    if not np.isnan(res.traces["estimate"]).all():
        est = res.traces["estimate"][:, 0]
        for k, axis in enumerate(AXES):
            entry[f"rise_time_{axis}_s"] = _rise_time(res.time, est[:, k], 1.0, TRANSIENT_FORCE[k])
        late = res.time > 3.0
        entry["steady_rmse_n"] = float(np.sqrt(np.mean((est[late] - TRANSIENT_FORCE) ** 2)))
    rows = [_row("transient", method, k, k, v, 0.0) for k, v in entry.items() if v is not None]
    # robot r meets the same draws under every method: the claims compare them robot by robot
    entry["per_robot"] = {"peak_planar_speed_mps": res.robot_traces["planar_speed"].max(axis=0).tolist()}
    series = {"force_n": TRANSIENT_FORCE.tolist(), method: _trace_series(res)}
    return {"rows": rows, "summary": {method: entry}, "series": series}


def _steady(res: rollout.Rollout, start: float, end: float, key: str = "estimate") -> np.ndarray:
    window = (res.time > start) & (res.time <= end)
    return res.traces[key][window, 0].mean(axis=0)


def payload(method: str, ctl: Controller, s: Settings) -> dict:
    """Fig. 4: a 5 kg payload (−49 N vertical, world frame) on the standing robot, 2–6 s."""
    weight = np.array([0.0, 0.0, PAYLOAD_FORCE])
    res = _timeline(ctl, 10.0, s, lambda t: (weight if 2.0 <= t < 6.0 else np.zeros(3), "world"))
    rows, entry = [], {"falls": int(res.fell.sum())}
    for name in ("estimate", "contact_estimate"):
        if np.isnan(res.traces[name]).all():
            continue
        steady = _steady(res, 4.5, 6.0, name)
        label = method if name == "estimate" else f"{method}: {CONTACT_REFERENCE}"
        entry[f"{name}_steady_n"] = steady.tolist()
        entry[f"{name}_error_z_n"] = float(steady[2] - PAYLOAD_FORCE)
        if name == "estimate":
            z = res.traces[name][:, 0, 2]
            entry["rise_time_on_s"] = _rise_time(res.time, z, 2.0, PAYLOAD_FORCE)
            entry["rise_time_off_s"] = _rise_time(res.time, z, 6.0, 0.0)
        rows.append(_row("payload", label, "z", "steady_estimate_n", float(steady[2]), 0.0))
    series = {"reference_n": PAYLOAD_FORCE, method: _trace_series(res)}
    return {"rows": rows, "summary": {method: entry}, "series": series}


def _pull_at(t: float):
    """The pulls' schedule: 41 N along −x (2–8 s), then 45 N along −y (11–17 s), base frame."""
    f = np.zeros(3)
    if 2.0 <= t < 8.0:
        f[0] = PULLS[0][1]
    elif 11.0 <= t < 17.0:
        f[1] = PULLS[1][1]
    return f, "base"


def pulls(method: str, ctl: Controller, s: Settings) -> dict:
    """Fig. 5: 41 N along −x (2–8 s), then 45 N along −y (11–17 s), standing."""
    res = _timeline(ctl, 20.0, s, _pull_at)
    rows, entry = [], {"falls": int(res.fell.sum())}
    for name in ("estimate", "contact_estimate"):
        if np.isnan(res.traces[name]).all():
            continue
        x = float(_steady(res, 6.0, 8.0, name)[0])
        y = float(_steady(res, 15.0, 17.0, name)[1])
        label = method if name == "estimate" else f"{method}: {CONTACT_REFERENCE}"
        entry[f"{name}_x_n"], entry[f"{name}_y_n"] = x, y
        rows.append(_row("pulls", label, "x", "steady_estimate_n", x, 0.0))
        rows.append(_row("pulls", label, "y", "steady_estimate_n", y, 0.0))
    series = {"reference_n": dict(PULLS), method: _trace_series(res)}
    return {"rows": rows, "summary": {method: entry}, "series": series}


def _no_force(t: float):
    """No external force at any time (the payload-walk's load is a welded body)."""
    return np.zeros(3), "base"


def _step_command(t: float) -> np.ndarray:
    """Fig. 6's schedule: stand (0–4 s), 0.5 m/s forward (4–8 s), backward (8–12 s)."""
    v = 0.0 if t < 4.0 else (0.5 if t < 8.0 else -0.5)
    return np.array([v, 0.0, 0.0])


def payload_walk(method: str, ctl: Controller, s: Settings) -> dict:
    """Fig. 6: an 8.5 kg body welded under the torso; stand (0–4 s), step forward at 0.5 m/s
    (4–8 s), backward (8–12 s); base height and pitch."""
    backend = MujocoBatchBackend(s.robots, model=payload_model(cone=s.friction_cone))
    res = _timeline(ctl, 12.0, s, _no_force, backend=backend, command=_step_command, per_robot=True)
    tr = _trace_series(res)
    t = res.time
    height = np.asarray(tr["height"])
    pitch = np.asarray(tr["pitch_deg"])
    at_3s, at_7p5s = np.argmin(np.abs(t - 3.0)), np.argmin(np.abs(t - 7.5))
    entry = {
        "height_at_3s_m": float(height[at_3s]),
        "pitch_at_7p5s_deg": float(pitch[at_7p5s]),
        "mean_height_m": float(height.mean()),
        "max_abs_pitch_deg": float(np.abs(pitch).max()),
        "falls": int(res.fell.sum()),
    }
    if not np.isnan(res.traces["estimate"]).all():
        entry["estimate_standing_n"] = _steady(res, 2.0, 4.0).tolist()
    rows = [_row("payload-walk", method, "", k, v, 0.0) for k, v in entry.items() if np.isscalar(v)]
    entry["per_robot"] = {
        "height_at_3s_m": res.robot_traces["height"][at_3s].tolist(),
        "pitch_at_7p5s_deg": np.degrees(res.robot_traces["pitch"][at_7p5s]).tolist(),
    }
    return {"rows": rows, "summary": {method: entry}, "series": {"payload_kg": PAYLOAD_MASS, method: tr}}


def _row(protocol: str, method: str, condition: str, metric: str, value: float, std: float) -> dict:
    return {
        "protocol": protocol,
        "method": method,
        "condition": condition,
        "metric": metric,
        "value": value,
        "std": std,
    }


#: the settings every protocol's numbers depend on
COMMON_SETTINGS = ("seed", "backend", "device", "friction_cone", "friction")


@dataclasses.dataclass(frozen=True)
class Protocol:
    """A protocol: `part` runs it for one method (rows, summary and series keyed by method);
    `finish` adds what compares methods to the joined summary; `reads` names the settings
    besides `COMMON_SETTINGS` that its numbers depend on; `keeps` the summary entries that
    `--resume` needs in a saved part."""

    part: Callable[[str, Controller, Settings], dict]
    reads: tuple[str, ...]
    finish: Callable[[dict], None] = lambda summary: None
    keeps: tuple[str, ...] = ()

    def join(self, parts: list[dict]) -> dict:
        """One result from per-method parts (in the given order); the parts are not changed."""
        joined: dict = {"rows": [], "summary": {}, "series": {}}
        for part in copy.deepcopy(parts):
            joined["rows"] += part["rows"]
            joined["summary"].update(part["summary"])
            joined["series"].update(part["series"])
        self.finish(joined["summary"])
        return joined

    def lacks(self, part: dict) -> list[str]:
        """The entries of `keeps` that a saved part's summary misses (made by older code)."""
        return [k for k in self.keeps if not all(k in entry for entry in part["summary"].values())]

    def settings(self, s: Settings) -> dict:
        """The settings this protocol's numbers depend on, by name."""
        return {name: getattr(s, name) for name in (*COMMON_SETTINGS, *self.reads)}


PROTOCOLS: dict[str, Protocol] = {
    "force": Protocol(force_sweep, ("robots", "seconds")),
    "tracking": Protocol(tracking_sweep, ("robots", "seconds"), _reductions),
    "survival": Protocol(survival, ("survival_robots", "seconds"), keeps=("survived", "by_sign")),
    "transient": Protocol(transient, ("robots",), keeps=("per_robot",)),
    "payload": Protocol(payload, ("robots",)),
    "pulls": Protocol(pulls, ("robots",)),
    "payload-walk": Protocol(payload_walk, ("robots",), keeps=("per_robot",)),
}
