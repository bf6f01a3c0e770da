"""Helpers shared by every frozen-dataclass config: typed overrides by name with clear errors,
and the plain nested dict a run folder and a checkpoint store (the resolved config tree)."""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import types
import typing
from typing import Any, TypeVar

from forceloco.errors import UsageError

C = TypeVar("C")


class ConfigError(UsageError):
    """An override names a field that does not exist or gives it a value of the wrong kind."""


def _fields(config_type: type) -> dict[str, Any]:
    """Field name → resolved type annotation of a config dataclass."""
    return typing.get_type_hints(config_type)


def _unknown(key: str, known: dict, config_type: type, where: str) -> ConfigError:
    close = difflib.get_close_matches(key, known, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return ConfigError(
        f"unknown config key {where + key!r} for {config_type.__name__}{hint} (known: {', '.join(known)})"
    )


def coerce(value: Any, kind: Any, name: str) -> Any:
    """`value` as a value of type annotation `kind` (bool, int, float, str, Literal, tuples,
    optionals, nested configs from dicts); strings are parsed (``"false"``, ``"2.5"``,
    ``"0.5,1.25"``). Raises ConfigError naming the key, the value and what was expected."""
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if dataclasses.is_dataclass(kind):
        if dataclasses.is_dataclass(value):
            return value
        if not isinstance(value, dict):
            raise ConfigError(f"{name} is a group of settings ({kind.__name__}), got {value!r}")
        return from_dict(kind, value, where=f"{name}.")
    if origin in (typing.Union, types.UnionType):
        is_none = value is None or (isinstance(value, str) and value.lower() in ("none", "null"))
        if is_none and type(None) in args:
            return None
        errors = []
        for option in (a for a in args if a is not type(None)):
            try:
                return coerce(value, option, name)
            except ConfigError as err:
                errors.append(str(err))
        raise ConfigError("; ".join(errors))
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(f"{name} must be one of {', '.join(map(repr, args))}, got {value!r}")
        return value
    if origin is tuple:
        items = value
        if isinstance(value, str):
            text = value.strip()
            items = json.loads(text) if text.startswith("[") else [v for v in text.split(",") if v.strip()]
        if not isinstance(items, list | tuple) or len(items) != len(args):
            raise ConfigError(f"{name} takes {len(args)} comma-separated values, got {value!r}")
        return tuple(coerce(v, a, f"{name}[{i}]") for i, (v, a) in enumerate(zip(items, args, strict=True)))
    if kind is bool:
        if isinstance(value, bool):
            return value
        text = str(value).strip().lower()
        if text in ("true", "1", "yes", "on"):
            return True
        if text in ("false", "0", "no", "off"):
            return False
        raise ConfigError(f"{name} is true or false, got {value!r}")
    if kind in (int, float):
        if isinstance(value, bool):
            raise ConfigError(f"{name} is a number, got {value!r}")
        try:
            number = kind(value) if not isinstance(value, str) else kind(json.loads(value.strip()))
        except (ValueError, TypeError, json.JSONDecodeError):
            raise ConfigError(
                f"{name} is {'an integer' if kind is int else 'a number'}, got {value!r}"
            ) from None
        if kind is int and float(value) != number:
            raise ConfigError(f"{name} is an integer, got {value!r}")
        if not math.isfinite(number):
            raise ConfigError(f"{name} must be finite, got {value!r}")
        return number
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name} is a string, got {value!r}")
        return value
    return value


def apply_overrides(config: C, overrides: dict[str, Any], where: str = "") -> C:
    """`config` with fields replaced by typed values; nested configs take dicts. Unknown names
    and values of the wrong kind raise ConfigError."""
    known = _fields(type(config))
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in known:
            raise _unknown(key, known, type(config), where)
        current = getattr(config, key)
        if dataclasses.is_dataclass(current) and isinstance(value, dict):
            changes[key] = apply_overrides(current, value, where=f"{where}{key}.")
        else:
            changes[key] = coerce(value, known[key], where + key)
    try:
        return dataclasses.replace(config, **changes)  # type: ignore[type-var]
    except ValueError as err:  # a config's own range checks (__post_init__)
        raise ConfigError(f"{where or type(config).__name__ + ' '}{err}") from None


def from_dict(config_type: type[C], data: dict[str, Any], where: str = "") -> C:
    """A config of `config_type` from the plain nested dict `to_dict` wrote; every key must be
    known (a saved config from other code fails loudly); missing keys take the defaults."""
    return apply_overrides(config_type(), data, where)


def changed_fields(base: Any, config: Any) -> dict[str, Any]:
    """The fields in which `config` differs from `base` (same config type), as the nested dict
    of new values that `apply_overrides(base, ...)` turns back into `config`."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(base):
        old, new = getattr(base, f.name), getattr(config, f.name)
        if dataclasses.is_dataclass(old):
            if nested := changed_fields(old, new):
                out[f.name] = nested
        elif old != new:
            out[f.name] = new
    return out


def flag_names(changes: dict[str, Any], where: str = "") -> list[str]:
    """Command-line flags of a nested change dict: ``{"ppo": {"lr_min": 1}}`` → ``["--ppo.lr-min"]``."""
    names = []
    for key, value in changes.items():
        name = where + key.replace("_", "-")
        names += flag_names(value, name + ".") if isinstance(value, dict) else [f"--{name}"]
    return names


def to_dict(config: Any) -> dict[str, Any]:
    """Plain nested dict of a config (for saving beside checkpoints and logs)."""
    return dataclasses.asdict(config)


def require(condition: bool, message: str) -> None:
    """Range check for a config's __post_init__: raise UsageError(message) unless `condition`."""
    if not condition:
        raise UsageError(message)
