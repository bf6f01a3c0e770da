"""Which parameters make the KL? One PPO update (5 epochs × 4 minibatches) at a fixed
learning rate from a training checkpoint, stepping only one parameter group at a time
(estimator, actor, log-std, critic, or all), then the KL(old ‖ new) of the action
distribution over the whole rollout. The gradient-norm clip still sees every gradient, as in
training; the other groups' gradients are simply not applied."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import torch

from forceloco.algo.ppo import PPO, gaussian_kl, precision
from forceloco.bench.common import report
from forceloco.train import checkpoint
from forceloco.train.runner import Runner, config_from_dict


def groups(policy) -> dict[str, list[torch.nn.Parameter]]:
    """Parameter groups by network: the context encoder, actor, log-std and critic."""
    out = {
        "context": list(policy.context.parameters()),
        "actor": list(policy.actor.parameters()),
        "log_std": [policy.log_std],
        "critic": list(policy.critic.parameters()),
    }
    out["all"] = [p for ps in out.values() for p in ps]
    return {k: v for k, v in out.items() if v}


def rollout_kl(policy, storage, old_std: torch.Tensor, bf16: bool) -> float:
    """KL(rollout policy ‖ `policy`) over every stored sample."""
    total = storage.steps * storage.num_envs
    flat = {name: v.reshape(total, *v.shape[2:]) for name, v in storage.data.items()}
    with torch.no_grad():
        with precision(bf16):
            mean, _ = policy.actor_mean(flat)
        return float(gaussian_kl(flat["mean"], old_std, mean.float(), policy.std.expand_as(mean)))


def measure(runner: Runner, group: str, lr: float, context_lr_scale: float = 1.0) -> dict:
    """KL after one fixed-lr update that steps only `group` at `lr` ("trained": every group,
    the context at lr × context_lr_scale, as training does); the runner is left unchanged."""
    policy = copy.deepcopy(runner.policy)
    cfg = dataclasses.replace(
        runner.ppo.cfg, learning_rate=lr, lr_min=lr, lr_max=lr, context_lr_scale=context_lr_scale
    )
    ppo = PPO(policy, cfg)
    params = groups(policy)["all" if group == "trained" else group]
    if group != "trained":
        ppo.optimizer = torch.optim.Adam([{"params": params, "lr_scale": 1.0}], lr=lr)
    # carry over Adam's moments of these parameters from the run's optimizer
    source = dict(zip(runner.policy.parameters(), policy.parameters(), strict=True))
    for old, new in source.items():
        if new in set(params) and old in runner.ppo.optimizer.state:
            ppo.optimizer.state[new] = copy.deepcopy(runner.ppo.optimizer.state[old])
    old_std = runner.policy.std.detach().clone()
    losses = ppo.update(runner.storage)
    return {
        "group": group,
        "lr": lr,
        "kl_after": rollout_kl(policy, runner.storage, old_std, cfg.bf16),
        "kl_minibatch_mean": losses["kl"],
    }


def run(path: Path, lrs: tuple[float, ...] = (1e-4, 1e-3), json_path: Path | None = None) -> dict:
    """Collect one rollout with the checkpoint's training env, then `measure` every group, and
    every group together with the run's context learning-rate scale ("trained")."""
    ckpt = checkpoint.load(path)
    runner = Runner(config_from_dict(ckpt["config"]), Path("/nonexistent"))
    runner.restore(ckpt)
    runner.collect()
    scale = runner.ppo.cfg.context_lr_scale
    rows = [measure(runner, g, lr) for lr in lrs for g in groups(runner.policy)]
    rows += [{**measure(runner, "trained", lr, scale), "context_lr_scale": scale} for lr in lrs]
    result = {
        "benchmark": "kl_attribution",
        "checkpoint": str(path),
        "iteration": ckpt["iteration"],
        "action_std": runner.policy.std.mean().item(),
        "rows": rows,
    }
    table = [("group @ lr", "KL over the rollout after one update (mean of the 20 minibatch KLs)")]
    table += [
        (f"{r['group']} @ {r['lr']:g}", f"{r['kl_after']:.4g} ({r['kl_minibatch_mean']:.4g})") for r in rows
    ]
    report(f"KL attribution, {path} (iteration {ckpt['iteration']})", table, result, json_path)
    return result
