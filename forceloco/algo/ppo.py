"""PPO with rsl_rl's semantics plus c·L_adapt through the shared context (§III-D, eq. (5)).

Clipped surrogate and clipped value loss, entropy bonus, batch-normalized advantages,
per-minibatch adaptive-KL learning rate, gradient clipping, one Adam over all parameters.
The forward/backward can run under bf16 autocast (the losses are computed in fp32).
"""

from __future__ import annotations

import contextlib

import torch

from forceloco.algo.config import PPOConfig
from forceloco.algo.storage import RolloutStorage
from forceloco.nets.actor_critic import ActorCritic


def native_bf16(device: torch.device | str = "cpu") -> bool:
    """Whether `device` runs bf16 matrix products natively: any GPU, a CPU with AVX512-BF16 or
    AMX. Without it (e.g. an AVX2-only CPU) oneDNN emulates them: a `cpu`-preset update took
    80–117 s instead of ≈ 3.5 s in fp32 (docs/design.md, PPO)."""
    if torch.device(device).type != "cpu":
        return True
    return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())


def precision(bf16: bool, device: torch.device | str = "cpu"):
    """The autocast context for network forwards on `device`: bf16 when asked and the device
    does it natively (`native_bf16`), else fp32. Rollouts and updates must share it, so that
    the update's first log-probs equal the rollout's (bf16 rounding would otherwise show up as
    KL and as ratio noise)."""
    kind = torch.device(device).type
    if bf16 and native_bf16(device):
        return torch.autocast(kind, dtype=torch.bfloat16)
    return contextlib.nullcontext()


def adapt_learning_rate(lr: float, kl: float, cfg: PPOConfig) -> float:
    """rsl_rl's schedule: ÷1.5 when KL > 2·desired, ×1.5 when 0 < KL < desired/2, clamped."""
    if kl > 2.0 * cfg.desired_kl:
        return max(cfg.lr_min, lr / 1.5)
    if 0.0 < kl < 0.5 * cfg.desired_kl:
        return min(cfg.lr_max, lr * 1.5)
    return lr


def gaussian_kl(mu_old, sigma_old, mu_new, sigma_new) -> torch.Tensor:
    """Mean over the batch of KL(old ‖ new) for diagonal Gaussians."""
    kl = (
        torch.log(sigma_new / sigma_old)
        + (sigma_old**2 + (mu_old - mu_new) ** 2) / (2.0 * sigma_new**2)
        - 0.5
    )
    return kl.sum(dim=-1).mean()


def surrogate_loss(log_prob, old_log_prob, advantages, clip: float) -> torch.Tensor:
    ratio = torch.exp(log_prob - old_log_prob)
    return torch.max(-advantages * ratio, -advantages * ratio.clamp(1.0 - clip, 1.0 + clip)).mean()


def clipped_value_loss(value, old_value, returns, clip: float) -> torch.Tensor:
    clipped = old_value + (value - old_value).clamp(-clip, clip)
    return torch.max((value - returns) ** 2, (clipped - returns) ** 2).mean()


