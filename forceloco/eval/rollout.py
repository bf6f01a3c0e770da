"""One batched evaluation rollout that records what the metrics need, per step and robot."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from forceloco.env import Go1Env, layout
from forceloco.eval.controller import Controller


@dataclass
class Record:
    """(T, N, ·) arrays; velocities and forces in the base frame."""

    command: np.ndarray  # (T, N, 3) command the controller acted on
    lin_vel: np.ndarray  # (T, N, 3) m/s after the step
    ang_vel: np.ndarray  # (T, N, 3) rad/s
    gravity: np.ndarray  # (T, N, 3) projected gravity
    force: np.ndarray  # (T, N, 3) N, applied
    estimate: np.ndarray | None  # (T, N, 6) [v̂; ξ̂] the controller read out at that step
    terminated: np.ndarray  # (T, N) bool: fall or overturn (then reset)
    height: np.ndarray  # (T, N) m, base height after the step

    @property
    def time(self) -> np.ndarray:
        return np.arange(1, self.command.shape[0] + 1) * 0.02


def run(env: Go1Env, controller: Controller, steps: int, progress: bool = False) -> Record:
    """Step `env` with `controller` for `steps` control steps (env must be reset and pinned)."""
    obs = env.observation
    n = env.num_envs
    rec = {k: np.zeros((steps, n, 3)) for k in ("command", "lin_vel", "ang_vel", "gravity", "force")}
    estimates = None
    terminated = np.zeros((steps, n), dtype=bool)
    height = np.zeros((steps, n))
    cmd = layout.POLICY.slice("command")
    for t in tqdm(range(steps), disable=not progress, unit="step", leave=False):
        actions, est = controller(obs)
        if est is not None:
            if estimates is None:
                estimates = np.zeros((steps, n, 6))
            estimates[t] = est
        rec["command"][t] = obs["critic"][:, cmd]
        rec["force"][t] = env.applied_force()
        obs, _, _, info = env.step(actions)
        critic = obs["critic"]
        rec["lin_vel"][t] = critic[:, layout.CRITIC.slice("lin_vel")]
        rec["ang_vel"][t] = critic[:, layout.CRITIC.slice("ang_vel")]
        rec["gravity"][t] = critic[:, layout.CRITIC.slice("gravity")]
        height[t] = env.backend.qpos[:, 2]
        terminated[t] = info["terminated"]
    return Record(estimate=estimates, terminated=terminated, height=height, **rec)
