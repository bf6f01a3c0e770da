"""Result files: one way to write a JSON report (atomically, newline-terminated, parents made)
and to read one back."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


def write_json(path: Path, data: Any, indent: int = 2) -> None:
    """Write `data` to `path` as indented JSON, creating the parent folders. The file is
    written beside and renamed into place, so a reader never sees half of it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=indent) + "\n")
    os.replace(tmp, path)


def read_json(path: Path) -> Any | None:
    """The JSON at `path`, or None where there is none or it is not whole JSON."""
    try:
        return json.loads(Path(path).read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None
