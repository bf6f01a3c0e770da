"""The batched Go1 environment: core loop plus one module per kind of term."""

from forceloco.env.config import EnvConfig, Mode, config_for_mode
from forceloco.env.core import Go1Env

__all__ = ["EnvConfig", "Go1Env", "Mode", "config_for_mode"]