class PPO:
    def __init__(self, policy: ActorCritic, cfg: PPOConfig, seed: int = 0):
        self.policy = policy
        self.cfg = cfg
        self.learning_rate = cfg.learning_rate
        context = {id(p) for p in policy.context.parameters()}
        critic = {id(p) for p in policy.critic.parameters()}
        fixed = cfg.critic_lr is not None
        groups = [
            {
                "params": [
                    p for p in policy.parameters() if id(p) not in context and not (fixed and id(p) in critic)
                ],
                "lr_scale": 1.0,
            },
            {"params": list(policy.context.parameters()), "lr_scale": cfg.context_lr_scale},
        ]
        if fixed:
            groups.append(
                {"params": list(policy.critic.parameters()), "lr_scale": 1.0, "fixed_lr": cfg.critic_lr}
            )
        # one Adam over (ψ, θ, φ); the context group steps at lr × context_lr_scale
        self.optimizer = torch.optim.Adam([g for g in groups if g["params"]], lr=cfg.learning_rate)
        self.set_learning_rate(cfg.learning_rate)
        self.generator = torch.Generator().manual_seed(seed)  # minibatch order, drawn on the CPU
        self.device = next(policy.parameters()).device

    def set_learning_rate(self, lr: float) -> None:
        """The scheduled learning rate; each parameter group steps at lr × its lr_scale, or at
        its own fixed_lr (the critic)."""
        self.learning_rate = lr
        for group in self.optimizer.param_groups:
            group["lr"] = group.get("fixed_lr") or lr * group["lr_scale"]

    @torch.no_grad()
    def _store_rollout_context(self, storage: RolloutStorage) -> None:
        """storage.data["context"] (T, N, k): the context of every sample before the update
        (the stored inputs are normalized as at rollout time, so it is the rollout's)."""
        flat = {n: v.flatten(0, 1) for n, v in storage.data.items() if n != "context"}
        with precision(self.cfg.bf16, self.device):
            context = self.policy.context(flat).float()  # (T·N, k); k = 0 for DR
        storage.data["context"] = context.unflatten(0, (storage.steps, storage.num_envs))

    def _schedule_mean(self, batch: dict[str, torch.Tensor], mean: torch.Tensor) -> torch.Tensor:
        """The action mean whose KL the schedule reads: the policy's own, or (schedule_kl
        "actor") the actor's on the rollout context."""
        if self.cfg.schedule_kl == "policy":
            return mean
        with precision(self.cfg.bf16, self.device):
            return self.policy.actor_on(batch["policy"], batch["context"]).float()

    def update(self, storage: RolloutStorage) -> dict[str, float]:
        """5 epochs × 4 minibatches over the rollout; returns mean losses and the final lr."""
        cfg, policy = self.cfg, self.policy
        sums = {"surrogate": 0.0, "value": 0.0, "entropy": 0.0, "aux": 0.0, "kl": 0.0}
        count = 0
        old_std = policy.std.detach().clone()  # state-independent: the rollout's std
        if cfg.schedule_kl == "actor":
            self._store_rollout_context(storage)
        for _ in range(cfg.epochs):
            for batch in storage.minibatches(cfg.minibatches, self.generator):
                x = dict(batch)
                x.update(policy.context.aux_inputs(batch, policy.normalizers))
                with precision(cfg.bf16, self.device):
                    mean, context = policy.actor_mean(x)
                    value = policy.value(x).float()
                mean = mean.float()
                std = policy.std.expand_as(mean)
                dist = torch.distributions.Normal(mean, std)
                log_prob = dist.log_prob(batch["actions"]).sum(-1)
                entropy = dist.entropy().sum(-1).mean()

                with torch.no_grad():
                    kl = float(gaussian_kl(batch["mean"], old_std, self._schedule_mean(batch, mean), std))
                self.set_learning_rate(adapt_learning_rate(self.learning_rate, kl, cfg))

                surrogate = surrogate_loss(log_prob, batch["log_prob"], batch["advantages"], cfg.clip)
                value_loss = clipped_value_loss(value, batch["value"], batch["returns"], cfg.clip)
                loss = surrogate + cfg.value_coef * value_loss - cfg.entropy_coef * entropy
                aux = policy.context.aux_loss(x, context)
                if aux is not None:
                    loss = loss + cfg.aux_coef * aux
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(policy.parameters(), cfg.max_grad_norm)
                self.optimizer.step()

                sums["surrogate"] += surrogate.item()
                sums["value"] += value_loss.item()
                sums["entropy"] += entropy.item()
                sums["aux"] += aux.item() if aux is not None else 0.0
                sums["kl"] += kl
                count += 1
        out = {k: v / count for k, v in sums.items()}
        out["learning_rate"] = self.learning_rate
        return out
