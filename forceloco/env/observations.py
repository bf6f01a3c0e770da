"""Observation terms o_t, s_t, targets and the newest-first history h_t (§III-B, §III-C)."""

from __future__ import annotations

import numpy as np

from forceloco.env import layout
from forceloco.env.config import NoiseConfig
from forceloco.env.rng import RandomSource
from forceloco.robot import go1


def policy_obs(
    ang_vel: np.ndarray,
    gravity: np.ndarray,
    joint_pos: np.ndarray,
    joint_vel: np.ndarray,
    last_action: np.ndarray,
    command: np.ndarray,
) -> np.ndarray:
    """o_t (N, 45) in layout.POLICY order; joint angles relative to q_nominal."""
    return np.concatenate(
        [ang_vel, gravity, joint_pos - go1.Q_NOMINAL, joint_vel, last_action, command], axis=1
    )


def noise_half_widths(cfg: NoiseConfig) -> np.ndarray:
    """(45,) uniform noise half-widths per o_t coordinate; zero where no noise applies."""
    widths = np.zeros(layout.POLICY.size)
    for name in ("ang_vel", "gravity", "joint_pos", "joint_vel"):
        widths[layout.POLICY.slice(name)] = getattr(cfg, name)
    return widths if cfg.enabled else np.zeros_like(widths)


def add_noise(obs: np.ndarray, half_widths: np.ndarray, rng: RandomSource) -> np.ndarray:
    """obs + U(−w, w) per coordinate."""
    if not half_widths.any():
        return obs.copy()
    return obs + rng.uniform(-1.0, 1.0, size=obs.shape) * half_widths


class History:
    """h_t = [o_t; o_{t−1}; …; o_{t−H+1}] (N, 450), newest first; reset envs are filled with
    their first observation."""

    def __init__(self, n: int, obs_size: int = layout.POLICY.size, length: int = layout.HISTORY_LENGTH):
        self.obs_size = obs_size
        self.length = length
        self.buffer = np.zeros((n, obs_size * length), dtype=np.float32)

    def push(self, obs: np.ndarray, reset: np.ndarray | None = None) -> np.ndarray:
        """Shift by one observation, insert `obs` (N, 45) newest; fill rows where `reset`.

        Returns a new array each call, so earlier returned histories never change."""
        k = self.obs_size
        new = np.empty_like(self.buffer)
        new[:, k:] = self.buffer[:, :-k]
        new[:, :k] = obs
        if reset is not None and reset.any():
            new[reset] = np.tile(obs[reset], (1, self.length))
        self.buffer = new
        return new
