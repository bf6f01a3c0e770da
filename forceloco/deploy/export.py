"""Export a checkpoint's deployed graph to one self-contained ONNX file plus its layout JSON.

The graph holds the frozen normalizers, the context module (estimator or VAE encoder) and the
actor mean: inputs ``obs`` (B, 45) and ``history`` (B, 450), raw physical units; outputs
``action`` (B, 12), ``velocity`` (B, 3, m/s, base frame) and ``force`` (B, 3, N, base frame).
Variants without an estimate (DR, IA) output NaN there; the layout JSON says ``estimates: false``.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path

import torch
from torch import nn

from forceloco.deploy.contract import LAYOUT_FILE, MODEL_FILE, deploy_layout
from forceloco.env import layout
from forceloco.errors import UsageError
from forceloco.interaction.leash import trained_limits
from forceloco.nets.actor_critic import ActorCritic
from forceloco.results import write_json
from forceloco.train import checkpoint
from forceloco.train.average import policy_weights
from forceloco.train.config import config_from_dict

OPSET = 17


class ExportError(UsageError):
    """The checkpoint cannot be deployed (e.g. the Oracle needs simulator-only inputs)."""


class DeployModule(nn.Module):
    """(obs, history) raw → (action, velocity m/s, force N): what runs on the robot."""

    def __init__(self, policy: ActorCritic):
        super().__init__()
        if policy.variant == "oracle":
            raise ExportError(
                "the oracle reads the simulator's true velocity and force, which no robot measures; "
                "export ours, dr or ia"
            )
        self.policy = policy.eval()
        self.estimates = policy.context.estimates_targets

    def forward(self, obs: torch.Tensor, history: torch.Tensor) -> tuple[torch.Tensor, ...]:
        norms = self.policy.normalizers
        x = {"policy": norms["policy"](obs), "history": norms["history"](history)}
        action, context = self.policy.actor_mean(x)
        if self.estimates:
            y = norms["targets"].inverse(context[:, : layout.TARGETS.size])
            return action, y[:, :3], y[:, 3:]
        # NaN that still reads `history`, so the graph keeps both inputs for every variant
        nan = history[:, :3] * float("nan")
        return action, nan, nan


def load_module(path: Path) -> tuple[DeployModule, dict]:
    """The deploy module of a checkpoint file or folder, and its layout JSON (with the
    checkpoint file's SHA-256)."""
    file = checkpoint.resolve(Path(path))
    ckpt = checkpoint.load(file)
    policy = ActorCritic(ckpt["variant"])
    policy.load_state_dict(policy_weights(ckpt))
    module = DeployModule(policy)
    digest = checkpoint.source(file)["sha256"]
    env = config_from_dict(ckpt["config"]).env  # the commands and physics it was trained on
    return module, deploy_layout(
        policy.variant, module.estimates, str(path), digest, trained_limits(env.commands), env.friction_cone
    )


def onnx_bytes(module: DeployModule) -> bytes:
    """The module as one ONNX model (float32, dynamic batch), serialized without external data."""
    example = (torch.zeros(1, layout.POLICY.size), torch.zeros(1, layout.HISTORY_SIZE))
    buffer = io.BytesIO()
    with torch.no_grad():
        torch.onnx.export(
            module,
            example,
            buffer,
            input_names=["obs", "history"],
            output_names=["action", "velocity", "force"],
            dynamic_axes={name: {0: "batch"} for name in ("obs", "history", "action", "velocity", "force")},
            opset_version=OPSET,
            dynamo=False,
        )
    return buffer.getvalue()


def export(path: Path, out: Path) -> Path:
    """Write out/model.onnx and out/layout.json for the checkpoint at `path`; return `out`."""
    module, spec = load_module(path)
    out.mkdir(parents=True, exist_ok=True)
    model = onnx_bytes(module)
    (out / MODEL_FILE).write_bytes(model)
    spec["model_sha256"] = hashlib.sha256(model).hexdigest()  # the runtime verifies it on load
    write_json(out / LAYOUT_FILE, spec)
    return out


def torch_backend(module: DeployModule, threads: int = 1):
    """The deploy module as a runtime Backend in torch eager mode (for comparisons)."""
    torch.set_num_threads(threads)

    @torch.inference_mode()
    def run(obs, history):
        return [t.numpy() for t in module(torch.from_numpy(obs), torch.from_numpy(history))]

    return run


def runtime_for(checkpoint: Path | None = None, onnx: Path | None = None):
    """A Runtime from an export folder (`onnx`), or from a checkpoint exported in memory."""
    from forceloco.deploy.runtime import Runtime

    if (checkpoint is None) == (onnx is None):
        raise UsageError("give exactly one of --checkpoint PATH or --onnx DIR")
    if onnx is not None:
        return Runtime.load(onnx)
    module, spec = load_module(checkpoint)
    return Runtime(onnx_bytes(module), spec)
