"""Offline heading reference of the leash trials (§IV-F, Fig. 10)."""

from __future__ import annotations

import numpy as np

from forceloco.errors import UsageError

THRESHOLD = 6.0  # N: below it the force gives no direction
SMOOTHING = 0.5


def bidirectional_smooth(x: np.ndarray, alpha: float = SMOOTHING) -> np.ndarray:
    """Exponential smoothing y_t = α x_t + (1 − α) y_{t−1} run forward, then backward over the
    result (zero phase lag), along axis 0; each pass starts at its first sample."""
    if not 0.0 < alpha <= 1.0:
        raise UsageError(f"the smoothing coefficient must lie in (0, 1], got {alpha}")
    y = np.array(x, dtype=float)
    for order in (slice(None), slice(None, None, -1)):
        view = y[order]
        for t in range(1, len(view)):
            view[t] = alpha * view[t] + (1.0 - alpha) * view[t - 1]
    return y


def heading_reference(
    yaw: np.ndarray,
    force_xy: np.ndarray,
    threshold: float = THRESHOLD,
    alpha: float = SMOOTHING,
) -> np.ndarray:
    """Heading reference (T,), rad, unwrapped: measured yaw (T,) plus atan2(f̂_y, f̂_x) of the
    base-frame force (T, 2) where ‖f̂‖ > threshold (N), else the measured yaw; then unwrapped and
    bidirectionally smoothed."""
    yaw = np.asarray(yaw, dtype=float)
    f = np.asarray(force_xy, dtype=float)
    if f.shape != (*yaw.shape, 2) or yaw.ndim != 1:
        raise UsageError(f"need yaw (T,) and force_xy (T, 2), got {yaw.shape} and {f.shape}")
    pull = np.hypot(f[:, 0], f[:, 1]) > threshold
    raw = yaw + np.where(pull, np.arctan2(f[:, 1], f[:, 0]), 0.0)
    return bidirectional_smooth(np.unwrap(raw), alpha)
