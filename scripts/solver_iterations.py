"""How many iterations does MuJoCo's constraint solver take per physics step? The checkpoint's
own training env (its config: commands, random forces, noise; the CPU backend) with each
friction cone, the policy's mean actions, `solver_niter` of the first island after each control
step's last substep. Shows whether capping `opt.iterations` could cut the physics time: only
if the solver often runs far past a cap. Prints a table and writes JSON.

python scripts/solver_iterations.py checkpoints/ours [--robots 32] [--seconds 6] [--json out.json]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import get_args

import numpy as np

from forceloco.env.core import Go1Env
from forceloco.eval.controller import Controller
from forceloco.results import write_json
from forceloco.robot import go1
from forceloco.train import checkpoint
from forceloco.train.config import config_from_dict


def solver_iterations(ckpt_path: Path, cone: go1.FrictionCone, robots: int, seconds: float) -> dict:
    """Solver iterations per physics step over `seconds` of the checkpoint's training env."""
    ckpt = checkpoint.load(ckpt_path)
    env_cfg = dataclasses.replace(config_from_dict(ckpt["config"]).env, friction_cone=cone)
    env = Go1Env(robots, seed=0, config=env_cfg)
    controller = Controller.from_checkpoint(ckpt, str(ckpt_path))
    niter = env.backend.batch.bind("solver_niter")
    obs, counts = env.reset(), []
    for _ in range(round(seconds / go1.CONTROL_DT)):
        obs = env.step(controller(obs)[0])[0]
        counts.append(niter[:, 0].copy())
    counts = np.concatenate(counts)
    model = env.backend.model
    return {
        "cone": cone,
        "mean": float(counts.mean()),
        "median": float(np.median(counts)),
        "p95": float(np.percentile(counts, 95)),
        "max": int(counts.max()),
        "opt_iterations": int(model.opt.iterations),
        "opt_tolerance": float(model.opt.tolerance),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--robots", type=int, default=32)
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    cones = get_args(go1.FrictionCone)
    rows = [solver_iterations(args.checkpoint, cone, args.robots, args.seconds) for cone in cones]
    print(f"solver iterations per physics step ({args.robots} robots, {args.seconds:g} s, {args.checkpoint})")
    print("| cone | mean | median | 95th percentile | max | allowed (tolerance) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['cone']} | {r['mean']:.2f} | {r['median']:g} | {r['p95']:g} | {r['max']} | "
            f"{r['opt_iterations']} ({r['opt_tolerance']:g}) |"
        )
    if args.json:
        data = {"source": checkpoint.source(args.checkpoint), "robots": args.robots, "seconds": args.seconds}
        write_json(args.json, {**data, "rows": rows})


if __name__ == "__main__":
    main()
