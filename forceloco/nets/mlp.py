"""The MLP every network is built from: [512, 256, 128] ELU hidden layers (§III-C)."""

from __future__ import annotations

from collections.abc import Sequence

from torch import nn

HIDDEN = (512, 256, 128)


def mlp(inputs: int, outputs: int, hidden: Sequence[int] = HIDDEN) -> nn.Sequential:
    """Linear–ELU stack ending in a linear layer of `outputs`."""
    layers: list[nn.Module] = []
    width = inputs
    for h in hidden:
        layers += [nn.Linear(width, h), nn.ELU()]
        width = h
    layers.append(nn.Linear(width, outputs))
    return nn.Sequential(*layers)
