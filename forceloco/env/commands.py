"""Velocity command sampling and the range curriculum (§III-F, docs/design.md#command-curriculum)."""

from __future__ import annotations

import numpy as np

from forceloco.env.config import CommandConfig
from forceloco.env.rng import RandomSource


def sample_commands(rng: RandomSource, n: int, cfg: CommandConfig, scale: float) -> np.ndarray:
    """Commands (n, 3): v_x, v_y (m/s) from ±scale·range, ω_z (rad/s) from the full range.

    A `standing_share` of them is zero; planar parts with norm below `zero_threshold` become zero.
    """
    high = np.array([scale * cfg.lin_vel_x, scale * cfg.lin_vel_y, cfg.ang_vel_z])
    cmd = rng.uniform(-high, high, size=(n, 3))
    cmd[rng.random(n) < cfg.standing_share] = 0.0
    small = np.linalg.norm(cmd[:, :2], axis=1) < cfg.zero_threshold
    cmd[small, :2] = 0.0
    return cmd


def reverse_some(rng: RandomSource, current: np.ndarray, new: np.ndarray, cfg: CommandConfig) -> np.ndarray:
    """`new` commands (n, 3), where a `cfg.reversal_share` of them instead reverse `current`:
    −U(0.5, 1)·current (inside the same ranges); small planar parts become zero as in
    `sample_commands`. No draw at share 0."""
    if cfg.reversal_share <= 0.0:
        return new
    n = len(new)
    flip = rng.random(n) < cfg.reversal_share
    scale = rng.uniform(0.5, 1.0, size=n)
    out = np.where(flip[:, None], -scale[:, None] * current, new)
    out[np.linalg.norm(out[:, :2], axis=1) < cfg.zero_threshold, :2] = 0.0
    return out


class CommandCurriculum:
    """legged_gym's rule: once per episode length, raise the planar range scale by `step` when
    the mean linear-tracking reward of the episodes finished in that window exceeds
    `threshold` of its maximum (1 per step, counted over the full episode length)."""

    def __init__(self, cfg: CommandConfig, episode_steps: int):
        self.cfg = cfg
        self.scale = cfg.curriculum_start
        self.episode_steps = episode_steps
        self._steps = 0
        self._sum = 0.0
        self._count = 0

    def record(self, tracking_sums: np.ndarray) -> None:
        """Add finished episodes' summed unweighted tracking_lin_vel values."""
        self._sum += float(np.sum(tracking_sums)) / self.episode_steps
        self._count += len(tracking_sums)

    def tick(self) -> None:
        """Advance one control step; update the scale at the end of each window."""
        self._steps += 1
        if self._steps < self.episode_steps:
            return
        if self.cfg.curriculum and self._count and self._sum / self._count > self.cfg.curriculum_threshold:
            self.scale = min(1.0, self.scale + self.cfg.curriculum_step)
        self._steps, self._sum, self._count = 0, 0.0, 0

    def state_dict(self) -> dict[str, float | int]:
        return {"scale": self.scale, "steps": self._steps, "sum": self._sum, "count": self._count}

    def load_state_dict(self, state: dict[str, float | int]) -> None:
        self.scale = float(state["scale"])
        self._steps, self._sum, self._count = int(state["steps"]), float(state["sum"]), int(state["count"])
