"""When do walking robots fall under a sustained push: how long after a command change?

Robots on the evaluation env (friction 0.7, commands resampled every 5 s as in Table IV's z
case) meet one constant base-frame force for the whole rollout; each robot's first fall is
timed from the last change of its velocity command before it, with the size of that change
and the base tilt just before the fall (an overturn ends the episode at 60°); beside them
the robots' mean force estimate, and the bias and RMSE of the velocity and force estimates
while robots are up (from 2 s on, and up to 1 s before a robot's first fall). With
--true-estimates the actor gets the simulator's v, ξ or both (the estimator still reads and is
scored), which tells the falls each estimate's errors cause. Prints a summary and writes JSON.

python scripts/falls_by_command.py checkpoints/ours --force 0 0 80 [--friction-cone pyramidal] \
    [--true-estimates [lin_vel] [force]] [--robots 256] [--seconds 30] [--seed 0] [--json out.json]
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import forceloco
from forceloco.env import layout
from forceloco.eval import rollout
from forceloco.eval.controller import Controller
from forceloco.results import write_json
from forceloco.robot import go1
from forceloco.train import checkpoint

sys.path.insert(0, str(Path(__file__).parent))  # the sustained-push options are push_by_yaw.py's
from push_by_yaw import given, label, push_parser, quartiles

NEAR_CHANGE_S = 1.5  # a fall this soon after a command change counts as following it
SETTLED_S = 2.0  # the robot-mean estimate is averaged from this time on
BEFORE_FALL_S = 1.0  # estimate errors are scored up to this long before a robot's first fall


class Scored:
    """A controller that keeps each step's estimate error ê − y (T, N, 6: [v̂ − v, m/s; ξ̂ − ξ,
    N], base frame) against the simulator's targets in the observation."""

    def __init__(self, controller: Controller) -> None:
        self.controller, self.errors = controller, []

    def __call__(self, obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray | None]:
        actions, estimates = self.controller(obs)
        if estimates is not None:
            self.errors.append(estimates - obs["targets"])
        return actions, estimates


def estimate_errors(errors: np.ndarray, fell: np.ndarray, fall_step: np.ndarray) -> dict:
    """Bias and RMSE per base axis of the velocity (m/s) and force (N) estimates, from the
    errors (T, N, 6) of the steps from SETTLED_S on at which a robot is up and more than
    BEFORE_FALL_S before its first fall (`fell`, `fall_step`: (N,))."""
    start = round(SETTLED_S / go1.CONTROL_DT)
    t = np.arange(errors.shape[0])[:, None]
    scored = (t >= start) & ~(fell & (t >= fall_step - round(BEFORE_FALL_S / go1.CONTROL_DT)))
    kept = errors[scored]  # (K, 6)
    segments = {name: kept[:, layout.TARGETS.slice(name)] for name in layout.TARGETS.names}
    return {
        name: {"bias": e.mean(axis=0).tolist(), "rmse": np.sqrt((e**2).mean(axis=0)).tolist()}
        for name, e in segments.items()
    }


class Recorder:
    """A rollout schedule that keeps each step's commands (T, N, 3: v_x, v_y m/s, ω_z rad/s)
    and projected-gravity z (T, N) before the step."""

    def __init__(self) -> None:
        self.commands, self.gravity_z = [], []

    def __call__(self, t: int, env) -> None:
        critic = env.observation["critic"]
        self.commands.append(critic[:, layout.CRITIC.slice("command")].astype(float))
        self.gravity_z.append(critic[:, layout.CRITIC.slice("gravity")][:, 2].astype(float))


def last_change(commands: np.ndarray, step: int) -> int:
    """The step (0 if none) at which the command series (T, 3) of one robot last changed at or
    before `step`."""
    changed = np.flatnonzero(np.any(np.diff(commands[: step + 1], axis=0) != 0.0, axis=1))
    return int(changed[-1] + 1) if len(changed) else 0


