"""Table II reward terms, one function each, and the total r = max(0, Δt·Σ w_j r_j) (§III-F).

Every term maps a Snapshot (and the term constants) to (N,) unweighted values r_j; its weight
w_j lives in `RewardWeights` under the same name, so adding a term is one function plus one
number.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields

import numpy as np

from forceloco.env.config import RewardParams, RewardWeights
from forceloco.env.snapshot import Snapshot
from forceloco.robot import go1

Term = Callable[[Snapshot, RewardParams, np.ndarray], np.ndarray]


def is_moving_command(command: np.ndarray, threshold: float) -> np.ndarray:
    """(N,) bool: planar command norm above `threshold` m/s (𝟙_move cmd; its negation 𝟙_zero)."""
    return np.linalg.norm(command[:, :2], axis=1) > threshold


def tracking_lin_vel(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    err = np.sum((s.command[:, :2] - s.base_lin_vel[:, :2]) ** 2, axis=1)
    return np.exp(-p.tracking_sharpness * err)


def tracking_ang_vel(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.exp(-p.tracking_sharpness * (s.command[:, 2] - s.base_ang_vel[:, 2]) ** 2)


def alive(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.ones_like(s.base_height)


def base_height(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return (p.nominal_height - s.base_height) ** 2


def orientation(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.sum(s.gravity[:, :2] ** 2, axis=1)


def foot_position(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    """ctx: nominal foot xy (4, 2) m in the same yaw-aligned, base-centred frame."""
    return np.sum((s.foot_xy - ctx) ** 2, axis=(1, 2))


def lin_vel_z(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return s.base_lin_vel[:, 2] ** 2


def ang_vel_xy(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.sum(s.base_ang_vel[:, :2] ** 2, axis=1)


def action_rate(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.sum((s.actions - s.last_actions) ** 2, axis=1)


def torques(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.sum(s.torques**2, axis=1)


def joint_acc(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.sum(s.joint_acc**2, axis=1)


def stand_still(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    zero_cmd = ~is_moving_command(s.command, ctx)
    return np.sum(np.abs(go1.Q_NOMINAL - s.joint_pos), axis=1) * zero_cmd


def feet_air_time(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    moving = is_moving_command(s.command, ctx)
    return np.sum((s.touchdown_air_time - p.air_time_target) * s.first_contact, axis=1) * moving


def foot_slip(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.sum(np.linalg.norm(s.foot_vel, axis=2) * s.contact, axis=1)


def joint_limit(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    """ctx: (2, 12) soft lower and upper limits, rad."""
    below = np.clip(ctx[0] - s.joint_pos, 0.0, None)
    above = np.clip(s.joint_pos - ctx[1], 0.0, None)
    return np.sum(below + above, axis=1)


def collision(s: Snapshot, p: RewardParams, ctx: np.ndarray) -> np.ndarray:
    return np.sum(s.collision_force > p.collision_threshold, axis=1).astype(float)


#: every Table II term by name (the names of RewardWeights' fields)
TERMS: dict[str, Term] = {f.name: globals()[f.name] for f in fields(RewardWeights)}


class RewardFunction:
    """Weighted sum of the active terms; keeps the per-term Δt·w_j·r_j of the last call."""

    def __init__(
        self,
        weights: RewardWeights,
        params: RewardParams,
        dt: float,
        nominal_foot_xy: np.ndarray,
        zero_threshold: float,
    ):
        self.dt = dt
        self.params = params
        self.weights = {n: w for n in TERMS if (w := getattr(weights, n)) != 0.0}
        soft = np.stack(go1.soft_joint_limits(params.soft_limit_fraction))
        self.contexts = {
            "foot_position": nominal_foot_xy,
            "joint_limit": soft,
            "stand_still": zero_threshold,
            "feet_air_time": zero_threshold,
        }

    def terms(self, s: Snapshot) -> dict[str, np.ndarray]:
        """Unweighted r_j (N,) of every active term."""
        return {n: TERMS[n](s, self.params, self.contexts.get(n)) for n in self.weights}

    def __call__(self, s: Snapshot) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(total reward (N,), {term: Δt·w_j·r_j (N,)})."""
        raw = self.terms(s)
        scaled = {n: self.dt * self.weights[n] * r for n, r in raw.items()}
        total = np.maximum(0.0, sum(scaled.values()))
        return total, scaled
