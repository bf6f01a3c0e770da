"""The guidance layer around the leash map (eq. (9)) that a deployment needs.

Eq. (9) alone turns the estimate's tick-to-tick jitter into full-scale yaw commands and a
pull from behind into backing up. Around it, each part configurable (docs/design.md, Leash
guidance): (1) a first-order low-pass filter of ξ̂_xy; (2) hysteresis at the dead-zone edge;
(3) a pull from behind turns the robot round in place, in a direction latched when the pull
goes behind; (4) clipping to the trained ranges and per-tick rate limits. With every part
off it reproduces eq. (9) (plus clipping) exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceloco.config import require
from forceloco.interaction.leash import DEAD_ZONE, GAINS, leash_command


@dataclass(frozen=True)
class GuidanceConfig:
    """Guidance parameters; defaults on (docs/design.md, Leash guidance)."""

    #: low-pass time constant on ξ̂_xy, s (0 = off). A first-order filter's 10–90 % rise time
    #: is 2.2 τ = 0.22 s, the estimator's own measured rise time, so the filter removes jitter
    #: faster than the estimate can truly change
    filter_tau_s: float = 0.1
    #: half-width of the hysteresis band around the dead zone F_d, N (0 = off): guidance starts
    #: above F_d + h and stops below F_d − h
    hysteresis_n: float = 2.0
    #: a pull whose direction is more than this far from straight ahead counts as from behind,
    #: degrees (180 = off); it turns the robot round in place instead of backing it up
    behind_deg: float = 120.0
    #: the latch releases once the pull is back within this angle of ahead, degrees
    behind_release_deg: float = 60.0
    #: largest change per second of (v_x m/s, v_y m/s, ω_z rad/s) (inf = off)
    rate_limits: tuple[float, float, float] = (2.0, 2.0, 4.0)

    def __post_init__(self) -> None:
        require(self.filter_tau_s >= 0.0, f"filter_tau_s must be ≥ 0 s, got {self.filter_tau_s}")
        require(0.0 <= self.hysteresis_n < DEAD_ZONE, f"hysteresis_n must lie in [0, {DEAD_ZONE}) N")
        require(
            0.0 < self.behind_release_deg <= self.behind_deg <= 180.0,
            "need 0 < behind_release_deg ≤ behind_deg ≤ 180",
        )
        require(all(r > 0.0 for r in self.rate_limits), "rate_limits must be > 0")


#: every part off: eq. (9) exactly, clipped to the trained ranges
PAPER = GuidanceConfig(
    filter_tau_s=0.0,
    hysteresis_n=0.0,
    behind_deg=180.0,
    behind_release_deg=180.0,
    rate_limits=(math.inf, math.inf, math.inf),
)


class Guidance:
    """Stateful map from the estimated horizontal force ξ̂_xy (2,), N, base frame, to the
    command (v_x m/s, v_y m/s, ω_z rad/s), one call per control tick of `dt` s."""

    def __init__(self, cfg: GuidanceConfig, limits: tuple[float, float, float], dt: float):
        self.cfg, self.limits, self.dt = cfg, np.asarray(limits, dtype=float), dt
        self.reset()

    def reset(self) -> None:
        self.force = np.zeros(2)  # filtered ξ̂_xy, N
        self.engaged = False  # outside the dead zone (with hysteresis)
        self.turn = 0.0  # latched turn direction (±1) while the pull is behind, else 0
        self.command = np.zeros(3)

    def _filter(self, force_xy: np.ndarray) -> np.ndarray:
        tau, force_xy = self.cfg.filter_tau_s, np.asarray(force_xy, dtype=float)
        if tau == 0.0:
            self.force = force_xy.copy()
        else:
            self.force = self.force + self.dt / (tau + self.dt) * (force_xy - self.force)
        return self.force

    def _engaged(self, magnitude: float) -> bool:
        h = self.cfg.hysteresis_n
        if h == 0.0:
            return magnitude > DEAD_ZONE  # eq. (9): the dead zone is inclusive
        if self.engaged:
            return magnitude >= DEAD_ZONE - h
        return magnitude > DEAD_ZONE + h

    def _target(self, f: np.ndarray) -> np.ndarray:
        """Unlimited command for the filtered force `f`."""
        self.engaged = self._engaged(float(np.hypot(*f)))
        if not self.engaged:
            self.turn = 0.0
            return np.zeros(3)
        angle = math.degrees(math.atan2(f[1], f[0]))
        if self.turn == 0.0 and abs(angle) > self.cfg.behind_deg:
            self.turn = 1.0 if angle >= 0.0 else -1.0  # turn towards the side the pull came round
        elif self.turn != 0.0 and abs(angle) < self.cfg.behind_release_deg:
            self.turn = 0.0
        if self.turn != 0.0:
            return np.array([0.0, 0.0, self.turn * self.limits[2]])  # round in place
        return leash_command(f, dead_zone=0.0, gains=GAINS)

    def __call__(self, force_xy: np.ndarray) -> np.ndarray:
        target = np.clip(self._target(self._filter(force_xy)), -self.limits, self.limits)
        step = np.asarray(self.cfg.rate_limits) * self.dt
        limited = self.command + np.clip(target - self.command, -step, step)
        self.command = np.where(np.isinf(step), target, limited)
        return self.command.copy()
