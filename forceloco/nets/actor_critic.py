"""Actor, critic, context module and their four empirical normalizers in one module."""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

from forceloco.env import layout
from forceloco.errors import UsageError
from forceloco.nets.context import VARIANTS, Context, Inputs
from forceloco.nets.mlp import mlp
from forceloco.nets.normalizer import EmpiricalNormalizer
from forceloco.robot.go1 import NUM_JOINTS


class ActorCritic(nn.Module):
    """π_θ([ō; context]) → Gaussian over 12 actions (state-independent std), V_φ(s̄) → 1.
    `freeze_after`: samples after which the normalizers stop updating (training passes
    TrainConfig.freeze_normalizers_after; None: they never freeze)."""

    def __init__(self, variant: str, init_std: float = 1.0, freeze_after: int | None = None):
        super().__init__()
        if variant not in VARIANTS:
            raise UsageError(f"unknown variant {variant!r}; choose one of {', '.join(VARIANTS)}")
        self.variant = variant
        self.context: Context = VARIANTS[variant]()
        self.actor = mlp(layout.POLICY.size + self.context.size, NUM_JOINTS)
        self.critic = mlp(layout.CRITIC.size, 1)
        self.log_std = nn.Parameter(torch.full((NUM_JOINTS,), math.log(init_std)))
        self.normalizers = nn.ModuleDict(
            {
                "policy": EmpiricalNormalizer(layout.POLICY.size, freeze_after),
                "history": EmpiricalNormalizer(layout.HISTORY_SIZE, freeze_after),
                "critic": EmpiricalNormalizer(layout.CRITIC.size, freeze_after),
                "targets": EmpiricalNormalizer(layout.TARGETS.size, freeze_after),
            }
        )

    # ---------------------------------------------------------------- inputs
    def update_normalizers(self, raw: Inputs) -> None:
        for name, norm in self.normalizers.items():
            norm.update(raw[name])

    def normalize(self, raw: Inputs) -> Inputs:
        """Normalized copies of the raw inputs this variant reads."""
        out = {name: self.normalizers[name](raw[name]) for name in ("policy", "critic", "targets")}
        if self.context.uses_history:
            out["history"] = self.normalizers["history"](raw["history"])
        return out

    # ---------------------------------------------------------------- heads
    def actor_mean(self, x: Inputs, true_estimates: Sequence[str] = ()) -> tuple[torch.Tensor, torch.Tensor]:
        """(action mean (B, 12), context (B, k)) from normalized inputs.

        `true_estimates` (diagnostic, variants that estimate): the segments of the targets
        ("lin_vel", "force": `layout.TARGETS`) for which the actor gets the simulator's
        normalized value in place of the estimate (z and the others stay); the returned
        context is still the estimator's own, so its estimates can be scored alongside.
        """
        context = self.context(x)
        if not true_estimates:
            return self.actor_on(x["policy"], context), context
        if not self.context.estimates_targets:
            raise UsageError(
                f"true estimates need a variant that estimates v and ξ (ours), not {self.variant!r}"
            )
        unknown = sorted(set(true_estimates) - set(layout.TARGETS.names))
        if unknown:
            names = ", ".join(layout.TARGETS.names)
            raise UsageError(f"true estimates of {', '.join(unknown)}: choose from {names}")
        actor_context = context.clone()
        for name in true_estimates:
            part = layout.TARGETS.slice(name)
            actor_context[:, part] = x["targets"][:, part].to(context.dtype)
        return self.actor_on(x["policy"], actor_context), context

    def actor_on(self, policy_obs: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """Action mean (B, 12) of the actor on normalized ō (B, 45) and a given context (B, k)."""
        return self.actor(torch.cat([policy_obs, context.to(policy_obs.dtype)], dim=-1))

    def value(self, x: Inputs) -> torch.Tensor:
        return self.critic(x["critic"]).squeeze(-1)

    @property
    def std(self) -> torch.Tensor:
        return self.log_std.exp()

    def distribution(self, mean: torch.Tensor) -> torch.distributions.Normal:
        return torch.distributions.Normal(mean.float(), self.std.expand_as(mean))

    def estimates(self, context: torch.Tensor) -> torch.Tensor | None:
        """Physical [v̂ (m/s); ξ̂ (N)] (B, 6) from the context (eq. 8), for variants that estimate."""
        if not self.context.estimates_targets:
            return None
        return self.normalizers["targets"].inverse(context[:, : layout.TARGETS.size].float())

    @torch.no_grad()
    def act(self, x: Inputs) -> dict[str, torch.Tensor]:
        """Sample actions for a rollout step from normalized inputs."""
        mean, context = self.actor_mean(x)
        dist = self.distribution(mean)
        actions = dist.sample()
        out = {
            "actions": actions,
            "log_prob": dist.log_prob(actions).sum(-1),
            "value": self.value(x).float(),
            "mean": mean.float(),
        }
        estimates = self.estimates(context)
        if estimates is not None:
            out["estimates"] = estimates
        return out
