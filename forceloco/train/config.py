"""Training configuration: one typed, frozen tree per run (train → env, PPO), presets as small
overrides of its defaults. Every run folder and checkpoint stores the resolved tree."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from forceloco.algo.config import PPOConfig
from forceloco.config import ConfigError, apply_overrides, changed_fields, flag_names, from_dict, require
from forceloco.env.config import EnvConfig

Variant = Literal["ours", "dr", "ia", "oracle"]
Preset = Literal["smoke", "cpu", "paper"]


@dataclass(frozen=True)
class TrainConfig:
    """One training run. Defaults are the paper's scale (4096 envs × 24 steps × 2000 iters)."""

    #: ours (estimator), dr (current observation only), ia (VAE latent), oracle (true v, ξ)
    variant: Variant = "ours"
    #: where the other defaults come from: smoke (CI-sized), cpu (the two-core recipe, 3.5–12 h),
    #: paper (4096 envs × 24 steps × 2000 iterations, §IV-A)
    preset: Preset = "paper"
    num_envs: int = 4096  # parallel environments
    steps_per_env: int = 24  # rollout steps per env and iteration
    iterations: int = 2000  # PPO iterations (with --resume: the new total)
    seed: int = 1  # seeds the envs, the networks and PPO's minibatches
    save_interval: int = 50  # iterations between checkpoints (the last one is always saved)
    freeze_normalizers_after: int = 20_000_000  # samples
    #: from this iteration on, each checkpoint (every save_interval) adds its acting weights to
    #: a running mean that evaluation and export use (forceloco/train/average.py); 0: off
    average_from: int = 0
    init_std: float = 1.0
    torch_threads: int = 0  # 0 = all CPUs
    ppo: PPOConfig = field(default_factory=PPOConfig)
    #: the training env, resolved (physics threads: env.nthread)
    env: EnvConfig = field(default_factory=EnvConfig)
    #: checkpoint this run was warm-started from (networks, normalizers, optimizer, curriculum,
    #: iteration counter; its own envs and RNG streams), or None for a run from scratch
    init_from: str | None = None

    def __post_init__(self) -> None:
        for name in ("num_envs", "steps_per_env", "iterations", "save_interval"):
            require(getattr(self, name) >= 1, f"{name} must be ≥ 1, got {getattr(self, name)}")
        per_iteration = self.num_envs * self.steps_per_env
        require(
            self.average_from == 0 or self.average_from * per_iteration >= self.freeze_normalizers_after,
            f"average_from ({self.average_from}) must come after the normalizers freeze at "
            f"{self.freeze_normalizers_after} samples: iteration ≥ "
            f"{-(-self.freeze_normalizers_after // per_iteration)} with {self.num_envs} envs × "
            f"{self.steps_per_env} steps, or 0 to act with the live weights",
        )
        require(
            self.env.mode == "train", f"env.mode of a training run must be 'train', got {self.env.mode!r}"
        )


PRESETS: dict[str, dict[str, Any]] = {
    # CI-sized: seconds on two cores
    "smoke": {"num_envs": 16, "steps_per_env": 8, "iterations": 3, "save_interval": 2},
    # the two-core recipe (docs/training.md, "The cpu recipe"): 1024 envs, 3.5–12 h on two
    # cores by CPU; the isotropic (elliptic) friction cone; command reversals and physics
    # randomization for robustness; the context encoder at 0.3 × the scheduled learning rate,
    # scheduled on the actor's KL (docs/training.md, "Learning rate"); the acting weights
    # averaged over the checkpoints of the last third (docs/training.md, "Weight averaging")
    "cpu": {
        "num_envs": 1024,
        "iterations": 3600,
        "save_interval": 25,
        "average_from": 2400,
        "ppo": {"context_lr_scale": 0.3, "schedule_kl": "actor"},
        "env": {
            "friction_cone": "elliptic",
            "commands": {"reversal_share": 0.25},
            "randomization": {
                "kp_scale": (0.9, 1.1),
                "kd_scale": (0.8, 1.2),
                "contact_timeconst": (0.015, 0.03),
                "menagerie_share": 0.25,
            },
        },
    },
    "paper": {},
}


def preset_config(preset: Preset, **changes: Any) -> TrainConfig:
    """TrainConfig of `preset` with further typed changes by field name (nested dicts for env
    and ppo, e.g. ``env={"commands": {"resample_s": 5}}``; None values are ignored)."""
    if preset not in PRESETS:
        raise ConfigError(f"unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
    base = apply_overrides(TrainConfig(), {**PRESETS[preset], "preset": preset})
    return apply_overrides(base, {k: v for k, v in changes.items() if v is not None})


def config_from_dict(data: dict[str, Any]) -> TrainConfig:
    """The TrainConfig a run folder or checkpoint saved (`to_dict`'s nested dict)."""
    return from_dict(TrainConfig, data)


def preset_drift(config: TrainConfig) -> list[str]:
    """Flags in which a run's config differs from its preset's as the code has it now (same
    variant, seed and iterations); empty when the run is the preset's recipe."""
    base = preset_config(
        config.preset, variant=config.variant, seed=config.seed, iterations=config.iterations
    )
    return flag_names(changed_fields(base, config))
