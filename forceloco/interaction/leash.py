"""The leash command map M (eq. 9) and its local force-to-command sensitivity (Lemma 1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forceloco.env.config import CommandConfig
from forceloco.errors import UsageError

DEAD_ZONE = 10.0  # N, F_d
#: (K1, K2) m s⁻¹ N⁻¹ and K3 s⁻¹, the deployed gains (§IV-F)
GAINS = (0.05, 0.05, 5.0)


def trained_limits(cfg: CommandConfig) -> tuple[float, float, float]:
    """Half-ranges (v_x m/s, v_y m/s, ω_z rad/s) of the commands a run's config trained on."""
    return (cfg.lin_vel_x, cfg.lin_vel_y, cfg.ang_vel_z)


def leash_command(
    force_xy: np.ndarray,
    *,
    dead_zone: float = DEAD_ZONE,
    gains: tuple[float, float, float] = GAINS,
    limits: tuple[float, float, float] | None = None,
) -> np.ndarray:
    """Commands (..., 3) = (v_x m/s, v_y m/s, ω_z rad/s) from horizontal base-frame forces (..., 2), N.

    Zero where ‖f̂‖ ≤ dead_zone; else (K1 f̂_x, K2 f̂_y, K3 atan2(f̂_y, f̂_x)), the angle in (−π, π].
    `limits` clips each component to ±limit (e.g. a run's `trained_limits(cfg.env.commands)`);
    None leaves them unclipped.
    """
    f = np.asarray(force_xy, dtype=float)
    if f.shape[-1:] != (2,):
        raise UsageError(f"force_xy must end in a (f_x, f_y) axis of size 2, got shape {f.shape}")
    fx, fy = f[..., 0], f[..., 1]
    # atan2 gives −π for (−x, −0.0); (−π, π] wants +π there
    angle = np.arctan2(fy, fx)
    angle = np.where(angle == -np.pi, np.pi, angle)
    k1, k2, k3 = gains
    cmd = np.stack([k1 * fx, k2 * fy, k3 * angle], axis=-1)
    cmd = np.where((np.hypot(fx, fy) > dead_zone)[..., None], cmd, 0.0)
    if limits is not None:
        high = np.asarray(limits, dtype=float)
        cmd = np.clip(cmd, -high, high)
    return cmd


@dataclass(frozen=True)
class CommandErrorBounds:
    """Lemma 1: worst command differences for force errors ‖e‖ ≤ ε_f when f_x ≥ F_*."""

    planar: float  # m/s, ‖Δv_xy‖ ≤ max(|K1|, |K2|) ε_f
    yaw_rate: float  # rad/s, |Δω_z| ≤ |K3| ε_f / (F_* − ε_f)


def command_error_bounds(
    error_budget: float,
    forward_force: float,
    *,
    dead_zone: float = DEAD_ZONE,
    gains: tuple[float, float, float] = GAINS,
) -> CommandErrorBounds:
    """Lemma 1's bounds for error budget ε_f (N) and forward-force lower bound F_* (N).

    The Lemma assumes F_* > F_d + ε_f (the map stays active along the error segment)."""
    if error_budget <= 0:
        raise UsageError(f"the error budget ε_f must be positive, got {error_budget}")
    if forward_force <= dead_zone + error_budget:
        raise UsageError(
            f"Lemma 1 needs F_* > F_d + ε_f = {dead_zone + error_budget:g} N, got F_* = {forward_force:g} N"
        )
    k1, k2, k3 = gains
    return CommandErrorBounds(
        planar=max(abs(k1), abs(k2)) * error_budget,
        yaw_rate=abs(k3) * error_budget / (forward_force - error_budget),
    )
