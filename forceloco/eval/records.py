"""Measured records: one result file per checkpoint and measurement, holding what made it (the
checkpoint file and its SHA-256, the settings, code, machine, wall time), so that a rerun takes
what was measured already and an interrupted evaluation goes on where it stopped. Used by
`forceloco evaluate --resume` (a protocol's part per method) and `scripts/checkpoint_spread.py`
(a row per checkpoint)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tqdm import tqdm

from forceloco.hardware import machine
from forceloco.results import code_version, read_json, write_json


def reusable(
    path: Path,
    source: dict,
    settings: dict,
    defaults: dict | Callable[[dict], dict] | None = None,
    lacks: Callable[[Any], list[str]] | None = None,
) -> dict | None:
    """The record at `path` if it was measured on the same checkpoint file (`source`'s SHA-256)
    with the same `settings` and `lacks(its part)` names nothing, else None (with a line
    saying why it is measured again). A setting the record does not hold, because the code
    that made it had not got it yet, counts at its value in `defaults` (or in `defaults(record)`,
    where the defaults depend on what the record says)."""
    saved = read_json(path)
    if not isinstance(saved, dict):
        return None
    if callable(defaults):
        defaults = defaults(saved)
    if not source.get("sha256"):
        why = "cannot be matched to a checkpoint without a SHA-256 (an export from before they recorded it)"
    elif (saved.get("source") or {}).get("sha256") != source["sha256"]:
        why = "was made with another checkpoint"
    elif {k: v for k, v in (defaults or {}).items() if k in settings} | saved.get("settings", {}) != settings:
        why = "was made with other settings"
    elif missing := (lacks(saved["part"]) if lacks else []):
        why = f"lacks {', '.join(missing)} (made by older code)"
    else:
        tqdm.write(f"{path}: kept (same checkpoint file and settings)", file=sys.stderr)
        return saved
    tqdm.write(f"{path} {why}: measuring it again", file=sys.stderr)
    return None


def measured(
    path: Path,
    source: dict,
    settings: dict,
    measure: Callable[[], Any],
    resume: bool = True,
    defaults: dict | Callable[[dict], dict] | None = None,
    lacks: Callable[[Any], list[str]] | None = None,
) -> dict:
    """The record at `path` where it is `reusable` (and `resume`), else `measure()`'s result
    written there as a record: {"source", "settings", "code", "machine", "wall_s", "part"} (the
    part: a protocol's result for one method, or a spread's row for one checkpoint)."""
    if resume and (saved := reusable(path, source, settings, defaults, lacks)) is not None:
        return saved
    started = time.perf_counter()
    part = measure()
    record = {
        "source": source,
        "settings": settings,
        "code": code_version(),
        "machine": machine() or "unknown CPU",
        "wall_s": round(time.perf_counter() - started, 3),
        "part": part,
    }
    write_json(path, record, indent=1)
    tqdm.write(f"wrote {path} ({record['wall_s']:.0f} s)", file=sys.stderr)
    return record
