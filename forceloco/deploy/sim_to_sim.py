"""Sim-to-sim through the deployment runtime: the same exported model and scenario in the
training physics and in Menagerie's contact settings at dt 0.002 s (PD at 500 Hz)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from forceloco.deploy.leash_trial import leash_trial, summarize
from forceloco.deploy.runtime import Runtime
from forceloco.deploy.single_robot import SimGo1, simulate
from forceloco.errors import UsageError
from forceloco.interaction.guidance import GuidanceConfig
from forceloco.interaction.tether import PathName
from forceloco.robot import go1
from forceloco.robot.model import Contacts

#: the two physics settings a sim-to-sim check compares: (contacts, physics dt s)
PHYSICS: dict[str, tuple[Contacts, float]] = {
    "training": ("training", go1.PHYSICS_DT),
    "menagerie": ("menagerie", 0.002),
}


def sim_to_sim(
    runtime: Runtime,
    seconds: float,
    command: np.ndarray | None = None,
    leash: PathName | None = None,
    payload_kg: float = 0.0,
    guidance: GuidanceConfig | None = None,
    force_base: np.ndarray | None = None,
) -> dict[str, dict]:
    """The same runtime and scenario in the training physics (with the friction cone the model
    trained on) and in Menagerie's contact settings at dt 0.002 s (PD at 500 Hz); the summaries
    of both and their differences.
    `force_base`: a constant force (3,) N, base frame, on the trunk (with `command`)."""
    if leash is not None and force_base is not None:
        raise UsageError("--force goes with --command, not with --leash")
    out: dict[str, dict] = {}
    for name, (contacts, dt) in PHYSICS.items():
        if leash is not None:
            result = leash_trial(runtime, leash, seconds, contacts, dt, payload_kg, guidance=guidance)
        else:
            sim = SimGo1(contacts, dt, payload_kg, training_cone=runtime.friction_cone)
            result = simulate(runtime, sim, seconds, command=command, force_base=force_base)
        out[name] = summarize(result)
    out["gap"] = {
        k: float(out["menagerie"][k]) - float(out["training"][k])
        for k, v in out["training"].items()
        if isinstance(v, float)
    }
    return out


def sim_to_sim_table(figures: dict[str, dict]) -> str:
    """The sim-to-sim figures as a text table: training physics, Menagerie, gap."""
    lines = [f"{'':24}{'training physics':>18}{'menagerie dt 0.002':>20}{'gap':>10}"]
    for key, value in figures["training"].items():
        if isinstance(value, bool):
            continue
        row = [value, figures["menagerie"][key], figures["gap"][key]]
        lines.append(f"{key:24}" + "".join(f"{v:>{w}.3f}" for v, w in zip(row, (18, 20, 10), strict=True)))
    lines.append(f"{'fell':24}{figures['training']['fell']!s:>18}{figures['menagerie']['fell']!s:>20}")
    return "\n".join(lines)


def scenario(
    seconds: float,
    command: Sequence[float] | None = None,
    leash: PathName | None = None,
    payload_kg: float = 0.0,
    force_base: Sequence[float] | None = None,
    sweep: bool = False,
) -> dict:
    """The settings of a `forceloco deploy --sim` run, checked: the force sweep, or one scenario
    (a fixed command v_x, v_y m/s, ω_z rad/s, optionally with a constant base-frame force in N,
    or a leash path), each `seconds` long, with `payload_kg` welded under the trunk."""
    if sweep and (command is not None or leash is not None or force_base is not None or payload_kg):
        raise UsageError(
            "--sweep sets its own commands and forces; drop --command, --leash, --force, --payload"
        )
    if not sweep and (command is None) == (leash is None):
        raise UsageError("give either --command VX VY WZ or --leash PATH (or --sweep)")
    return {
        "seconds": float(seconds),
        "command": None if command is None else [float(c) for c in command],
        "leash": leash,
        "payload_kg": float(payload_kg),
        "force_base": None if force_base is None else [float(f) for f in force_base],
        "sweep": sweep,
    }


def simulated(runtime: Runtime, settings: dict) -> dict:
    """A `scenario` in both physics: its figures, with the checkpoint they were measured on
    (`source`) and the `settings`."""
    s = settings
    if s["sweep"]:
        from forceloco.deploy import force_sweep

        figures = force_sweep.sweep(runtime, s["seconds"])
    else:
        figures = sim_to_sim(
            runtime,
            s["seconds"],
            None if s["command"] is None else np.asarray(s["command"]),
            s["leash"],
            s["payload_kg"],
            force_base=None if s["force_base"] is None else np.asarray(s["force_base"]),
        )
    return {"source": runtime.source, "settings": settings, **figures}


def simulated_table(result: dict) -> str:
    """The table `forceloco deploy --sim` prints for a `simulated` result (or a kept one)."""
    if result["settings"]["sweep"]:
        from forceloco.deploy import force_sweep

        return force_sweep.table(result)
    return sim_to_sim_table(result)
