"""`forceloco check`: does a checkpoint walk and estimate force? (the training issue's bar)

Walking: eval env, no external force, commands from the full ranges resampled every 5 s;
pooled tracking score E_vel over the rollout, beside the E_vel of a robot that stands still
under the same commands (≈ 0.69: a score near it means no walking). Force: standing command,
a sustained ±30 N force along each base axis; componentwise RMSE of the estimate after 2 s.
"""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

import forceloco
from forceloco.env import layout
from forceloco.eval import metrics, rollout
from forceloco.eval.controller import Controller
from forceloco.eval.records import reusable
from forceloco.eval.settings import SETTLE_S, CheckSettings, friction_cone
from forceloco.results import write_json
from forceloco.train import checkpoint

WALK_E_VEL_MAX = 0.2
FORCE_RMSE_MAX = 5.0  # N
FORCE_N = 30.0
DEFAULTS = CheckSettings()


def force_conditions() -> np.ndarray:
    """(6, 3): +30 N and −30 N along base x, y, z."""
    eye = np.eye(3) * FORCE_N
    return np.concatenate([eye, -eye])[[0, 3, 1, 4, 2, 5]]


def walking(
    controller: Controller,
    robots: int,
    seconds: float,
    seed: int,
    friction: float | None = None,
    progress: bool = True,
    physics: dict | None = None,
) -> dict:
    """`friction`: feet-and-floor coefficient instead of the eval env's 0.7 (a diagnostic);
    `physics`: env backend overrides, e.g. {"backend": "warp", "device": "cuda"}."""
    env = forceloco.make_env(robots, seed=seed, mode="eval", **(physics or {}))
    env.reset()
    if friction is not None:
        env.set_friction(friction)
    commands = []

    def record_command(t: int, env) -> None:
        commands.append(env.state.command.copy())

    res = rollout.run(env, controller, round(seconds / env.dt), schedule=record_command, progress=progress)
    e_vel = metrics.pooled_score([res.d_vel[:, 0]])
    # the same commands with zero velocity: a robot that stands still
    cmd = np.stack(commands)
    still = metrics.d_vel(cmd, np.zeros_like(cmd), np.zeros(cmd.shape[:2]))
    return {
        "e_vel": e_vel,
        "e_vel_standing_still": metrics.pooled_score([still]),
        "falls": int(res.fell.sum()),
        "down": int(res.down.sum()),
        "fall_details": fall_details(cmd, res.fall_step[0], env.dt),
    }


def fall_details(commands: np.ndarray, fall_step: np.ndarray, dt: float) -> list[dict]:
    """Per fallen robot: when (s), how long after its last command change (s), and the
    commands before and after that change; commands (T, N, 3) as given before each step."""
    out = []
    for i in np.flatnonzero(fall_step >= 0):
        t = int(fall_step[i])
        changes = np.flatnonzero(np.any(commands[1 : t + 1, i] != commands[:t, i], axis=1)) + 1
        k = int(changes[-1]) if changes.size else 0
        out.append(
            {
                "robot": int(i),
                "time_s": round((t + 1) * dt, 2),
                "since_command_change_s": round((t + 1 - k) * dt, 2),
                "command_before": commands[max(k - 1, 0), i].round(2).tolist(),
                "command_after": commands[k, i].round(2).tolist(),
            }
        )
    return out


def force(
    controller: Controller,
    robots: int,
    seconds: float,
    seed: int,
    progress: bool = True,
    physics: dict | None = None,
) -> dict:
    conditions = force_conditions()
    res, _ = rollout.standing_under(controller, conditions, robots, seconds, seed, progress, physics)
    if np.isnan(res.d_force).all():
        return {"force_rmse_n": None, "note": f"variant {controller.variant!r} has no force estimate"}
    after = res.time > SETTLE_S
    per_condition = {}
    for c, f in enumerate(conditions):
        label = f"{'+' if f.sum() > 0 else '-'}{'xyz'[int(np.argmax(np.abs(f)))]}"
        per_condition[label] = float(res.d_force[after, c].mean())
    return {"force_rmse_n": per_condition, "falls": int(res.fell.sum())}


