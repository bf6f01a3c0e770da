"""Training configuration and its presets (small overrides of one set of defaults)."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import Any, Literal

from forceloco.algo.ppo import PPOConfig

Variant = Literal["ours", "dr", "ia", "oracle"]
Preset = Literal["smoke", "cpu", "paper"]


@dataclass(frozen=True)
class TrainConfig:
    """One training run. Defaults are the paper's scale (4096 envs × 24 steps × 2000 iters)."""

    variant: Variant = "ours"
    preset: Preset = "paper"
    num_envs: int = 4096
    steps_per_env: int = 24
    iterations: int = 2000
    seed: int = 1
    save_interval: int = 50  # iterations between checkpoints (the last one is always saved)
    freeze_normalizers_after: int = 20_000_000  # samples
    init_std: float = 1.0
    nthread: int = 0  # physics threads (0 = all CPUs)
    torch_threads: int = 0  # 0 = all CPUs
    ppo: PPOConfig = field(default_factory=PPOConfig)
    #: overrides of the train-mode EnvConfig, nested by dict, e.g. {"commands": {"resample_s": 5.0}}
    env: dict[str, Any] = field(default_factory=dict)
    #: checkpoint this run was warm-started from (networks, normalizers, optimizer, curriculum,
    #: iteration counter; its own envs and RNG streams), or None for a run from scratch
    init_from: str | None = None


PRESETS: dict[str, dict] = {
    # CI-sized: seconds on two cores
    "smoke": {"num_envs": 16, "steps_per_env": 8, "iterations": 3, "save_interval": 2},
    # Ours walks on two CPU cores in about an hour (see README for the measured run)
    "cpu": {"num_envs": 1024, "iterations": 800, "save_interval": 25},
    "paper": {},
}


def preset_config(preset: Preset, **changes) -> TrainConfig:
    """TrainConfig of `preset` with further field changes (None values are ignored)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
    base = dataclasses.replace(TrainConfig(), preset=preset, **PRESETS[preset])
    return dataclasses.replace(base, **{k: v for k, v in changes.items() if v is not None})


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """Nested overrides from KEY=VALUE strings with dotted keys; values are JSON (else strings).

    ``["commands.resample_s=5", "disturbances.pushes=false"]`` →
    ``{"commands": {"resample_s": 5}, "disturbances": {"pushes": False}}``."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ValueError(f"override {item!r} must look like KEY=VALUE (e.g. commands.resample_s=5)")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        *parents, leaf = key.split(".")
        node = out
        for name in parents:
            node = node.setdefault(name, {})
        node[leaf] = value
    return out


def merge(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """`base` updated by `changes`, nested dicts merged key by key."""
    out = dict(base)
    for key, value in changes.items():
        out[key] = (
            merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
        )
    return out
