"""Batched evaluation rollouts: C conditions × R robots in one env, metrics computed online.

Envs are grouped by condition: env i belongs to condition i // R. Per step and condition the
rollout keeps the §IV-C errors (d_vel, d_ori, d_force) and robot-mean traces, so memory stays
O(T·C) whatever the robot count (the paper's 4096 robots per condition fit).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

import forceloco
from forceloco.env import Go1Env, layout
from forceloco.env.spatial import quat_to_rotmat, to_base
from forceloco.errors import UsageError
from forceloco.eval import metrics
from forceloco.eval.controller import Controller
from forceloco.progress import bars
from forceloco.robot import go1

GRAVITY = np.array([0.0, 0.0, -go1.GRAVITY])
#: a robot that keeps its base below this height, m, for longer than DOWN_S, s, without a
#: termination is "down": lying on its side on its legs, which neither fall test catches
#: (docs/evaluation.md, Down but not fallen). Reported beside falls, never counted as one
DOWN_HEIGHT_M = 0.17
DOWN_S = 1.0


@dataclass
class Rollout:
    """(T, C) errors and (T, C, ·) robot-mean traces; velocities and forces in the base frame."""

    robots: int
    d_vel: np.ndarray
    d_ori: np.ndarray
    d_force: np.ndarray  # NaN where the controller has no force estimate
    d_force_contact: np.ndarray  # the model-free quasi-static estimate from foot contact forces
    traces: dict[str, np.ndarray] = field(default_factory=dict)
    fell: np.ndarray | None = None  # (C, R) bool: robot fell or overturned at least once
    fall_step: np.ndarray | None = None  # (C, R) int: step of the first fall, −1 if none
    down: np.ndarray | None = None  # (C, R) bool: never fell, but was down (DOWN_HEIGHT_M, DOWN_S)
    #: (T, N) per robot, with `run(per_robot=True)`: height (m), pitch (rad), planar speed (m/s)
    robot_traces: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def time(self) -> np.ndarray:
        return np.arange(1, self.d_vel.shape[0] + 1) * go1.CONTROL_DT


def contact_force_estimate(env: Go1Env) -> np.ndarray:
    """Model-free quasi-static estimate (N, 3), N, base frame: ξ̂ = −Σ f_feet − m g.

    The simulator's foot contact forces stand in for a foot-force sensor."""
    mass = env.backend.model.body_subtreemass[env.backend.index.base_body]
    rot = quat_to_rotmat(env.backend.qpos[:, 3:7])
    world = -env.foot_contact_forces().sum(axis=1) - mass * GRAVITY
    return to_base(rot, world)


def count_low(low_steps: np.ndarray, height: np.ndarray, terminated: np.ndarray) -> np.ndarray:
    """Consecutive steps (N,) with the base below DOWN_HEIGHT_M after this step's base heights
    (N,), m; a termination (the robot is reset) restarts the count."""
    return np.where((height < DOWN_HEIGHT_M) & ~terminated, low_steps + 1, 0)


def _group_mean(x: np.ndarray, conditions: int) -> np.ndarray:
    return x.reshape(conditions, -1, *x.shape[1:]).mean(axis=1)


def pitch(gravity: np.ndarray) -> np.ndarray:
    """Base pitch (N,), rad, about the base y-axis (right hand: positive is nose down), from
    projected gravity: g_x = sin(pitch)."""
    return np.arcsin(np.clip(gravity[:, 0], -1.0, 1.0))


