"""Weight averaging over the end of a run: the uniform mean of the acting networks' weights
at every checkpoint from `TrainConfig.average_from` on (stochastic weight averaging with a
cycle of `save_interval` iterations). The average is what evaluation and export use; PPO keeps
training the live weights, so averaging does not change the run. The mean over a run's saved
checkpoints (scripts/average_checkpoints.py) is the same average. Why:
docs/training.md#weight-averaging."""

from __future__ import annotations

from typing import Any

import torch

#: state-dict prefixes that are not averaged: the critic does not act, and the normalizers are
#: frozen before averaging starts (TrainConfig checks it), so the live ones are the average's
KEPT_LIVE = ("critic.", "normalizers.")


def averaged(name: str, value: torch.Tensor) -> bool:
    """Is this state-dict entry one of the averaged acting weights?"""
    return value.is_floating_point() and not name.startswith(KEPT_LIVE)


class WeightAverage:
    """Running uniform mean of a policy's acting weights (float32, on the CPU)."""

    def __init__(self) -> None:
        self.count = 0
        self.first = self.last = 0  # iterations of the first and last weights averaged
        self.weights: dict[str, torch.Tensor] = {}

    def update(self, state: dict[str, torch.Tensor], iteration: int) -> None:
        """Add the weights (a policy's state_dict) after `iteration`:
        mean_n = mean_{n-1} + (w − mean_{n-1}) / n."""
        self.count += 1
        self.first = self.first if self.count > 1 else iteration
        self.last = iteration
        for name, value in state.items():
            if not averaged(name, value):
                continue
            value = value.detach().to("cpu", torch.float32)
            if self.count == 1:
                self.weights[name] = value.clone()
            else:
                self.weights[name] += (value - self.weights[name]) / self.count

    def state_dict(self) -> dict[str, Any]:
        return {
            "count": self.count,
            "first": self.first,
            "last": self.last,
            "weights": {k: v.clone() for k, v in self.weights.items()},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.count, self.first, self.last = int(state["count"]), int(state["first"]), int(state["last"])
        self.weights = {k: v.clone() for k, v in state["weights"].items()}


def policy_weights(ckpt: dict[str, Any]) -> dict[str, torch.Tensor]:
    """The state_dict that acts for a checkpoint: its live weights, with the averaged ones in
    place where the run averaged (a checkpoint saved at or after `average_from`)."""
    average = ckpt.get("average")
    if not average or not average["count"]:
        return ckpt["model"]
    return {**ckpt["model"], **average["weights"]}
