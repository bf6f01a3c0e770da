"""Environment configuration: one frozen dataclass per concern, defaults from SPEC §1–4."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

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
    nominal_height: float = 0.26  # m
    air_time_target: float = 0.5  # s
    soft_limit_fraction: float = 0.9
    contact_threshold: float = 1.0  # N, vertical foot force for c_i
    collision_threshold: float = 0.1  # N


@dataclass(frozen=True)
class NoiseConfig:
    """Uniform observation noise half-widths (SPEC §2), physical units; off in evaluation."""

    enabled: bool = True
    ang_vel: float = 0.2  # rad/s
    gravity: float = 0.05  # unit vector components
    joint_pos: float = 0.01  # rad
    joint_vel: float = 1.5  # rad/s


@dataclass(frozen=True)
class CommandConfig:
    """Velocity commands u = (v_x, v_y, ω_z) and their curriculum (§III-E)."""

    lin_vel_x: float = 1.5  # m/s, full range ±
    lin_vel_y: float = 1.0  # m/s
    ang_vel_z: float = 1.0  # rad/s
    resample_s: float = 10.0
    standing_share: float = 0.15  # share of resamples that give a zero command
    zero_threshold: float = 0.1  # m/s: planar norms below this count as (and become) zero
    curriculum: bool = True
    curriculum_start: float = 0.5
    curriculum_step: float = 0.1
    curriculum_threshold: float = 0.8  # of the tracking reward's maximum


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


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines the Go1 force-estimation task."""

    mode: Mode = "train"
    episode_s: float = 20.0
    reset_joint_noise: float = 0.1  # rad, U(−x, x) around q_nominal
    reset_height: float = 0.30  # m, base height at reset (slightly above nominal, drops)
    tilt_limit: float = -0.5  # projected gravity z above this ends the episode (≈ 60°)
    fall_contact_force: float = 1.0  # N on trunk/hips ends the episode
    stagger_start: bool = True  # random initial episode progress so time-outs spread out
    nthread: int = 0  # physics threads, 0 = all CPUs
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    commands: CommandConfig = field(default_factory=CommandConfig)
    disturbances: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    rewards: RewardWeights = field(default_factory=RewardWeights)
    reward_params: RewardParams = field(default_factory=RewardParams)


def eval_config() -> EnvConfig:
    """SPEC §6 evaluation: friction 0.7, no noise, no pushes, no random forces (protocols pin
    them), full command ranges resampled every 5 s with no standing share, no staggered starts."""
    return EnvConfig(
        mode="eval",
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
    raise ValueError(f"unknown env mode {mode!r}; use 'train' or 'eval'")
