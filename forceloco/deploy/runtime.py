"""The 50 Hz deployment runtime: numpy + onnxruntime only (importing it loads no torch).

Each tick turns raw sensor readings into o_t (eq. (2)), pushes it into the newest-first
history, runs the exported graph and returns the joint targets and the physical estimates.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from forceloco.deploy.contract import LAYOUT_FILE, MODEL_FILE, LayoutError, check_layout
from forceloco.env import layout
from forceloco.env.observations import History, policy_obs
from forceloco.env.spatial import projected_gravity_quat
from forceloco.errors import MissingFileError, UsageError
from forceloco.robot import go1

#: largest change of a joint target per 50 Hz tick, rad (25 rad/s: beyond any gait's joint speed)
MAX_TARGET_STEP = 0.5


class InputError(UsageError):
    """A sensor reading or command has the wrong shape or is not finite."""


@dataclass(frozen=True)
class Reading:
    """Raw proprioception of one tick, joints in canonical order (FR, FL, RR, RL).

    joint_pos (12,) rad (absolute), joint_vel (12,) rad/s, gyro (3,) rad/s base frame, and the
    base orientation as either `quaternion` (4,) wxyz or `gravity` (3,) (unit, base frame).
    """

    joint_pos: np.ndarray
    joint_vel: np.ndarray
    gyro: np.ndarray
    quaternion: np.ndarray | None = None
    gravity: np.ndarray | None = None


@dataclass(frozen=True)
class Output:
    """One tick's result: q_des (12,) rad, the raw action (12,), v̂ (3,) m/s and ξ̂ (3,) N, base frame."""

    q_des: np.ndarray
    action: np.ndarray
    velocity: np.ndarray
    force: np.ndarray


def _vector(name: str, value: Any, size: int, finite: bool = True) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got {arr.shape}")
    if finite and not np.isfinite(arr).all():
        raise InputError(f"{name} is not finite: {arr}")
    return arr


def reading_gravity(reading: Reading) -> np.ndarray:
    """Projected unit gravity (3,), base frame, from the reading's quaternion or gravity."""
    if (reading.quaternion is None) == (reading.gravity is None):
        raise InputError("give exactly one of quaternion (w, x, y, z) or gravity (base frame)")
    if reading.gravity is not None:
        g = _vector("gravity", reading.gravity, 3)
    else:
        q = _vector("quaternion", reading.quaternion, 4)
        norm = np.linalg.norm(q)
        if not 0.9 < norm < 1.1:
            raise InputError(f"quaternion must be a unit quaternion (w, x, y, z), its norm is {norm:.3f}")
        return projected_gravity_quat(q[None] / norm)[0]
    norm = np.linalg.norm(g)
    if not 0.5 < norm < 1.5:
        raise InputError(f"gravity must be a unit vector (base frame), its norm is {norm:.3f}")
    return g / norm


#: an inference backend: (obs (B, 45), history (B, 450)) float32 → [action, velocity, force]
Backend = Callable[[np.ndarray, np.ndarray], Sequence[np.ndarray]]


