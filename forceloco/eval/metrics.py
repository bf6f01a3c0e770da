"""Per-time-step error metrics, the IQR outlier filter and pooled scores (§IV-C, eqs. (11)–(13)).

Arrays are (T, N, ·): T time steps, N robots of one condition.
"""

from __future__ import annotations

import math

import numpy as np

from forceloco.errors import UsageError

IQR_FACTOR = 1.5


def d_vel(command: np.ndarray, lin_vel: np.ndarray, ang_vel_z: np.ndarray) -> np.ndarray:
    """(T,) sqrt((1/3N)·Σ_i(‖δv_xy‖² + δω_z²)); command (T, N, 3), lin_vel (T, N, ≥2) m/s base
    frame, ang_vel_z (T, N) rad/s."""
    err = np.sum((command[..., :2] - lin_vel[..., :2]) ** 2, axis=-1) + (command[..., 2] - ang_vel_z) ** 2
    return np.sqrt(err.mean(axis=1) / 3.0)


def d_ori(gravity: np.ndarray) -> np.ndarray:
    """(T,) sqrt((1/N)·Σ_i‖g_xy‖²) from projected gravity (T, N, 3)."""
    return np.sqrt(np.sum(gravity[..., :2] ** 2, axis=-1).mean(axis=1))


def d_force(estimate: np.ndarray, force: np.ndarray) -> np.ndarray:
    """(T,) componentwise RMSE sqrt((1/3N)·Σ_i‖ξ̂ − ξ‖²), N; both (T, N, 3) base frame."""
    return np.sqrt(np.sum((estimate - force) ** 2, axis=-1).mean(axis=1) / 3.0)


def iqr_filter(values: np.ndarray, factor: float = IQR_FACTOR) -> np.ndarray:
    """The values inside [Q1 − f·IQR, Q3 + f·IQR] (outliers over time removed)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return values
    q1, q3 = np.percentile(values, [25, 75])
    spread = factor * (q3 - q1)
    return values[(values >= q1 - spread) & (values <= q3 + spread)]


def pooled_score(per_condition: list[np.ndarray]) -> float:
    """E = sqrt(mean of squared per-time errors pooled over conditions), each IQR-filtered."""
    kept = np.concatenate([iqr_filter(v) for v in per_condition])
    return float(np.sqrt(np.mean(kept**2)))


def relative_reduction(ours: float, base: float) -> float:
    """1 − E_ours / E_base (positive: ours has less error)."""
    return 1.0 - ours / base


def survival_rate(fell: np.ndarray) -> float:
    """Share of robots (N,) that completed the rollout without a fall or overturn."""
    return float(1.0 - np.mean(fell))


def wilson_interval(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval (95 % at z = 1.96) of a success rate, as fractions 0–1."""
    if trials <= 0:
        raise UsageError(f"a rate needs at least one trial, got {trials}")
    p = successes / trials
    denom = 1.0 + z**2 / trials
    centre = (p + z**2 / (2 * trials)) / denom
    half = z * np.sqrt(p * (1 - p) / trials + z**2 / (4 * trials**2)) / denom
    return float(centre - half), float(centre + half)


def sign_test_p(wins: int, losses: int) -> float:
    """Two-sided p-value of the exact sign test that paired comparisons favour either side:
    `wins` and `losses` out of wins + losses (ties left out), binomial with p = 1/2; 1.0 when
    there are none."""
    n = wins + losses
    if min(wins, losses) < 0:
        raise UsageError(f"counts must be non-negative, got {wins} and {losses}")
    tail = sum(math.comb(n, i) for i in range(max(wins, losses), n + 1))
    return min(1.0, 2 * tail / 2**n)  # exact integers: n runs to thousands of robots


def discordant(a: np.ndarray, b: np.ndarray) -> tuple[int, int]:
    """Paired outcomes a, b (R,) bool (robot r of one method against robot r of the other, on
    the same random draws): the robots where only a succeeds and where only b does. The sign
    test over these two counts is the exact McNemar test."""
    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    if a.shape != b.shape:
        raise UsageError(f"paired outcomes need one shape, got {a.shape} and {b.shape}")
    return int((a & ~b).sum()), int((~a & b).sum())


def pack_outcomes(flags: np.ndarray) -> str:
    """Per-robot booleans (R,) as a hex string, 8 robots a byte: compact enough for a JSON part."""
    return np.packbits(np.asarray(flags, dtype=bool)).tobytes().hex()


def unpack_outcomes(text: str, robots: int) -> np.ndarray:
    """The (robots,) bool array `pack_outcomes` wrote as `text`."""
    bits = np.unpackbits(np.frombuffer(bytes.fromhex(text), dtype=np.uint8))
    if not 0 <= bits.size - robots < 8:
        raise UsageError(f"outcomes of {bits.size} robots cannot hold {robots}")
    return bits[:robots].astype(bool)