def falls_by_command(
    ckpt: Path,
    force: np.ndarray,
    robots: int,
    seconds: float,
    cone: str | None,
    seed: int,
    true_estimates: Sequence[str],
) -> dict:
    """`cone`: None for the one the checkpoint trained on; `true_estimates`: as `Controller`'s."""
    loaded = Controller.load(ckpt, true_estimates=true_estimates)
    controller, cone = Scored(loaded), cone or loaded.friction_cone
    env = forceloco.make_env(robots, seed=seed, mode="eval", friction_cone=cone)
    env.reset()
    env.set_force(force)
    recorder = Recorder()
    res = rollout.run(env, controller, round(seconds / go1.CONTROL_DT), schedule=recorder)
    commands, gravity_z = np.stack(recorder.commands), np.stack(recorder.gravity_z)
    fell, step = res.fell[0], res.fall_step[0]
    since, jump, tilt = [], [], []
    for robot in np.flatnonzero(fell):
        t = step[robot]
        change = last_change(commands[:, robot], t)
        since.append((t - change) * go1.CONTROL_DT)
        jump.append(np.linalg.norm(commands[change, robot, :2] - commands[max(change - 1, 0), robot, :2]))
        tilt.append(np.degrees(np.arccos(np.clip(-gravity_z[t, robot], -1.0, 1.0))))
    since, jump = np.array(since), np.array(jump)
    near = since < NEAR_CHANGE_S
    estimate = res.traces["estimate"][round(SETTLED_S / go1.CONTROL_DT) :, 0]
    return {
        "source": checkpoint.source(ckpt),  # the file measured and its SHA-256
        "force_base_n": force.tolist(),
        "friction_cone": cone,
        "true_estimates": list(true_estimates),
        "seconds": seconds,
        "seed": seed,
        "robots": robots,
        "fell": float(fell.mean()),
        "fall_time_s": quartiles(step[fell] * go1.CONTROL_DT),
        "since_command_change_s": quartiles(since),
        "near_change_share": float(near.mean()) if fell.any() else None,
        "near_change_planar_jump_mps": float(jump[near].mean()) if near.any() else None,
        "tilt_before_fall_deg": quartiles(np.array(tilt)),
        # what the estimator reads the push as (None for a variant without one)
        "mean_estimate_n": None if np.isnan(estimate).all() else estimate.mean(axis=0).tolist(),
        # [v; ξ] estimate bias and RMSE while up, m/s and N (None without estimates)
        "estimate_error_up": estimate_errors(np.stack(controller.errors), fell, step)
        if controller.errors
        else None,
    }


def main() -> None:
    a = push_parser(__doc__, force=[0.0, 0.0, 80.0], robots=256, seconds=30.0).parse_args()
    r = falls_by_command(
        a.checkpoint, np.array(a.force), a.robots, a.seconds, a.friction_cone, a.seed, given(a.true_estimates)
    )
    print(
        f"{r['source']['checkpoint']}{label(r['true_estimates'])}: "
        f"{a.force} N base frame, walking, "
        f"{r['friction_cone']} cone, {a.robots} robots × {a.seconds:g} s: {100 * r['fell']:.1f} % fell"
    )
    if r["fall_time_s"]:
        print("  fall time, s (min, quartiles, max):", np.round(r["fall_time_s"], 2).tolist())
        print("  since the last command change, s:", np.round(r["since_command_change_s"], 2).tolist())
        jump = r["near_change_planar_jump_mps"]
        print(
            f"  {100 * r['near_change_share']:.0f} % within {NEAR_CHANGE_S:g} s of a change"
            + ("" if jump is None else f" (mean planar command jump {jump:.2f} m/s)")
        )
        print("  base tilt just before the fall, °:", np.round(r["tilt_before_fall_deg"], 1).tolist())
    if r["mean_estimate_n"] is not None:
        cells = ", ".join(f"{v:.1f}" for v in r["mean_estimate_n"])
        print(f"  the robots' mean force estimate from {SETTLED_S:g} s: ({cells}) N")
    if r["estimate_error_up"] is not None:
        for segment in layout.TARGETS.segments:
            e, unit = r["estimate_error_up"][segment.name], segment.unit
            print(
                f"  {segment.name} estimate while up: bias {np.round(e['bias'], 3).tolist()} {unit}, "
                f"RMSE {np.round(e['rmse'], 3).tolist()} {unit}"
            )
    if a.json:
        write_json(a.json, r, indent=1)


if __name__ == "__main__":
    main()
