"""Empirical (running mean/std) normalizer, frozen after a sample budget (§III-D)."""

from __future__ import annotations

import torch
from torch import nn

EPS = 0.01  # N(x) = (x − μ) / (σ + 0.01)


class EmpiricalNormalizer(nn.Module):
    """Tracks mean and std of its inputs (Chan's parallel update) until `until` samples
    (training sets it: TrainConfig.freeze_normalizers_after; None: never frozen)."""

    def __init__(self, size: int, until: int | None = None):
        super().__init__()
        self.until = until
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("var", torch.ones(size))
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))

    @property
    def std(self) -> torch.Tensor:
        return self.var.sqrt()

    @property
    def frozen(self) -> bool:
        return self.until is not None and float(self.count) >= self.until

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Fold a batch (B, size) into the statistics, unless frozen."""
        if self.frozen or x.shape[0] == 0:
            return
        n = x.shape[0]
        batch_var, batch_mean = torch.var_mean(x, dim=0, correction=0)  # one pass
        total = float(self.count) + n
        w = n / total
        delta = batch_mean - self.mean
        self.mean += w * delta
        self.var = (1 - w) * self.var + w * batch_var + w * (1 - w) * delta**2
        self.count += n

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / (self.std + EPS)

    def inverse(self, y: torch.Tensor) -> torch.Tensor:
        """Physical values from normalized ones (eq. 8)."""
        return y * (self.std + EPS) + self.mean
