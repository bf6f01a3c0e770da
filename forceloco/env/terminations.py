"""Episode ends (docs/design.md#falls): falls and overturns terminate; time-outs are flagged separately."""

from __future__ import annotations

import numpy as np


def fallen(base_contact_force: np.ndarray, threshold: float) -> np.ndarray:
    """(N,) bool: any termination-body (trunk) contact force (N, K, 3) above `threshold` N."""
    return (np.linalg.norm(base_contact_force, axis=2) > threshold).any(axis=1)


def overturned(gravity: np.ndarray, tilt_limit: float) -> np.ndarray:
    """(N,) bool: projected gravity z above `tilt_limit` (−0.5 ≈ 60° tilt)."""
    return gravity[:, 2] > tilt_limit


def timed_out(episode_step: np.ndarray, max_steps: int) -> np.ndarray:
    """(N,) bool: the episode reached its length (bootstrapped in PPO, not terminal)."""
    return episode_step >= max_steps
