"""Table II reward terms, one function each, and the total r = max(0, Δt·Σ w_j r_j) (§III-F).

Every term maps a Snapshot and the RewardContext to (N,) unweighted values r_j; its weight
w_j lives in `RewardWeights` under the same name, so adding a term is one function plus one
number.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from forceloco.env.config import RewardParams, RewardWeights
from forceloco.env.snapshot import Snapshot
from forceloco.robot import go1


@dataclass(frozen=True)
class RewardContext:
    """What the terms read besides the snapshot: their constants and the robot's facts."""

    params: RewardParams
    nominal_foot_xy: np.ndarray  # (4, 2) m, base-centred, yaw-aligned frame at q_nominal
    soft_lower: np.ndarray  # (12,) rad, soft joint limits (a fraction of the range)
    soft_upper: np.ndarray  # (12,) rad
    zero_threshold: float  # m/s: planar commands below this are a standing command

    @classmethod
    def build(cls, params: RewardParams, nominal_foot_xy: np.ndarray, zero_threshold: float) -> RewardContext:
        lower, upper = go1.soft_joint_limits(params.soft_limit_fraction)
        return cls(params, np.asarray(nominal_foot_xy), lower, upper, zero_threshold)


Term = Callable[[Snapshot, RewardContext], np.ndarray]


def is_moving_command(command: np.ndarray, threshold: float) -> np.ndarray:
    """(N,) bool: planar command norm above `threshold` m/s (𝟙_move cmd; its negation 𝟙_zero)."""
    return np.linalg.norm(command[:, :2], axis=1) > threshold


def tracking_lin_vel(s: Snapshot, c: RewardContext) -> np.ndarray:
    err = np.sum((s.command[:, :2] - s.base_lin_vel[:, :2]) ** 2, axis=1)
    return np.exp(-c.params.tracking_sharpness * err)


def tracking_ang_vel(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.exp(-c.params.tracking_sharpness * (s.command[:, 2] - s.base_ang_vel[:, 2]) ** 2)


def alive(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.ones_like(s.base_height)


def base_height(s: Snapshot, c: RewardContext) -> np.ndarray:
    return (c.params.nominal_height - s.base_height) ** 2


def orientation(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.sum(s.gravity[:, :2] ** 2, axis=1)


def foot_position(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.sum((s.foot_xy - c.nominal_foot_xy) ** 2, axis=(1, 2))


def lin_vel_z(s: Snapshot, c: RewardContext) -> np.ndarray:
    return s.base_lin_vel[:, 2] ** 2


def ang_vel_xy(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.sum(s.base_ang_vel[:, :2] ** 2, axis=1)


def action_rate(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.sum((s.actions - s.last_actions) ** 2, axis=1)


def torques(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.sum(s.torques**2, axis=1)


def joint_acc(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.sum(s.joint_acc**2, axis=1)


def stand_still(s: Snapshot, c: RewardContext) -> np.ndarray:
    zero_cmd = ~is_moving_command(s.command, c.zero_threshold)
    return np.sum(np.abs(go1.Q_NOMINAL - s.joint_pos), axis=1) * zero_cmd


def feet_air_time(s: Snapshot, c: RewardContext) -> np.ndarray:
    moving = is_moving_command(s.command, c.zero_threshold)
    return np.sum((s.touchdown_air_time - c.params.air_time_target) * s.first_contact, axis=1) * moving


def foot_slip(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.sum(np.linalg.norm(s.foot_vel, axis=2) * s.contact, axis=1)


def joint_limit(s: Snapshot, c: RewardContext) -> np.ndarray:
    below = np.clip(c.soft_lower - s.joint_pos, 0.0, None)
    above = np.clip(s.joint_pos - c.soft_upper, 0.0, None)
    return np.sum(below + above, axis=1)


def collision(s: Snapshot, c: RewardContext) -> np.ndarray:
    return np.sum(s.collision_force > c.params.collision_threshold, axis=1).astype(float)


#: every Table II term by name (the names of RewardWeights' fields)
TERMS: dict[str, Term] = {f.name: globals()[f.name] for f in fields(RewardWeights)}


class RewardFunction:
    """Weighted sum of the active terms; keeps the per-term Δt·w_j·r_j of the last call."""

    def __init__(self, weights: RewardWeights, context: RewardContext, dt: float):
        self.dt = dt
        self.context = context
        self.weights = {n: w for n in TERMS if (w := getattr(weights, n)) != 0.0}

    def terms(self, s: Snapshot) -> dict[str, np.ndarray]:
        """Unweighted r_j (N,) of every active term."""
        return {n: TERMS[n](s, self.context) for n in self.weights}

    def __call__(self, s: Snapshot) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(total reward (N,), {term: Δt·w_j·r_j (N,)})."""
        raw = self.terms(s)
        scaled = {n: self.dt * self.weights[n] * r for n, r in raw.items()}
        total = np.maximum(0.0, sum(scaled.values()))
        return total, scaled
