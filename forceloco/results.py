"""Result files: one way to write a JSON report (atomically, newline-terminated, parents made)
and to read one back, and the code version a result or checkpoint records as what made it."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

from forceloco import __version__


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


def code_version() -> str:
    """Package version plus the git commit of the working tree, if there is one."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            cwd=Path(__file__).parent,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            cwd=Path(__file__).parent,
        ).stdout.strip()
        return f"{__version__}+{commit}{'-dirty' if dirty else ''}"
    except (OSError, subprocess.CalledProcessError):
        return __version__
