"""Checkpoints: written atomically, checked on load (SHA-256, format, layout, variant).

A file holds {"format", "sha256", "payload"}: the payload is the torch-serialized training
state and the SHA-256 its digest, so a corrupted file is refused with a one-line error.
"""

from __future__ import annotations

import hashlib
import io
import os
from pathlib import Path
from typing import Any

from forceloco.env import layout
from forceloco.errors import UsageError
from forceloco.results import code_version
from forceloco.robot import go1
from forceloco.train.average import policy_weights

FORMAT = 2
LAYOUT = {"policy": layout.POLICY.size, "history": layout.HISTORY_SIZE, "critic": layout.CRITIC.size}


class CheckpointError(UsageError):
    """A checkpoint is missing, unreadable, or made for something else."""


def save(path: Path, payload: dict[str, Any]) -> None:
    """Write `payload` plus layout and (unless given) code version, with its SHA-256; atomic."""
    write(path, {"layout": LAYOUT, "code_version": code_version(), **payload})


def write(path: Path, state: dict[str, Any]) -> None:
    """Serialize `state` with its digest to `path` (temp file, then rename)."""
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    torch.save(state, buffer)
    data = buffer.getvalue()
    tmp = path.with_suffix(path.suffix + ".tmp")
    outer = {"format": FORMAT, "sha256": hashlib.sha256(data).hexdigest(), "payload": data}
    torch.save(outer, tmp, pickle_protocol=4)  # torch's default (2) pickles bytes 1.5× larger
    os.replace(tmp, path)


def load(path: Path, variant: str | None = None, retry: str = "pass --variant {found}") -> dict[str, Any]:
    """Load and check a checkpoint; `variant` (if given) must match the one it was trained as,
    else the error suggests `retry` (formatted with the checkpoint's variant `found` and `path`)."""
    import torch

    path = resolve(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} not found; train one with `forceloco train`")
    try:
        outer = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:
        raise CheckpointError(f"{path} is not a forceloco checkpoint or is damaged ({err})") from None
    if not isinstance(outer, dict) or outer.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a forceloco checkpoint (format {FORMAT} expected)")
    if hashlib.sha256(outer["payload"]).hexdigest() != outer["sha256"]:
        raise CheckpointError(
            f"{path} is corrupted (its SHA-256 does not match the one written with it); "
            "use another checkpoint of the run"
        )
    ckpt = torch.load(io.BytesIO(outer["payload"]), map_location="cpu", weights_only=False)
    if ckpt.get("layout") != LAYOUT:
        raise CheckpointError(
            f"{path} was made for observation layout {ckpt.get('layout')}, this code uses {LAYOUT}"
        )
    if variant is not None and (found := ckpt["variant"]) != variant:
        raise CheckpointError(
            f"{path} is a {found!r} checkpoint, but {variant!r} was asked for; "
            f"{retry.format(found=found, path=path)} or pick a {variant!r} checkpoint"
        )
    return ckpt


def resolve(path: Path) -> Path:
    """The checkpoint file a path names: itself, or a folder's latest checkpoint."""
    path = Path(path)
    return latest(path) if path.is_dir() else path


def source(path: Path) -> dict[str, str]:
    """The checkpoint file a path names and its SHA-256: what a result was measured on
    (written into result files, and checked against the committed checkpoints by the tests)."""
    file = resolve(path)
    return {"checkpoint": str(file), "sha256": hashlib.sha256(file.read_bytes()).hexdigest()}


def samples(ckpt: dict[str, Any]) -> int:
    """Env steps a checkpoint was trained on, over all the runs it continues (checkpoints
    written before this was recorded: its own run's envs × steps × iterations)."""
    if "samples" in ckpt:
        return int(ckpt["samples"])
    cfg = ckpt["config"]
    return cfg["num_envs"] * cfg["steps_per_env"] * ckpt["iteration"]


def friction_cone(ckpt: dict[str, Any]) -> go1.FrictionCone:
    """The feet-floor friction cone a checkpoint trained on (configs from before the setting
    existed trained on the pyramidal one)."""
    return ckpt["config"]["env"].get("friction_cone", "pyramidal")


def slim(src: Path, dst: Path) -> Path:
    """Copy a checkpoint without optimizer, RNG and env state (for shipping; not resumable),
    its weight average (if any) folded into the model: the file holds the weights that act."""
    ckpt = load(src)
    ckpt["model"] = policy_weights(ckpt)
    if ckpt.get("average"):
        ckpt["average"] = {**ckpt["average"], "weights": {}}  # its count and iterations, for the card
    ckpt.update(optimizer=None, rng=None, env_state=None, episode_progress=None, slim=True)
    write(dst, ckpt)
    return dst


def iteration_of(path: Path) -> int | None:
    """The iteration a run folder's model_<iter>.pt file names, or None for another name."""
    tail = Path(path).stem.split("_", 1)[-1]
    return int(tail) if tail.isdigit() else None


def all_checkpoints(run_dir: Path) -> list[Path]:
    """A run folder's model_<iter>.pt files, oldest first."""
    found = [p for p in Path(run_dir).glob("model_*.pt") if iteration_of(p) is not None]
    return sorted(found, key=iteration_of)


def latest(run_dir: Path) -> Path:
    """The checkpoint with the highest iteration in a run folder."""
    found = all_checkpoints(run_dir)
    if not found and (run_dir / "model.pt").is_file():
        return run_dir / "model.pt"  # a shipped checkpoint folder
    if not found:
        raise CheckpointError(f"no model_<iter>.pt in {run_dir}; is it a forceloco run folder?")
    return found[-1]
