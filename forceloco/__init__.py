"""forceloco: proprioceptive external-force estimation for quadruped locomotion (Unitree Go1)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from forceloco.env.core import Go1Env

# headless by default: without a display, render offscreen through EGL (set before mujoco loads)
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from forceloco.config import apply_overrides
from forceloco.env.config import EnvConfig, Mode, config_for_mode

__version__ = "0.1.0"


def __getattr__(name: str):
    if name == "Go1Env":  # loads MuJoCo: only on use, so `import forceloco.deploy.runtime` stays light
        from forceloco.env.core import Go1Env

        return Go1Env
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_env(num_envs: int, seed: int = 0, mode: Mode = "train", **overrides: Any) -> Go1Env:
    """A Go1Env with the shipped `mode` defaults ("train" or "eval") and config overrides.

    Overrides name EnvConfig fields; nested configs take dicts, e.g.
    ``make_env(8, disturbances={"pushes": False})``. Unknown names raise ConfigError.
    """
    from forceloco.env.core import Go1Env

    config = apply_overrides(config_for_mode(mode), overrides)
    return Go1Env(num_envs, seed=seed, config=config)


__all__ = ["EnvConfig", "Go1Env", "__version__", "make_env"]
