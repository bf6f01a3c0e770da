"""The deployed model's contract (layout JSON): what the runtime checks before it runs a model.

Built from the one layout definition (forceloco.env.layout) and the Go1 facts (robot.go1), so
training, export and runtime cannot disagree silently. Imports no torch.
"""

from __future__ import annotations

from typing import Any

from forceloco.env import layout
from forceloco.errors import UsageError
from forceloco.interaction.leash import DEAD_ZONE, GAINS
from forceloco.robot import go1

FORMAT = "forceloco-deploy/1"
MODEL_FILE = "model.onnx"
LAYOUT_FILE = "layout.json"
#: fields the runtime requires to equal this code's values
CHECKED = ("format", "obs", "history", "outputs", "joint_order", "q_nominal", "action_scale", "control_dt")


class LayoutError(UsageError):
    """A model's layout JSON does not match what this runtime feeds it."""


def _segments(lay: layout.Layout) -> list[dict[str, Any]]:
    return [{"name": s.name, "size": s.size, "unit": s.unit, "frame": s.frame} for s in lay.segments]


def deploy_layout(
    variant: str,
    estimates: bool,
    source: str,
    sha256: str,
    command_limits: tuple[float, float, float],
    friction_cone: go1.FrictionCone = go1.FRICTION_CONE,
) -> dict[str, Any]:
    """The layout JSON of an exported model; `command_limits`: the half-ranges (v_x m/s,
    v_y m/s, ω_z rad/s) of the commands its checkpoint was trained on; `friction_cone`: the
    cone of its training physics (the sim-to-sim check's "training" side uses it)."""
    return {
        "format": FORMAT,
        "variant": variant,
        "estimates": estimates,
        "source_checkpoint": source,
        "checkpoint_sha256": sha256,
        "obs": {"shape": ["batch", layout.POLICY.size], "segments": _segments(layout.POLICY)},
        "history": {
            "shape": ["batch", layout.HISTORY_SIZE],
            "length": layout.HISTORY_LENGTH,
            "order": "newest first: [o_t; o_t-1; ...; o_t-9]; filled with o_0 at start",
        },
        "outputs": {
            "action": {
                "shape": ["batch", go1.NUM_JOINTS],
                "use": "q_des = q_nominal + action_scale * action",
            },
            "velocity": {"shape": ["batch", 3], "unit": "m/s", "frame": "base", "nan_if": "not estimates"},
            "force": {"shape": ["batch", 3], "unit": "N", "frame": "base", "nan_if": "not estimates"},
        },
        "joint_order": list(go1.JOINT_NAMES),
        "q_nominal": go1.Q_NOMINAL.tolist(),
        "action_scale": go1.ACTION_SCALE,
        "kp": go1.KP,
        "kd": go1.KD,
        "torque_limit": go1.TORQUE_LIMIT.tolist(),
        "control_dt": go1.CONTROL_DT,
        "command_limits": list(command_limits),
        "friction_cone": friction_cone,
        "leash": {"dead_zone_n": DEAD_ZONE, "gains": list(GAINS)},
    }


def check_layout(spec: dict[str, Any], where: str = "layout.json") -> None:
    """Raise LayoutError naming the first field in which `spec` differs from this code."""
    expected = deploy_layout(spec.get("variant", ""), bool(spec.get("estimates")), "", "", (0.0, 0.0, 0.0))
    for key in CHECKED:
        if spec.get(key) != expected[key]:
            raise LayoutError(
                f"{where}: field {key!r} is {spec.get(key)!r}, this runtime expects {expected[key]!r}; "
                "re-export the model with this forceloco version (`forceloco export`)"
            )
