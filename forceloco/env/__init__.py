"""The batched Go1 environment: core loop plus one module per kind of term.

`Go1Env` is imported on first use, so the light modules of this package (layout,
observations, spatial, config) load without MuJoCo (the deployment runtime reads them)."""

from forceloco.env.config import EnvConfig, Mode, config_for_mode

__all__ = ["EnvConfig", "Go1Env", "Mode", "config_for_mode"]


def __getattr__(name: str):
    if name == "Go1Env":
        from forceloco.env.core import Go1Env

        return Go1Env
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
