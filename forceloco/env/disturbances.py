"""Table III disturbances: friction, sustained base-frame forces, planar velocity pushes."""

from __future__ import annotations

import numpy as np

from forceloco.env.rng import RandomSource


def sample_friction(rng: RandomSource, n: int, bounds: tuple[float, float]) -> np.ndarray:
    """Friction coefficients (n,) from U(bounds)."""
    return rng.uniform(bounds[0], bounds[1], size=n)


def sample_force(rng: RandomSource, n: int, force_max: float) -> np.ndarray:
    """Base-frame forces (n, 3), N: magnitude U(0, force_max), direction uniform on S²."""
    direction = rng.standard_normal((n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    return direction * rng.uniform(0.0, force_max, size=(n, 1))


def sample_push(rng: RandomSource, n: int, push_max: float) -> np.ndarray:
    """World-frame base velocity changes (n, 3), m/s: planar, magnitude U(0, push_max),
    uniformly random horizontal direction."""
    angle = rng.uniform(-np.pi, np.pi, size=n)
    speed = rng.uniform(0.0, push_max, size=n)
    return np.stack([speed * np.cos(angle), speed * np.sin(angle), np.zeros(n)], axis=1)


class Schedule:
    """Per-env countdown in control steps; `due()` gives the envs whose event fires now.

    Each env has its own period (inf disables it) and phase, so events are staggered.
    """

    def __init__(self, n: int, period_steps: float, rng: RandomSource, stagger: bool):
        self.period = np.full(n, float(period_steps))
        self.remaining = self.period.copy()
        if stagger and np.isfinite(period_steps):
            self.remaining = rng.uniform(1.0, max(float(period_steps), 1.0), size=n)

    def due(self) -> np.ndarray:
        """Advance one step; return the ids that fire and restart their countdown."""
        self.remaining -= 1.0
        ids = np.flatnonzero(self.remaining <= 0.0)
        self.remaining[ids] = self.period[ids]
        return ids

    def restart(self, ids: np.ndarray) -> None:
        self.remaining[ids] = self.period[ids]

    def state_dict(self) -> dict[str, np.ndarray]:
        return {"period": self.period.copy(), "remaining": self.remaining.copy()}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        self.period[...] = state["period"]
        self.remaining[...] = state["remaining"]

    def set_period(self, ids: np.ndarray, period_steps: np.ndarray | float) -> None:
        self.period[ids] = period_steps
        self.remaining[ids] = self.period[ids]