def onnx_backend(model: bytes | str | Path, threads: int = 1) -> Backend:
    """onnxruntime on the CPU with `threads` intra-op threads, for an ONNX file or its bytes."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    source = model if isinstance(model, bytes) else str(model)
    session = ort.InferenceSession(source, options, providers=["CPUExecutionProvider"])
    return lambda obs, history: session.run(None, {"obs": obs, "history": history})


class Runtime:
    """One robot's deployed controller. `step(reading, command)` once per 0.02 s tick.

    `model` is an ONNX file, its bytes, or any Backend callable (e.g. torch, for comparison)."""

    def __init__(
        self, model: bytes | str | Path | Backend, spec: dict[str, Any], threads: int = 1, where: str = ""
    ):
        check_layout(spec, where or LAYOUT_FILE)
        self.spec = spec
        self.estimates = bool(spec["estimates"])
        self.command_limits = np.asarray(spec["command_limits"], dtype=float)
        #: the friction cone of the model's training physics (exports without the field: pyramidal)
        self.friction_cone: go1.FrictionCone = spec.get("friction_cone", "pyramidal")
        self.backend = model if callable(model) else onnx_backend(model, threads)
        self.reset()

    @property
    def source(self) -> dict[str, str | None]:
        """The checkpoint the model was exported from and its SHA-256 (`checkpoint.source`'s
        form), for the result files made with this runtime."""
        spec = self.spec
        return {"checkpoint": spec.get("source_checkpoint"), "sha256": spec.get("checkpoint_sha256")}

    @classmethod
    def load(cls, folder: str | Path, threads: int = 1) -> Runtime:
        """Runtime from an export folder (model.onnx + layout.json)."""
        folder = Path(folder)
        for name in (MODEL_FILE, LAYOUT_FILE):
            if not (folder / name).is_file():
                raise MissingFileError(
                    f"{folder / name} not found; export a checkpoint first: "
                    f"forceloco export --checkpoint PATH --out {folder}"
                )
        spec = json.loads((folder / LAYOUT_FILE).read_text())
        model = (folder / MODEL_FILE).read_bytes()
        if hashlib.sha256(model).hexdigest() != spec.get("model_sha256"):
            raise LayoutError(
                f"{folder / MODEL_FILE} does not match the SHA-256 in {folder / LAYOUT_FILE} (corrupted "
                "or replaced); export it again: forceloco export CHECKPOINT --out " + str(folder)
            )
        return cls(model, spec, threads, where=str(folder / LAYOUT_FILE))

    def reset(self) -> None:
        """Forget the history and previous action (the next tick refills the history)."""
        self.history = History(1)
        self.last_action = np.zeros(go1.NUM_JOINTS)
        self.last_q_des = go1.Q_NOMINAL.copy()  # a run starts from the nominal pose
        self._started = False

    def observe(self, reading: Reading, command: np.ndarray) -> np.ndarray:
        """o_t (45,) float32 from a reading, the previous action and the command (v_x, v_y, ω_z)."""
        return self._observe(reading, _vector("command", command, 3, finite=False))

    def _observe(self, reading: Reading, command: np.ndarray) -> np.ndarray:
        """`observe` with the command already a (3,) array."""
        fields = {
            "gyro": _vector("gyro", reading.gyro, 3, finite=False),
            "joint_pos": _vector("joint_pos", reading.joint_pos, go1.NUM_JOINTS, finite=False),
            "joint_vel": _vector("joint_vel", reading.joint_vel, go1.NUM_JOINTS, finite=False),
            "command": command,
        }
        gravity = reading_gravity(reading)
        obs = policy_obs(
            fields["gyro"][None],
            gravity[None],
            fields["joint_pos"][None],
            fields["joint_vel"][None],
            self.last_action[None],
            fields["command"][None],
        )[0]
        if not np.isfinite(obs).all():  # one check on the tick's path; name the field only on failure
            bad = next(name for name, value in fields.items() if not np.isfinite(value).all())
            raise InputError(f"{bad} is not finite: {fields[bad]}")
        return obs.astype(np.float32)

    def infer(self, obs: np.ndarray, history: np.ndarray) -> dict[str, np.ndarray]:
        """Run the graph on a batch: obs (B, 45), history (B, 450) → action, velocity, force."""
        for name, value, size in (
            ("obs", obs, layout.POLICY.size),
            ("history", history, layout.HISTORY_SIZE),
        ):
            if value.ndim != 2 or value.shape[1] != size:
                raise InputError(f"{name} must have shape (B, {size}), got {value.shape}")
            if not np.isfinite(value).all():
                raise InputError(f"{name} is not finite")
        if obs.shape[0] != history.shape[0]:
            raise InputError(f"obs and history batch sizes differ: {obs.shape[0]} vs {history.shape[0]}")
        return self._run(obs.astype(np.float32, copy=False), history.astype(np.float32, copy=False))

    def _run(self, obs: np.ndarray, history: np.ndarray) -> dict[str, np.ndarray]:
        action, velocity, force = self.backend(obs, history)
        return {"action": action, "velocity": velocity, "force": force}

    def step(self, reading: Reading, command: np.ndarray) -> Output:
        """One 50 Hz tick: update the history newest first, infer, return targets and estimates.

        The command is clipped to the model's trained ranges (layout `command_limits`); the
        joint targets to the Go1's joint ranges and to MAX_TARGET_STEP from the last tick's."""
        command = _vector("command", command, 3)
        command = np.clip(command, -self.command_limits, self.command_limits)
        obs = self._observe(reading, command)[None]  # validated: finite, (1, 45)
        history = self.history.push(obs, None if self._started else np.ones(1, dtype=bool))
        self._started = True
        out = self._run(obs, history)
        action = out["action"][0].astype(np.float64)
        if not np.isfinite(action).all():
            raise InputError("the model returned a non-finite action; refusing to command the joints")
        self.last_action = action
        q_des = np.clip(go1.Q_NOMINAL + go1.ACTION_SCALE * action, go1.JOINT_LOWER, go1.JOINT_UPPER)
        q_des = np.clip(q_des, self.last_q_des - MAX_TARGET_STEP, self.last_q_des + MAX_TARGET_STEP)
        self.last_q_des = q_des
        return Output(
            q_des=q_des,
            action=action,
            velocity=out["velocity"][0].astype(np.float64),
            force=out["force"][0].astype(np.float64),
        )
