"""Helpers shared by every frozen-dataclass config: overrides by name with clear errors."""

from __future__ import annotations

import dataclasses
import difflib
from typing import Any, TypeVar

C = TypeVar("C")


class ConfigError(ValueError):
    """An override names a field that does not exist or gives it a value of the wrong kind."""


def apply_overrides(config: C, overrides: dict[str, Any], where: str = "") -> C:
    """`config` with fields replaced; nested configs take dicts. Unknown names raise ConfigError."""
    fields = {f.name: f for f in dataclasses.fields(config)}  # type: ignore[arg-type]
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in fields:
            close = difflib.get_close_matches(key, fields, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(
                f"unknown config key {where + key!r} for {type(config).__name__}{hint} "
                f"(known: {', '.join(fields)})"
            )
        current = getattr(config, key)
        if dataclasses.is_dataclass(current) and isinstance(value, dict):
            value = apply_overrides(current, value, where=f"{where}{key}.")
        changes[key] = value
    return dataclasses.replace(config, **changes)  # type: ignore[type-var]


def to_dict(config: Any) -> dict[str, Any]:
    """Plain nested dict of a config (for saving beside checkpoints and logs)."""
    return dataclasses.asdict(config)
