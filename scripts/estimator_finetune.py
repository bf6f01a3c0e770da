"""Is an estimator under-trained? Freeze a checkpoint's policy, collect its own train-mode
rollouts (stochastic actions, observation noise, pushes, randomization, as training sees them),
then fine-tune a copy of the estimator alone on L_adapt (eq. 7, label noise as in training) at
fixed learning rates. Reports the held-out force RMSE (‖ξ̂ − ξ‖, N, base frame, last 20 % of
the samples), its standing-under-a-lift part (zero command, f_z > 40 N) and the standing
lift reading in the eval env (zero command, constant +z force, from 2 s on) before and after.

python scripts/estimator_finetune.py checkpoints/ours [--robots 512] [--iterations 40] \
    [--lr 1e-3 1e-4] [--epochs 5] [--json out.json]
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

import numpy as np
import torch

import forceloco
from forceloco.eval import rollout
from forceloco.eval.controller import Controller
from forceloco.eval.settings import SETTLE_S
from forceloco.nets.context import TARGETS
from forceloco.results import write_json
from forceloco.train import checkpoint

STEPS_PER_ITERATION = 24  # the cpu preset's rollout length
LIFTS = (30.0, 50.0, 70.0)  # N, the eval-env lift reading
MINIBATCH = 4096


@torch.no_grad()
def collect(controller: Controller, robots: int, iterations: int, seed: int) -> dict[str, torch.Tensor]:
    """Normalized histories (S, 450), raw targets (S, 6: v m/s, ξ N) and a standing mask (S,)
    from the frozen policy's train-mode rollouts."""
    policy = controller.policy
    env = forceloco.make_env(robots, seed=seed, mode="train", friction_cone=controller.friction_cone)
    env.reset()
    obs = env.observation
    history, targets, standing = [], [], []
    for _ in range(iterations * STEPS_PER_ITERATION):
        raw = {name: torch.from_numpy(value) for name, value in obs.items()}
        x = policy.normalize(raw)
        history.append(x["history"])
        targets.append(raw["targets"])
        standing.append(torch.from_numpy(~np.any(env.state.command != 0.0, axis=1)))
        obs, _, _, _ = env.step(policy.act(x)["actions"].numpy())
    return {"history": torch.cat(history), "targets": torch.cat(targets), "standing": torch.cat(standing)}


@torch.no_grad()
def force_errors(
    controller: Controller, estimator: torch.nn.Module, history: torch.Tensor, targets
) -> torch.Tensor:
    """ξ̂ − ξ (S, 3), N."""
    normalized = torch.cat([estimator(h)[:, :TARGETS] for h in history.split(65536)])
    return controller.policy.normalizers["targets"].inverse(normalized)[:, 3:] - targets[:, 3:]


def scores(controller: Controller, estimator: torch.nn.Module, data: dict, held_out: torch.Tensor) -> dict:
    lifted = held_out[data["standing"][held_out] & (data["targets"][held_out, 5] > 40.0)]
    err = force_errors(controller, estimator, data["history"][held_out], data["targets"][held_out])
    err_lift = force_errors(controller, estimator, data["history"][lifted], data["targets"][lifted])
    some = lifted.numel() > 0
    return {
        "force_rmse_n": float(err.pow(2).sum(1).mean().sqrt()),
        "standing_lift_samples": int(lifted.numel()),
        "standing_lift_rmse_n": float(err_lift.pow(2).sum(1).mean().sqrt()) if some else None,
        "standing_lift_bias_z_n": float(err_lift[:, 2].mean()) if some else None,
        "eval_standing_estimate_z_n": lift_readings(controller, estimator),
    }


def lift_readings(controller: Controller, estimator: torch.nn.Module, robots: int = 16) -> dict[str, float]:
    """Mean estimated f_z (N) per lift in the eval env with `estimator` in the policy."""
    live = controller.policy.context.estimator
    controller.policy.context.estimator = estimator
    try:
        forces = np.array([[0.0, 0.0, lift] for lift in LIFTS])
        physics = {"friction_cone": controller.friction_cone}
        res, _ = rollout.standing_under(controller, forces, robots, 6.0, seed=0, physics=physics)
    finally:
        controller.policy.context.estimator = live
    after = res.time > SETTLE_S
    return {f"{lift:g}": float(res.traces["estimate"][after, c, 2].mean()) for c, lift in enumerate(LIFTS)}


def finetune(controller: Controller, data: dict, train: torch.Tensor, lr: float, epochs: int, seed: int):
    """A copy of the estimator after `epochs` passes of Adam at `lr` on L_adapt over `train`."""
    context = controller.policy.context
    normalize = controller.policy.normalizers["targets"]
    estimator = copy.deepcopy(context.estimator)
    optimizer = torch.optim.Adam(estimator.parameters(), lr=lr)
    generator = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        for batch in train[torch.randperm(train.numel(), generator=generator)].split(MINIBATCH):
            labels = data["targets"][batch]
            labels = labels + (torch.rand(labels.shape, generator=generator) * 2 - 1) * context.label_noise
            loss = ((estimator(data["history"][batch])[:, :TARGETS] - normalize(labels)) ** 2).mean()
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
    return estimator


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--robots", type=int, default=512)
    parser.add_argument("--iterations", type=int, default=40, help="rollouts of 24 steps to collect")
    parser.add_argument("--lr", type=float, nargs="+", default=[1e-3, 1e-4])
    parser.add_argument("--epochs", type=int, default=5)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    controller = Controller.load(args.checkpoint)
    if not controller.policy.context.estimates_targets:
        parser.error(f"{args.checkpoint} is a {controller.variant!r} checkpoint, which has no estimator")
    torch.manual_seed(args.seed)
    data = collect(controller, args.robots, args.iterations, args.seed)
    split = int(0.8 * data["targets"].shape[0])
    train, held_out = torch.arange(split), torch.arange(split, data["targets"].shape[0])
    rows = {"as trained": scores(controller, controller.policy.context.estimator, data, held_out)}
    for lr in args.lr:
        estimator = finetune(controller, data, train, lr, args.epochs, args.seed)
        rows[f"lr {lr:g}"] = scores(controller, estimator, data, held_out)
    lifts = " / ".join(f"{lift:g}" for lift in LIFTS)
    print(
        f"| estimator | held-out force RMSE | standing, f_z > 40 N: RMSE, z bias | eval standing +{lifts} N |"
    )
    print("|---|---|---|---|")
    for name, row in rows.items():
        reading = " / ".join(f"{v:.1f}" for v in row["eval_standing_estimate_z_n"].values())
        lifted = (
            f"{row['standing_lift_rmse_n']:.2f} N, {row['standing_lift_bias_z_n']:+.2f} N"
            if row["standing_lift_samples"]
            else "no samples"
        )
        count = row["standing_lift_samples"]
        print(f"| {name} | {row['force_rmse_n']:.2f} N | {lifted} ({count}) | {reading} N |")
    if args.json:
        report = {
            "source": checkpoint.source(args.checkpoint),
            "samples": int(data["targets"].shape[0]),
            "train_samples": split,
            "epochs": args.epochs,
            "rows": rows,
        }
        write_json(args.json, report)


if __name__ == "__main__":
    main()