def run(
    env: Go1Env,
    controller: Controller,
    steps: int,
    conditions: int = 1,
    schedule=None,
    progress: bool = False,
    per_robot: bool = False,
) -> Rollout:
    """Step the reset, pinned `env` (N = C·R robots) with `controller` for `steps` steps.

    `schedule(t, env)`, if given, is called before step t (e.g. to switch forces on at 1 s).
    `per_robot` keeps each robot's height, pitch and planar speed too (T·N values each, for
    paired comparisons of a few robots; the sweeps keep robot means only).
    """
    n = env.num_envs
    if steps > env.max_steps - int(env.state.episode_step.max()):
        raise UsageError(
            f"a {steps}-step rollout would outlast the env's episode ({env.max_steps} steps): its "
            "robots would time out and restart mid-rollout; build the env with a longer episode_s"
        )
    if n % conditions:
        raise UsageError(f"{n} envs do not split into {conditions} equal conditions")
    robots = n // conditions
    obs = env.observation
    shape = (steps, conditions)
    out = {k: np.full(shape, np.nan) for k in ("d_vel", "d_ori", "d_force", "d_force_contact")}
    names = ("lin_vel", "ang_vel", "force", "estimate", "contact_estimate")
    traces = {k: np.full((steps, conditions, 3), np.nan) for k in names}
    traces["height"] = np.zeros(shape)
    traces["pitch"] = np.zeros(shape)
    robot_traces = {k: np.zeros((steps, n)) for k in ("height", "pitch", "planar_speed")} if per_robot else {}
    fall_step = np.full(n, -1)
    low_steps = np.zeros(n, dtype=int)  # consecutive steps with the base below DOWN_HEIGHT_M
    down = np.zeros(n, dtype=bool)
    down_steps = round(DOWN_S / go1.CONTROL_DT)
    cmd_slice = layout.POLICY.slice("command")

    def grouped(x: np.ndarray) -> np.ndarray:
        # the §IV-C metrics reduce over axis 1: (C, R, ·) gives one value per condition
        return x.reshape(conditions, robots, *x.shape[1:])

    for t in tqdm(range(steps), disable=not bars(progress), unit="step", leave=False):
        if schedule is not None:
            schedule(t, env)
            obs = env.observation
        actions, estimates = controller(obs)
        command = obs["critic"][:, cmd_slice].astype(float)
        force = env.applied_force()
        obs, _, _, info = env.step(actions)
        critic = obs["critic"].astype(float)
        lin_vel = critic[:, layout.CRITIC.slice("lin_vel")]
        ang_vel = critic[:, layout.CRITIC.slice("ang_vel")]
        gravity = critic[:, layout.CRITIC.slice("gravity")]
        contact = contact_force_estimate(env)

        out["d_vel"][t] = metrics.d_vel(grouped(command), grouped(lin_vel), grouped(ang_vel[:, 2]))
        out["d_ori"][t] = metrics.d_ori(grouped(gravity))
        out["d_force_contact"][t] = metrics.d_force(grouped(contact), grouped(force))
        if estimates is not None:
            out["d_force"][t] = metrics.d_force(grouped(estimates[:, 3:]), grouped(force))
            traces["estimate"][t] = _group_mean(estimates[:, 3:], conditions)
        traces["lin_vel"][t] = _group_mean(lin_vel, conditions)
        traces["ang_vel"][t] = _group_mean(ang_vel, conditions)
        traces["force"][t] = _group_mean(force, conditions)
        traces["contact_estimate"][t] = _group_mean(contact, conditions)
        height = env.backend.qpos[:, 2].copy()
        traces["height"][t] = _group_mean(height, conditions)
        base_pitch = pitch(gravity)
        traces["pitch"][t] = _group_mean(base_pitch, conditions)
        if per_robot:
            robot_traces["height"][t], robot_traces["pitch"][t] = height, base_pitch
            robot_traces["planar_speed"][t] = np.linalg.norm(lin_vel[:, :2], axis=1)
        fall_step[info["terminated"] & (fall_step < 0)] = t
        low_steps = count_low(low_steps, height, info["terminated"])
        down |= low_steps > down_steps
    return Rollout(
        robots=robots,
        traces=traces,
        robot_traces=robot_traces,
        fell=(fall_step >= 0).reshape(conditions, robots),
        fall_step=fall_step.reshape(conditions, robots),
        down=(down & (fall_step < 0)).reshape(conditions, robots),
        **out,
    )


def standing_under(
    controller: Controller,
    forces: np.ndarray,
    robots: int,
    seconds: float,
    seed: int,
    progress: bool = False,
    physics: dict | None = None,
) -> tuple[Rollout, Go1Env]:
    """A fresh eval env of C·R robots given a zero command, condition c held under the fixed
    base-frame force `forces[c]` (C, 3), N, for `seconds`, s; the rollout and the env at its
    end. `physics`: env overrides, e.g. {"friction_cone": "elliptic"}."""
    env = forceloco.make_env(len(forces) * robots, seed=seed, mode="eval", **(physics or {}))
    env.reset()
    env.set_force(np.repeat(forces, robots, axis=0))
    env.set_command(np.zeros(3))
    return run(env, controller, round(seconds / env.dt), len(forces), progress=progress), env
