"""Shared benchmark plumbing: machine description, peak memory, table and JSON output."""

from __future__ import annotations

import os
import platform
import resource
import time
from pathlib import Path
from typing import Any

from forceloco.results import write_json


def machine() -> dict[str, Any]:
    import mujoco
    import numpy

    from forceloco import hardware
    from forceloco.algo.ppo import native_bf16

    return {
        "cpus": os.cpu_count(),
        "processor": platform.processor() or platform.machine(),
        "cpu_model": hardware.machine(),  # model and widest vector extension
        #: False: every "bf16" figure of this machine ran in fp32 (`ppo.precision`)
        "native_bf16": native_bf16(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "mujoco": mujoco.__version__,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def peak_rss_mib() -> float:
    """Peak resident memory of this process so far, MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def report(title: str, rows: list[tuple[str, str]], result: dict[str, Any], json_path: Path | None) -> None:
    """Print a two-column table and write `result` (plus the machine) as JSON."""
    width = max(len(name) for name, _ in rows)
    print(title)
    print("-" * len(title))
    for name, value in rows:
        print(f"{name:<{width}}  {value}")
    if json_path is not None:
        write_json(json_path, {**result, "machine": machine()})
        print(f"wrote {json_path}")
