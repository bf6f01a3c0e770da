"""What caps the estimate of a lift on a standing robot? The batched eval env (training
physics, no noise) with a zero command and a constant upward force f_z on the trunk, read
three ways per lift: as deployed (the actor gets the estimate, mean actions); with the training
rollouts' action noise (mean + σ·ε, σ the policy's learned std); and with the actor given the
true force (`forceloco check --true-estimates`' diagnostic), which shows how much of the
reading comes from the posture the actor takes. Mean estimate of f_z and base height from 2 s
on. Then integrated gradients of the estimated f_z along the straight path between the mean
deployed histories under the lowest and the highest lift (at the rollout's end) split the
estimate's rise among the observation segments (joint positions, last actions, ...). Prints
tables and writes JSON.

python scripts/standing_lift.py checkpoints/ours [--lifts 30 50 70] [--robots 16] [--seconds 6] \
    [--json out.json]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from forceloco.env import layout
from forceloco.eval import rollout
from forceloco.eval.controller import Controller
from forceloco.eval.settings import SETTLE_S
from forceloco.results import write_json
from forceloco.robot import go1
from forceloco.train import checkpoint

READINGS = ("deployed", "action_noise", "true_force")
PATH_STEPS = 64  # midpoint rule along the integrated-gradients path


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


def readings(
    controller: Controller, lifts: list[float], robots: int, seconds: float, seed: int
) -> tuple[dict[str, dict], torch.Tensor]:
    """Per reading, per lift (N): mean estimated f_z (N) and base height (m) after settling;
    and the deployed robots' mean raw history per lift at the end (len(lifts), 450). The three
    readings share the deployed `controller`'s policy."""
    given = layout.TARGETS.names  # the simulator's v and ξ
    true_force = Controller(controller.policy, controller.source, given, controller.friction_cone)
    actors = dict(zip(READINGS, (controller, NoisyActions(controller, seed), true_force), strict=True))
    forces = np.array([[0.0, 0.0, lift] for lift in lifts])
    physics = {"friction_cone": controller.friction_cone}
    out = {}
    for reading, actor in actors.items():
        res, env = rollout.standing_under(actor, forces, robots, seconds, seed, physics=physics)
        after = res.time > SETTLE_S
        out[reading] = {
            f"{lift:g}": {
                "estimate_z_n": float(res.traces["estimate"][after, c, 2].mean()),
                "base_height_m": float(res.traces["height"][after, c].mean()),
                "falls": int(res.fell[c].sum()),
            }
            for c, lift in enumerate(lifts)
        }
        if reading == "deployed":
            raw = torch.from_numpy(env.observation["history"]).reshape(len(lifts), robots, -1).mean(1)
    return out, raw


def estimated_fz(controller: Controller, history: torch.Tensor) -> torch.Tensor:
    """The estimator's f_z (B,), N, from normalized histories (B, 450)."""
    policy = controller.policy
    return policy.estimates(policy.context({"history": history}))[:, 5]


def calf_change(raw_low: torch.Tensor, raw_high: torch.Tensor) -> dict[str, float]:
    """Mean change of the calves' q and q_des (rad) from history `raw_low` to `raw_high`."""
    calves = slice(2, go1.NUM_JOINTS, len(go1.JOINT_KINDS))  # (hip, thigh, calf) per leg
    delta = (raw_high - raw_low).view(layout.HISTORY_LENGTH, layout.POLICY.size)
    q = delta[:, layout.POLICY.slice("joint_pos")][:, calves].mean()
    q_des = go1.ACTION_SCALE * delta[:, layout.POLICY.slice("last_action")][:, calves].mean()
    return {"calf_q_change_rad": float(q), "calf_q_des_change_rad": float(q_des)}


def attribution(controller: Controller, raw_low: torch.Tensor, raw_high: torch.Tensor) -> dict:
    """Integrated gradients of the estimated f_z from raw history `raw_low` to `raw_high`
    (450,), in the normalized inputs the estimator reads, summed per observation segment over
    the 10 steps (N); the segments add up to the endpoints' difference up to the path's
    discretization."""
    normalize = controller.policy.normalizers["history"]
    low, high = normalize(raw_low[None])[0], normalize(raw_high[None])[0]
    alphas = (torch.arange(PATH_STEPS) + 0.5) / PATH_STEPS
    points = (low + alphas[:, None] * (high - low)).requires_grad_(True)
    grad = torch.autograd.grad(estimated_fz(controller, points).sum(), points)[0].mean(0)
    per_step = (grad * (high - low)).view(layout.HISTORY_LENGTH, layout.POLICY.size)
    with torch.no_grad():
        ends = estimated_fz(controller, torch.stack([low, high]))
    return {
        "estimate_low_n": float(ends[0]),
        "estimate_high_n": float(ends[1]),
        "segments_n": {
            seg.name: float(per_step[:, layout.POLICY.slice(seg.name)].sum())
            for seg in layout.POLICY.segments
        },
        **calf_change(raw_low, raw_high),
    }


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
    controller = Controller.load(args.checkpoint)  # as deployed: the guard, readings, attribution
    if not controller.policy.context.estimates_targets:
        parser.error(f"{args.checkpoint} has no force estimate to read (an ours checkpoint has)")
    if args.seconds <= SETTLE_S:
        parser.error(f"--seconds must exceed the {SETTLE_S} s settling time")
    result, histories = readings(controller, args.lifts, args.robots, args.seconds, args.seed)
    print("| lift f_z (N) | " + " | ".join(f"{r}: estimate (N), height (m)" for r in READINGS) + " |")
    print("|---|" + "---|" * len(READINGS))
    for lift in args.lifts:
        cells = [result[r][f"{lift:g}"] for r in READINGS]
        text = " | ".join(f"{c['estimate_z_n']:+.1f}, {c['base_height_m']:.3f}" for c in cells)
        print(f"| {lift:+g} | {text} |")
    low, high = int(np.argmin(args.lifts)), int(np.argmax(args.lifts))
    parts = attribution(controller, histories[low], histories[high])
    parts["lifts_n"] = [args.lifts[low], args.lifts[high]]
    print(
        f"\nintegrated gradients, deployed {args.lifts[low]:+g} → {args.lifts[high]:+g} N: estimate "
        f"{parts['estimate_low_n']:+.1f} → {parts['estimate_high_n']:+.1f} N, by segment: "
        + ", ".join(f"{name} {value:+.2f} N" for name, value in parts["segments_n"].items())
        + f"; calves: q {parts['calf_q_change_rad']:+.4f} rad, "
        + f"q_des {parts['calf_q_des_change_rad']:+.4f} rad"
    )
    if args.json:
        report = {
            "source": checkpoint.source(args.checkpoint),
            "robots": args.robots,
            "seconds": args.seconds,
            "seed": args.seed,
            "readings": result,
            "attribution": parts,
        }
        write_json(args.json, report)


if __name__ == "__main__":
    main()
