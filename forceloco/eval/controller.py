"""A trained controller for evaluation: frozen normalizers, actor mean, physical estimates."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from forceloco.nets.actor_critic import ActorCritic
from forceloco.robot import go1
from forceloco.train import checkpoint
from forceloco.train.average import policy_weights


class Controller:
    """Maps the env's observation dict to deterministic actions (and [v̂; ξ̂] if estimated)."""

    def __init__(
        self,
        policy: ActorCritic,
        source: str = "",
        true_estimates: Sequence[str] = (),
        friction_cone: go1.FrictionCone = go1.FRICTION_CONE,
    ):
        """`true_estimates`: the estimates ("lin_vel", "force"; `layout.TARGETS`) for which the
        actor is fed the simulator's value (a diagnostic that separates estimation errors from
        policy errors, and one estimate's from the other's);
        `friction_cone`: the feet-floor cone the policy trained on, which evaluations use
        unless told otherwise."""
        self.policy = policy.eval()
        self.variant = policy.variant
        self.source = source
        self.true_estimates = tuple(true_estimates)
        self.friction_cone = friction_cone

    @classmethod
    def load(cls, path: Path, variant: str | None = None, true_estimates: Sequence[str] = ()) -> Controller:
        return cls.from_checkpoint(checkpoint.load(Path(path), variant), str(path), true_estimates)

    @classmethod
    def from_checkpoint(cls, ckpt: dict, source: str = "", true_estimates: Sequence[str] = ()) -> Controller:
        """A controller from a loaded (checked) checkpoint dict."""
        policy = ActorCritic(ckpt["variant"])
        policy.load_state_dict(policy_weights(ckpt))
        return cls(policy, source, true_estimates, checkpoint.friction_cone(ckpt))

    @torch.no_grad()
    def __call__(self, obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray | None]:
        """(actions (N, 12), estimates (N, 6) [m/s; N] base frame or None)."""
        raw = {name: torch.from_numpy(value) for name, value in obs.items()}
        mean, context = self.policy.actor_mean(self.policy.normalize(raw), self.true_estimates)
        estimates = self.policy.estimates(context)
        return mean.numpy(), None if estimates is None else estimates.numpy()
