"""How far up does the estimate follow a constant force? One simulated Go1 (the deployment
path: export → onnxruntime), standing and walking at 1 m/s, under a ladder of constant forces
along one base axis; per rung the estimate's mean and std along that axis, the base height and
the calves' mean PD deflection q − q_des (what a standing robot's joints show of a load: the
training noise on q is U(±0.01) rad per reading), from 2 s on (the force sweep's settling time).
Prints a table and writes JSON.

python scripts/force_ladder.py checkpoints/ours --axis z --forces 30 40 45 50 55 60 70 \
    [--contacts training|menagerie] [--seconds 10] [--json out.json]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from forceloco.deploy.export import runtime_for
from forceloco.deploy.force_sweep import MOTIONS
from forceloco.deploy.leash_trial import SETTLE_S
from forceloco.deploy.sim_to_sim import PHYSICS
from forceloco.deploy.single_robot import SimGo1, simulate
from forceloco.results import write_json
from forceloco.robot import go1


def rung(runtime, contacts: str, command: tuple[float, ...], force: np.ndarray, seconds: float) -> dict:
    """The estimate along `force`'s axis (mean, std, N), base height (m) and calf deflection
    (rad) under it."""
    kind, dt = PHYSICS[contacts]  # the sim-to-sim checks' contacts and time step
    sim = SimGo1(kind, dt, 0.0, training_cone=runtime.friction_cone)
    calves = [go1.JOINT_NAMES.index(f"{leg}_calf_joint") for leg in go1.LEGS]
    deflection = []  # per tick, before the new target: q − q_des of the target held until now

    def record(s: SimGo1, _row: dict) -> None:
        deflection.append(float(np.mean(s.reading().joint_pos[calves] - s.data.ctrl[calves])))

    result = simulate(
        runtime, sim, seconds, command=np.asarray(command, dtype=float), force_base=force, on_tick=record
    )
    after = result["t"] >= SETTLE_S
    axis = int(np.flatnonzero(force)[0])
    along = result["force_est"][after, axis]
    return {
        "estimate_mean_n": float(along.mean()),
        "estimate_std_n": float(along.std()),
        "base_height_m": float(result["pos"][after, 2].mean()),
        "calf_deflection_rad": float(np.asarray(deflection)[after].mean()),
        "fell": bool(result["fell"]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--axis", choices=("x", "y", "z"), default="z")
    parser.add_argument("--forces", type=float, nargs="+", default=[30, 40, 45, 50, 55, 60, 70])
    parser.add_argument("--contacts", choices=tuple(PHYSICS), default="training")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    if 0.0 in args.forces:
        parser.error("--forces: each rung needs a force other than 0 N along the axis")
    runtime = runtime_for(args.checkpoint)
    rows = []
    print(
        f"| motion | force {args.axis} (N) | estimate (N) | base height (m) | calf q − q_des (rad) | fell |"
    )
    print("|---|---|---|---|---|---|")
    for motion, command in MOTIONS.items():
        for magnitude in args.forces:
            force = np.zeros(3)
            force["xyz".index(args.axis)] = magnitude
            row = {"motion": motion, "force_n": magnitude}
            row.update(rung(runtime, args.contacts, command, force, args.seconds))
            rows.append(row)
            print(
                f"| {motion} | {magnitude:+g} | {row['estimate_mean_n']:+.1f} ± {row['estimate_std_n']:.1f} "
                f"| {row['base_height_m']:.3f} | {row['calf_deflection_rad']:+.4f} "
                f"| {'yes' if row['fell'] else 'no'} |",
                flush=True,
            )
    if args.json:
        report = {
            "source": runtime.source,
            "axis": args.axis,
            "contacts": args.contacts,
            "seconds": args.seconds,
            "commands": MOTIONS,
            "rows": rows,
        }
        write_json(args.json, report)


if __name__ == "__main__":
    main()
