"""`forceloco check`: does a checkpoint walk and estimate force? (the training issue's bar)

Walking: eval env, no external force, commands from the full ranges resampled every 5 s;
pooled tracking score E_vel over the rollout, beside the E_vel of a robot that stands still
under the same commands (≈ 0.69: a score near it means no walking). Force: standing command,
a sustained ±30 N force along each base axis; componentwise RMSE of the estimate after 2 s.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np

import forceloco
from forceloco.env import layout
from forceloco.eval import metrics, rollout
from forceloco.eval.controller import Controller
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
    path: Path, s: CheckSettings = DEFAULTS, json_path: Path | None = None, progress: bool = True
) -> dict:
    """Print and return the walking and force-estimation figures of a checkpoint (see
    CheckSettings for the diagnostics `true_estimates` and `friction`)."""
    true_estimates, friction, robots, seconds = s.true_estimates, s.friction, s.robots, s.seconds
    controller = Controller.load(path, true_estimates=layout.TARGETS.names if true_estimates else ())
    cone = friction_cone(s.friction_cone, {controller.variant: controller.friction_cone})
    physics = {"backend": s.backend, "device": s.device, "friction_cone": cone}
    walk = walking(controller, robots, seconds, s.seed, friction, progress, physics)
    est = force(controller, s.force_robots, s.force_seconds, s.seed, progress, physics)
    rmse = est["force_rmse_n"]
    worst = max(rmse.values()) if rmse else None
    result = {
        "checkpoint": controller.source,
        "source": checkpoint.source(path),
        "variant": controller.variant,
        "settings": asdict(s),  # robots, lengths and seed of both tests, as run
        "true_estimates": true_estimates,
        "walking_friction": friction,
        "friction_cone": cone,
        "walking": walk,
        "force": est,
        "pass": {
            "walks": walk["e_vel"] <= WALK_E_VEL_MAX and walk["falls"] == 0,
            "estimates_force": worst is not None and worst <= FORCE_RMSE_MAX,
        },
    }
    given = ", actor given the simulator's v and ξ" if true_estimates else ""
    trained = "" if cone != controller.friction_cone else ", as trained"
    print(f"checkpoint {controller.source} ({controller.variant}{given}, {cone} friction cone{trained})")
    print(
        f"  walking ({robots} robots, {seconds:.0f} s, full command ranges"
        f"{'' if friction is None else f', friction {friction:g}'}): "
        f"E_vel {walk['e_vel']:.3f} (standing still: {walk['e_vel_standing_still']:.3f}; "
        f"bar ≤ {WALK_E_VEL_MAX}), falls {walk['falls']}, down but not fallen {walk['down']}"
    )
    for f in walk["fall_details"]:
        print(
            f"    fall: robot {f['robot']} at {f['time_s']:.2f} s, {f['since_command_change_s']:.2f} s after "
            f"its command changed from {f['command_before']} to {f['command_after']}"
        )
    if rmse:
        cells = ", ".join(f"{k} {v:.2f}" for k, v in rmse.items())
        print(
            f"  force RMSE after {SETTLE_S:.0f} s at ±{FORCE_N:.0f} N (N): {cells}; "
            f"worst {worst:.2f} (bar ≤ {FORCE_RMSE_MAX})"
        )
    else:
        print(f"  force: {est['note']}")
    print(f"  pass: walks {result['pass']['walks']}, estimates force {result['pass']['estimates_force']}")
    if json_path is not None:
        write_json(json_path, result)
    return result