def check(
    path: Path,
    s: CheckSettings = DEFAULTS,
    json_path: Path | None = None,
    progress: bool = True,
    resume: bool = False,
) -> dict:
    """Print and return the walking and force-estimation figures of a checkpoint (see
    CheckSettings for the diagnostics `true_estimates` and `friction`); with `resume`, the
    record at `json_path` where it was measured on the same checkpoint file with the same
    settings (its friction cone resolved) instead of measuring again."""
    controller = Controller.load(path, true_estimates=layout.TARGETS.names if s.true_estimates else ())
    cone = friction_cone(s.friction_cone, {controller.variant: controller.friction_cone})
    settings, source = replace(s, friction_cone=cone), checkpoint.source(path)
    result = kept(json_path, source, settings) if resume and json_path is not None else None
    if result is None:
        result = measure(controller, settings, source, progress)
        if json_path is not None:
            write_json(json_path, result)
    print_check(result, controller, settings)
    return result


def kept(path: Path, source: dict, settings: CheckSettings) -> dict | None:
    """The check record at `path` if `records.reusable`; one from before records held their
    settings was made with the defaults on the cone it names."""
    return reusable(
        path,
        source,
        asdict(settings),
        lambda saved: asdict(replace(DEFAULTS, friction_cone=saved.get("friction_cone"))),
    )


def measure(controller: Controller, s: CheckSettings, source: dict, progress: bool) -> dict:
    """The check's record: walking and force figures, the bars passed, and what made them
    (`s` with its friction cone resolved)."""
    physics = {"backend": s.backend, "device": s.device, "friction_cone": s.friction_cone}
    walk = walking(controller, s.robots, s.seconds, s.seed, s.friction, progress, physics)
    est = force(controller, s.force_robots, s.force_seconds, s.seed, progress, physics)
    rmse = est["force_rmse_n"]
    worst = max(rmse.values()) if rmse else None
    return {
        "checkpoint": controller.source,
        "source": source,
        "variant": controller.variant,
        "settings": asdict(s),  # robots, lengths, seed and cone of both tests, as run
        "true_estimates": s.true_estimates,
        "walking_friction": s.friction,
        "friction_cone": s.friction_cone,
        "walking": walk,
        "force": est,
        "pass": {
            "walks": walk["e_vel"] <= WALK_E_VEL_MAX and walk["falls"] == 0,
            "estimates_force": worst is not None and worst <= FORCE_RMSE_MAX,
        },
    }


def print_check(result: dict, controller: Controller, s: CheckSettings) -> None:
    """The check's figures and bars (measured with `s`), a few lines."""
    walk, est = result["walking"], result["force"]
    rmse = est["force_rmse_n"]
    given = ", actor given the simulator's v and ξ" if s.true_estimates else ""
    cone = f"{s.friction_cone} friction cone" + (
        ", as trained" if s.friction_cone == controller.friction_cone else ""
    )
    print(f"checkpoint {controller.source} ({controller.variant}{given}, {cone})")
    print(
        f"  walking ({s.robots} robots, {s.seconds:.0f} s, full command ranges"
        f"{'' if s.friction is None else f', friction {s.friction:g}'}): "
        f"E_vel {walk['e_vel']:.3f} (standing still: {walk['e_vel_standing_still']:.3f}; "
        f"bar ≤ {WALK_E_VEL_MAX}), falls {walk['falls']}, down but not fallen {walk['down']}"
    )
    for f in walk.get("fall_details", []):  # not in records from before they held them
        print(
            f"    fall: robot {f['robot']} at {f['time_s']:.2f} s, {f['since_command_change_s']:.2f} s after "
            f"its command changed from {f['command_before']} to {f['command_after']}"
        )
    if rmse:
        cells = ", ".join(f"{k} {v:.2f}" for k, v in rmse.items())
        print(
            f"  force RMSE after {SETTLE_S:.0f} s at ±{FORCE_N:.0f} N (N): {cells}; "
            f"worst {max(rmse.values()):.2f} (bar ≤ {FORCE_RMSE_MAX})"
        )
    else:
        print(f"  force: {est['note']}")
    print(f"  pass: walks {result['pass']['walks']}, estimates force {result['pass']['estimates_force']}")
