"""What caps the estimate of a lift on a standing robot? The batched eval env (training
physics, no noise) with a zero command and a constant upward force f_z on the trunk, read
three ways per lift: as deployed (the actor gets the estimate, mean actions); with the training
rollouts' action noise (mean + σ·ε, σ the policy's learned std); and with the actor given the
true force (`forceloco check --true-estimates`' diagnostic), which shows how much of the
reading comes from the posture the actor takes. Mean estimate of f_z and base height from 2 s
on; prints a table and writes JSON.

python scripts/standing_lift.py checkpoints/ours [--lifts 30 50 70] [--robots 16] [--seconds 6] \
    [--json out.json]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import forceloco
from forceloco.eval import rollout
from forceloco.eval.controller import Controller
from forceloco.eval.settings import SETTLE_S
from forceloco.results import write_json
from forceloco.train import checkpoint

READINGS = ("deployed", "action_noise", "true_force")


class NoisyActions:
    """A controller whose actions carry the training rollouts' Gaussian noise (seeded)."""

    def __init__(self, controller: Controller, seed: int):
        self.controller = controller
        self.std = controller.policy.std.detach().numpy()
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray | None]:
        actions, estimates = self.controller(obs)
        noise = self.std * self.rng.standard_normal(actions.shape)
        return (actions + noise).astype(actions.dtype), estimates


def readings(path: Path, lifts: list[float], robots: int, seconds: float, seed: int) -> dict[str, dict]:
    """Per reading, per lift (N): mean estimated f_z (N) and base height (m) after settling."""
    out = {}
    for reading in READINGS:
        controller = Controller.load(path, true_estimates=reading == "true_force")
        actor = NoisyActions(controller, seed) if reading == "action_noise" else controller
        forces = np.repeat([[0.0, 0.0, lift] for lift in lifts], robots, axis=0)
        env = forceloco.make_env(len(forces), seed=seed, mode="eval", friction_cone=controller.friction_cone)
        env.reset()
        env.set_force(forces)
        env.set_command(np.zeros(3))
        res = rollout.run(env, actor, round(seconds / env.dt), conditions=len(lifts))
        after = res.time > SETTLE_S
        out[reading] = {
            f"{lift:g}": {
                "estimate_z_n": float(res.traces["estimate"][after, c, 2].mean()),
                "base_height_m": float(res.traces["height"][after, c].mean()),
                "falls": int(res.fell[c].sum()),
            }
            for c, lift in enumerate(lifts)
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--lifts", type=float, nargs="+", default=[30, 50, 70], help="upward forces, N")
    parser.add_argument("--robots", type=int, default=16, help="robots per lift")
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    if args.seconds <= SETTLE_S:
        parser.error(f"--seconds must exceed the {SETTLE_S} s settling time")
    result = readings(args.checkpoint, args.lifts, args.robots, args.seconds, args.seed)
    print("| lift f_z (N) | " + " | ".join(f"{r}: estimate (N), height (m)" for r in READINGS) + " |")
    print("|---|" + "---|" * len(READINGS))
    for lift in args.lifts:
        cells = [result[r][f"{lift:g}"] for r in READINGS]
        text = " | ".join(f"{c['estimate_z_n']:+.1f}, {c['base_height_m']:.3f}" for c in cells)
        print(f"| {lift:+g} | {text} |")
    if args.json:
        report = {
            "source": checkpoint.source(args.checkpoint),
            "robots": args.robots,
            "seconds": args.seconds,
            "seed": args.seed,
            "readings": result,
        }
        write_json(args.json, report)


if __name__ == "__main__":
    main()
