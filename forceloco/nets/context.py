"""What each compared controller (§IV-B) feeds its actor besides ō_t: one module per variant.

A context module maps the normalized inputs to a context vector for the actor and, where it
learns something besides PPO, returns its auxiliary loss. The PPO loss back-propagates
through the context (no detach), so the encoder is shaped by both losses.
"""

from __future__ import annotations

import torch
from torch import nn

from forceloco.env import layout
from forceloco.nets.mlp import mlp

Inputs = dict[str, torch.Tensor]

LATENT = 10  # z_t of Ours
IA_LATENT = 16  # same width as Ours' 16 estimator outputs
TARGETS = layout.TARGETS.size  # [v (3); ξ (3)]
#: uniform label-noise half-widths for [v (m/s); ξ (N)] (§III-D)
LABEL_NOISE = (0.1, 0.1, 0.1, 2.0, 2.0, 2.0)


class Context(nn.Module):
    """Base: no context (DR)."""

    size = 0
    #: whether this context reads the history (so rollouts must provide it)
    uses_history = False
    #: whether the first 6 outputs estimate [v; ξ] in normalized target units
    estimates_targets = False

    def forward(self, x: Inputs) -> torch.Tensor:
        """Context (B, size) from normalized inputs: policy, history, critic, targets."""
        return x["policy"].new_zeros(x["policy"].shape[0], 0)

    def aux_inputs(self, batch: Inputs, normalizers: nn.ModuleDict) -> Inputs:
        """Extra normalized tensors that `aux_loss` needs, made fresh for each minibatch from
        the batch's raw `raw_targets` (B, 6) and `raw_true_policy` (B, 45)."""
        return {}

    def aux_loss(self, x: Inputs, context: torch.Tensor) -> torch.Tensor | None:
        """Auxiliary loss on a minibatch, or None."""
        return None


class EstimatorContext(Context):
    """Ours: E_ψ(h̄) = (v̂̄ 3, ξ̂̄ 3, z 10), supervised on noisy normalized labels (eqs. 6–7)."""

    size = TARGETS + LATENT
    uses_history = True
    estimates_targets = True

    def __init__(self) -> None:
        super().__init__()
        self.estimator = mlp(layout.HISTORY_SIZE, self.size)
        self.register_buffer("label_noise", torch.tensor(LABEL_NOISE))

    def forward(self, x: Inputs) -> torch.Tensor:
        return self.estimator(x["history"])

    def aux_inputs(self, batch: Inputs, normalizers: nn.ModuleDict) -> Inputs:
        labels = batch["raw_targets"]
        noise = (torch.rand_like(labels) * 2 - 1) * self.label_noise
        return {"noisy_targets": normalizers["targets"](labels + noise)}

    def aux_loss(self, x: Inputs, context: torch.Tensor) -> torch.Tensor:
        estimate = context[:, :TARGETS].float()
        return ((estimate - x["noisy_targets"]) ** 2).mean()  # (1/6B)·Σ‖ŷ̄ − N_y(y_lbl)‖²


class VAEContext(Context):
    """IA (DreamWaQ-inspired): a VAE on h̄ reconstructing ō_t, KL weight β; the actor gets the
    latent mean in rollout and update alike, so their log-probs agree."""

    size = IA_LATENT
    uses_history = True

    def __init__(self, beta: float = 1.0) -> None:
        super().__init__()
        self.beta = beta
        self.encoder = mlp(layout.HISTORY_SIZE, 2 * IA_LATENT)
        self.decoder = mlp(IA_LATENT, layout.POLICY.size)
        self._logvar: torch.Tensor | None = None

    def forward(self, x: Inputs) -> torch.Tensor:
        mean, logvar = self.encoder(x["history"]).chunk(2, dim=-1)
        self._logvar = logvar
        return mean

    def aux_inputs(self, batch: Inputs, normalizers: nn.ModuleDict) -> Inputs:
        return {"true_policy": normalizers["policy"](batch["raw_true_policy"])}

    def aux_loss(self, x: Inputs, context: torch.Tensor) -> torch.Tensor:
        assert self._logvar is not None
        mean, logvar = context.float(), self._logvar.float().clamp(-10.0, 10.0)
        z = mean + torch.randn_like(mean) * (0.5 * logvar).exp()
        reconstruction = ((self.decoder(z).float() - x["true_policy"]) ** 2).mean()
        kl = -0.5 * (1 + logvar - mean**2 - logvar.exp()).sum(dim=-1).mean()
        return reconstruction + self.beta * kl


class OracleContext(Context):
    """Oracle: the simulator's normalized [v̄; ξ̄]."""

    size = TARGETS

    def forward(self, x: Inputs) -> torch.Tensor:
        return x["targets"]


VARIANTS: dict[str, type[Context]] = {
    "ours": EstimatorContext,
    "dr": Context,
    "ia": VAEContext,
    "oracle": OracleContext,
}
