"""Environment configuration: one frozen dataclass per concern, defaults from the paper (docs/design.md)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from forceloco.config import require
from forceloco.errors import UsageError
from forceloco.robot import go1

Mode = Literal["train", "eval"]


@dataclass(frozen=True)
class RewardWeights:
    """Table II weights w_j; the total is r = max(0, Δt·Σ w_j r_j). Zero disables a term."""

    tracking_lin_vel: float = 1.0
    tracking_ang_vel: float = 0.5
    alive: float = 0.5
    base_height: float = -50.0
    orientation: float = -5.0
    foot_position: float = -10.0
    lin_vel_z: float = -2.0
    ang_vel_xy: float = -0.05
    action_rate: float = -0.02
    torques: float = -2.5e-4
    joint_acc: float = -2.5e-7
    stand_still: float = -1.0
    feet_air_time: float = 0.5
    foot_slip: float = -0.2
    joint_limit: float = -10.0
    collision: float = -1.0


@dataclass(frozen=True)
class RewardParams:
    """Constants inside the Table II terms."""

    tracking_sharpness: float = 4.0  # exp(−4·error²)
    nominal_height: float = go1.NOMINAL_HEIGHT  # m
    air_time_target: float = 0.5  # s
    soft_limit_fraction: float = 0.9
    contact_threshold: float = 1.0  # N, vertical foot force for c_i
    collision_threshold: float = 0.1  # N


@dataclass(frozen=True)
class NoiseConfig:
    """Uniform observation noise half-widths, physical units (docs/design.md#observations); off in
    evaluation."""

    enabled: bool = True
    ang_vel: float = 0.2  # rad/s
    gravity: float = 0.05  # unit vector components
    joint_pos: float = 0.01  # rad
    joint_vel: float = 1.5  # rad/s


@dataclass(frozen=True)
class CommandConfig:
    """Velocity commands u = (v_x, v_y, ω_z) and their curriculum (§III-F)."""

    lin_vel_x: float = 1.5  # m/s, full range ±
    lin_vel_y: float = 1.0  # m/s
    ang_vel_z: float = 1.0  # rad/s
    resample_s: float = 10.0
    standing_share: float = 0.15  # share of resamples that give a zero command
    zero_threshold: float = 0.1  # m/s: planar norms below this count as (and become) zero
    #: share of scheduled resamples that reverse the current command instead (−U(0.5, 1) × it):
    #: the braking-and-reversing transitions every observed fall came from (docs/design.md)
    reversal_share: float = 0.0
    curriculum: bool = True
    curriculum_start: float = 0.5
    curriculum_step: float = 0.1
    curriculum_threshold: float = 0.8  # of the tracking reward's maximum

    def __post_init__(self) -> None:
        for name in ("lin_vel_x", "lin_vel_y", "ang_vel_z", "zero_threshold", "curriculum_step"):
            require(getattr(self, name) >= 0.0, f"commands.{name} must be ≥ 0, got {getattr(self, name)}")
        require(self.resample_s > 0.0, f"commands.resample_s must be > 0 s, got {self.resample_s}")
        for name in ("standing_share", "reversal_share", "curriculum_start", "curriculum_threshold"):
            value = getattr(self, name)
            require(0.0 <= value <= 1.0, f"commands.{name} must lie in [0, 1], got {value}")


@dataclass(frozen=True)
class DisturbanceConfig:
    """Table III: friction, sustained base-frame forces and velocity pushes."""

    friction_range: tuple[float, float] = (0.5, 1.25)
    forces: bool = True
    force_max: float = 70.0  # N, magnitude U(0, force_max), direction uniform on S²
    force_resample_s: float = 11.0
    pushes: bool = True
    push_interval_s: float = 15.0
    push_max: float = 1.0  # m/s, planar velocity change U(0, push_max)

    def __post_init__(self) -> None:
        low, high = self.friction_range
        require(0.0 < low <= high, f"disturbances.friction_range must be 0 < low ≤ high, got {low, high}")
        require(self.force_max >= 0.0, f"disturbances.force_max must be ≥ 0 N, got {self.force_max}")
        require(self.push_max >= 0.0, f"disturbances.push_max must be ≥ 0 m/s, got {self.push_max}")
        for name in ("force_resample_s", "push_interval_s"):
            require(
                getattr(self, name) > 0.0, f"disturbances.{name} must be > 0 s, got {getattr(self, name)}"
            )


@dataclass(frozen=True)
class ModelRandomization:
    """Per-env physics randomization for robustness to the contact model and the actuators
    (docs/design.md, Robustness). Scales and time constants are drawn at every reset from
    (low, high); equal bounds switch a term off. The off defaults are the paper's simulation."""

    kp_scale: tuple[float, float] = (1.0, 1.0)  # × kp = 30 N·m/rad
    kd_scale: tuple[float, float] = (1.0, 1.0)  # × kd = 1 N·m·s/rad
    contact_timeconst: tuple[float, float] = (0.02, 0.02)  # s, solref time constant, feet and floor
    #: share of envs (fixed per robot) whose feet take Menagerie's contacts: condim 6 with
    #: torsional 0.02 and rolling 0.01 friction, elliptic cone (≈ 4× the physics cost of the others)
    menagerie_share: float = 0.0

    def __post_init__(self) -> None:
        for name in ("kp_scale", "kd_scale", "contact_timeconst"):
            low, high = getattr(self, name)
            require(0.0 < low <= high, f"randomization.{name} must be 0 < low ≤ high, got {low, high}")
        require(
            0.0 <= self.menagerie_share <= 1.0,
            f"randomization.menagerie_share must lie in [0, 1], got {self.menagerie_share}",
        )


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines the Go1 force-estimation task."""

    mode: Mode = "train"
    episode_s: float = 20.0
    reset_joint_noise: float = 0.1  # rad, U(−x, x) around q_nominal
    reset_height: float = 0.30  # m, base height at reset (slightly above nominal, drops)
    tilt_limit: float = -0.5  # projected gravity z above this ends the episode (≈ 60°)
    fall_contact_force: float = 1.0  # N of floor contact on the trunk ends the episode
    stagger_start: bool = True  # random initial episode progress so time-outs spread out
    nthread: int = 0  # physics threads, 0 = all CPUs (mujoco backend)
    #: physics backend: "mujoco" (CPU, mujoco.batch) or "warp" (MuJoCo Warp on `device`)
    backend: Literal["mujoco", "warp"] = "mujoco"
    device: str = "cpu"  # warp backend: "cpu" or "cuda[:i]"
    #: friction cone of the feet-floor contacts, "pyramidal" or "elliptic" (go1.FrictionCone);
    #: Menagerie feet are elliptic either way
    friction_cone: go1.FrictionCone = go1.FRICTION_CONE
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    commands: CommandConfig = field(default_factory=CommandConfig)
    disturbances: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    randomization: ModelRandomization = field(default_factory=ModelRandomization)
    rewards: RewardWeights = field(default_factory=RewardWeights)
    reward_params: RewardParams = field(default_factory=RewardParams)

    def __post_init__(self) -> None:
        require(self.episode_s > 0.0, f"episode_s must be > 0 s, got {self.episode_s}")
        require(
            self.reset_joint_noise >= 0.0, f"reset_joint_noise must be ≥ 0 rad, got {self.reset_joint_noise}"
        )
        require(self.reset_height > 0.0, f"reset_height must be > 0 m, got {self.reset_height}")
        require(-1.0 <= self.tilt_limit <= 1.0, f"tilt_limit must lie in [−1, 1], got {self.tilt_limit}")
        require(self.nthread >= 0, f"nthread must be ≥ 0 (0 = all CPUs), got {self.nthread}")


#: evaluation episodes outlast every protocol's rollout, so no robot restarts mid-rollout
#: (survival counts robots that complete 30 s without a fall, §IV-B)
EVAL_EPISODE_S = 120.0


def eval_config() -> EnvConfig:
    """§IV-B evaluation: friction 0.7, no noise, no pushes, no random forces (protocols pin
    them), full command ranges resampled every 5 s with no standing share, no staggered
    starts, and episodes long enough that no rollout is cut by a time-out."""
    return EnvConfig(
        mode="eval",
        episode_s=EVAL_EPISODE_S,
        stagger_start=False,
        noise=NoiseConfig(enabled=False),
        commands=CommandConfig(resample_s=5.0, standing_share=0.0, curriculum=False, curriculum_start=1.0),
        disturbances=DisturbanceConfig(friction_range=(0.7, 0.7), forces=False, pushes=False),
    )


def config_for_mode(mode: Mode) -> EnvConfig:
    """Shipped defaults for `mode`."""
    if mode == "train":
        return EnvConfig()
    if mode == "eval":
        return eval_config()
    raise UsageError(f"unknown env mode {mode!r}; use 'train' or 'eval'")
