"""The guidance layer around the leash map (eq. (9)) that a deployment needs.

Eq. (9) alone turns the estimate's tick-to-tick jitter into full-scale yaw commands and a
pull from behind into backing up. Around it, each part configurable (docs/design.md, Leash
guidance): (1) a first-order low-pass filter of ξ̂_xy, its state turned with the fast part
of the robot's own measured yaw rate; (2) hysteresis at the dead-zone edge;
(3) a pull from behind turns the robot round in place, in a direction latched when the pull
goes behind; (4) inside the dead zone, a weaker pull well off the heading turns the robot in
place to face it, so it faces the handle before the pull grows; (5) a small yaw deadband;
(6) a feed-forward of the rate at which the pull turns in the world, so a sustained turn is
followed without a steady heading lag; (7) clipping to the trained ranges and per-tick rate
limits. With every part off it
reproduces eq. (9) (plus clipping) exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceloco.config import require
from forceloco.env.spatial import rotate_xy
from forceloco.interaction.leash import DEAD_ZONE, GAINS, leash_command


@dataclass(frozen=True)
class GuidanceConfig:
    """Guidance parameters; defaults on (docs/design.md, Leash guidance)."""

    #: low-pass time constant on ξ̂_xy, s (0 = off). Twice the estimator's own: the filter's
    #: 10–90 % rise time is 2.2 τ = 0.44 s against the estimator's measured 0.22 s. At τ = 0.1 s
    #: the walking jitter of the cpu recipe's checkpoint still flipped the yaw command up to
    #: 2.5 times per second (docs/design.md, Leash guidance)
    filter_tau_s: float = 0.2
    #: each tick the filters' states turn by −ω_fast·dt, ω_fast the robot's measured yaw rate
    #: (gyro z) less its own low-pass of this time constant, s (0 = off, inf = all of it). A
    #: pull that holds still in the world then reaches the map without the filter's lag while
    #: the robot swings towards it (unturned, that lag made the heading loop weave at ≈ 0.4 Hz);
    #: a sustained turn, which the pull shares with a handle walking round, is not turned, so
    #: the filter does not lag it by ω_z·τ (docs/design.md, Leash guidance)
    turn_highpass_s: float = 1.5
    #: half-width of the hysteresis band around the dead zone F_d, N (0 = off): guidance starts
    #: above F_d + h and stops below F_d − h
    hysteresis_n: float = 2.0
    #: a pull whose direction is more than this far from straight ahead counts as from behind,
    #: degrees (180 = off); it turns the robot round in place instead of backing it up
    behind_deg: float = 120.0
    #: the latch releases once the pull is back within this angle of ahead, degrees
    behind_release_deg: float = 60.0
    #: inside the dead zone, a pull above this, N, turns the robot in place to face it
    #: (ω_z = K3·angle, no translation) while it is more than `face_deg` off ahead (inf = off).
    #: Above the estimate's standing noise (≈ 1.4 N RMSE), below F_d: a handle that walks
    #: round the robot gives it a direction before the pull is strong enough to walk on
    face_n: float = 5.0
    #: the facing turn starts when the pull is more than this off ahead, degrees …
    face_deg: float = 20.0
    #: … and stops once it is within this, degrees
    face_release_deg: float = 5.0
    #: the facing turn reads ξ̂_xy through a slower low-pass, time constant s: a pull that
    #: persists, not the estimate's swing while the robot stands and sways
    face_tau_s: float = 1.0
    #: while guided, the pull's angle from ahead shrinks by this before ω_z = K3·angle,
    #: degrees (0 = off): the filtered estimate's sideways jitter on a pull from ahead stays
    #: inside it, so the yaw command stops flipping sign, for at most this much heading error
    yaw_deadband_deg: float = 3.0
    #: while guided, ω_z adds the rate at which the pull turns in the world, rad/s: the gyro's
    #: yaw rate plus the rate of change of the filtered pull's angle from ahead, through a
    #: low-pass of this time constant, s (0 = off). K3·angle alone trails a handle that walks
    #: round the robot at Ω by Ω/K3 (6.7° at 0.58 rad/s); a pull that holds still in the world
    #: adds nothing, however fast the robot turns towards it (docs/design.md, Leash guidance)
    turn_feedforward_s: float = 3.0
    #: largest change per second of (v_x m/s, v_y m/s, ω_z rad/s) (inf = off)
    rate_limits: tuple[float, float, float] = (2.0, 2.0, 4.0)

    def __post_init__(self) -> None:
        require(self.filter_tau_s >= 0.0, f"filter_tau_s must be ≥ 0 s, got {self.filter_tau_s}")
        require(self.turn_highpass_s >= 0.0, f"turn_highpass_s must be ≥ 0 s, got {self.turn_highpass_s}")
        require(0.0 <= self.hysteresis_n < DEAD_ZONE, f"hysteresis_n must lie in [0, {DEAD_ZONE}) N")
        require(
            0.0 < self.behind_release_deg <= self.behind_deg <= 180.0,
            "need 0 < behind_release_deg ≤ behind_deg ≤ 180",
        )
        require(self.face_n > 0.0, f"face_n must be > 0 N (inf = off), got {self.face_n}")
        require(
            0.0 <= self.yaw_deadband_deg < 90.0,
            f"yaw_deadband_deg must lie in [0, 90), got {self.yaw_deadband_deg}",
        )
        require(
            self.turn_feedforward_s >= 0.0,
            f"turn_feedforward_s must be ≥ 0 s (0 = off), got {self.turn_feedforward_s}",
        )
        require(self.face_tau_s >= 0.0, f"face_tau_s must be ≥ 0 s, got {self.face_tau_s}")
        require(
            0.0 <= self.face_release_deg <= self.face_deg <= 180.0,
            "need 0 ≤ face_release_deg ≤ face_deg ≤ 180",
        )
        require(all(r > 0.0 for r in self.rate_limits), "rate_limits must be > 0")


#: every part off: eq. (9) exactly, clipped to the trained ranges
PAPER = GuidanceConfig(
    filter_tau_s=0.0,
    turn_highpass_s=0.0,
    hysteresis_n=0.0,
    behind_deg=180.0,
    behind_release_deg=180.0,
    face_n=math.inf,
    yaw_deadband_deg=0.0,
    turn_feedforward_s=0.0,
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
        self.slow = np.zeros(2)  # ξ̂_xy through the facing turn's slower filter, N
        self.engaged = False  # outside the dead zone (with hysteresis)
        self.turn = 0.0  # latched turn direction (±1) while the pull is behind, else 0
        self.facing = False  # turning in place towards a pull inside the dead zone
        self.sustained_rate = np.zeros(1)  # the gyro's yaw rate through the turn's low-pass, rad/s
        self.pull_angle: float | None = None  # the guided pull's angle from ahead last tick, rad
        self.pull_rate = np.zeros(1)  # the pull's turn rate in the world, low-passed, rad/s
        self.command = np.zeros(3)

    def _low_pass(self, state: np.ndarray, force_xy: np.ndarray, tau: float) -> np.ndarray:
        """One step of a first-order low-pass of time constant `tau` s (0: none)."""
        return force_xy.copy() if tau == 0.0 else state + self.dt / (tau + self.dt) * (force_xy - state)

    def _engaged(self, magnitude: float) -> bool:
        h = self.cfg.hysteresis_n
        if h == 0.0:
            return magnitude > DEAD_ZONE  # eq. (9): the dead zone is inclusive
        if self.engaged:
            return magnitude >= DEAD_ZONE - h
        return magnitude > DEAD_ZONE + h

    def _target(self, f: np.ndarray, yaw_rate: float) -> np.ndarray:
        """Unlimited command for the filtered force `f` and the gyro's yaw rate, rad/s."""
        self.engaged = self._engaged(float(np.hypot(*f)))
        if not self.engaged:
            self.turn = 0.0
            self._track_pull(None, yaw_rate)
            return self._face(self.slow)
        self.facing = False
        angle = math.degrees(math.atan2(f[1], f[0]))
        if self.turn == 0.0 and abs(angle) > self.cfg.behind_deg:
            self.turn = 1.0 if angle >= 0.0 else -1.0  # turn towards the side the pull came round
        elif self.turn != 0.0 and abs(angle) < self.cfg.behind_release_deg:
            self.turn = 0.0
        if self.turn != 0.0:
            self._track_pull(None, yaw_rate)
            return np.array([0.0, 0.0, self.turn * self.limits[2]])  # round in place
        command = leash_command(f, dead_zone=0.0, gains=GAINS)
        yaw_angle = command[2] / GAINS[2]  # eq. (9)'s atan2, in (−π, π]
        shrunk = max(abs(yaw_angle) - math.radians(self.cfg.yaw_deadband_deg), 0.0)
        command[2] = GAINS[2] * math.copysign(shrunk, yaw_angle) + self._track_pull(yaw_angle, yaw_rate)
        return command

    def _track_pull(self, angle: float | None, yaw_rate: float) -> float:
        """The feed-forward yaw rate, rad/s, for the guided pull at `angle` rad from ahead this
        tick (None: not guided, which restarts it at 0): the low-pass of the pull's turn rate
        in the world, gyro `yaw_rate` (rad/s) plus the angle's change per tick."""
        tau = self.cfg.turn_feedforward_s
        if angle is None or tau == 0.0:
            self.pull_angle, self.pull_rate = None, np.zeros(1)
            return 0.0
        if self.pull_angle is not None:
            change = math.remainder(angle - self.pull_angle, math.tau)  # wrapped to [−π, π]
            rate = np.array([yaw_rate + change / self.dt])
            self.pull_rate = self._low_pass(self.pull_rate, rate, tau)
        self.pull_angle = angle
        return float(self.pull_rate[0])

    def _face(self, f: np.ndarray) -> np.ndarray:
        """Inside the dead zone: turn in place towards a pull `f` (slowly filtered) of more
        than face_n N that lies more than face_deg off ahead, until it is within
        face_release_deg."""
        c = self.cfg
        angle = math.degrees(math.atan2(f[1], f[0]))
        if float(np.hypot(*f)) <= c.face_n:
            self.facing = False
        elif self.facing:
            self.facing = abs(angle) > c.face_release_deg
        else:
            self.facing = abs(angle) > c.face_deg
        if not self.facing:
            return np.zeros(3)
        return np.array([0.0, 0.0, GAINS[2] * math.radians(angle)])

    def _turn(self, yaw_rate: float) -> None:
        """Rotate the filters' states by the fast part of the robot's own turn this tick."""
        rate = np.array([yaw_rate])
        self.sustained_rate = self._low_pass(self.sustained_rate, rate, self.cfg.turn_highpass_s)  # inf: 0
        angle = (rate - self.sustained_rate) * self.dt
        self.force, self.slow = rotate_xy(np.stack([self.force, self.slow])[None], angle)[0]  # by −ω·dt

    def __call__(self, force_xy: np.ndarray, yaw_rate: float) -> np.ndarray:
        """Command for this tick from ξ̂_xy (2,), N, base frame, and the measured yaw rate
        (gyro z, rad/s, base frame)."""
        force_xy = np.asarray(force_xy, dtype=float)
        yaw_rate = float(yaw_rate)
        self._turn(yaw_rate)
        self.force = self._low_pass(self.force, force_xy, self.cfg.filter_tau_s)
        self.slow = self._low_pass(self.slow, force_xy, self.cfg.face_tau_s)
        target = np.clip(self._target(self.force, yaw_rate), -self.limits, self.limits)
        step = np.asarray(self.cfg.rate_limits) * self.dt
        limited = self.command + np.clip(target - self.command, -step, step)
        self.command = np.where(np.isinf(step), target, limited)
        return self.command.copy()
