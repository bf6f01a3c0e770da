"""Preallocated rollout storage (T steps × N envs) and generalized advantage estimation."""

from __future__ import annotations

import torch

from forceloco.env import layout
from forceloco.robot.go1 import NUM_JOINTS

#: per-sample fields a rollout stores, with their widths: network inputs normalized as they
#: were at rollout time (so update and rollout log-probs agree), plus raw labels
FIELDS = {
    "policy": layout.POLICY.size,
    "history": layout.HISTORY_SIZE,
    "critic": layout.CRITIC.size,
    "targets": layout.TARGETS.size,
    "raw_targets": layout.TARGETS.size,
    "raw_true_policy": layout.POLICY.size,
    "actions": NUM_JOINTS,
    "mean": NUM_JOINTS,
}


class RolloutStorage:
    """Tensors (T, N, ·) for one PPO iteration; `history` only when the variant reads it."""

    def __init__(self, steps: int, num_envs: int, store_history: bool, device: torch.device | str = "cpu"):
        self.steps, self.num_envs = steps, num_envs
        shape = (steps, num_envs)
        self.data = {
            name: torch.zeros(*shape, width, device=device)
            for name, width in FIELDS.items()
            if name != "history" or store_history
        }
        for name in ("log_prob", "value", "reward", "done", "returns", "advantages"):
            self.data[name] = torch.zeros(shape, device=device)
        self.step = 0

    def add(self, **fields: torch.Tensor) -> None:
        if self.step >= self.steps:
            raise RuntimeError("rollout storage is full; call clear() after the update")
        for name, value in fields.items():
            if name in self.data:
                self.data[name][self.step].copy_(value)
        self.step += 1

    def add_step(
        self,
        x: dict[str, torch.Tensor],
        raw: dict[str, torch.Tensor],
        out: dict[str, torch.Tensor],
        reward: torch.Tensor,
        done: torch.Tensor,
    ) -> None:
        """Store one rollout step: normalized inputs `x`, raw labels from `raw`, the policy's
        `out` (actions, mean, log_prob, value), reward (N,) and done (N,) as floats."""
        self.add(
            **x,
            raw_targets=raw["targets"],
            raw_true_policy=raw["critic"][:, : layout.POLICY.size],
            actions=out["actions"],
            mean=out["mean"],
            log_prob=out["log_prob"],
            value=out["value"],
            reward=reward,
            done=done,
        )

    def clear(self) -> None:
        self.step = 0

    @torch.no_grad()
    def compute_returns(self, last_value: torch.Tensor, gamma: float, lam: float) -> None:
        """GAE(γ, λ); `reward` already holds γ·V for time-outs (bootstrapping), `done` ends
        the recursion. Advantages are normalized over the whole batch (rsl_rl)."""
        d = self.data
        advantage = torch.zeros(self.num_envs, device=last_value.device)
        for t in reversed(range(self.steps)):
            next_value = last_value if t == self.steps - 1 else d["value"][t + 1]
            not_done = 1.0 - d["done"][t]
            delta = d["reward"][t] + gamma * next_value * not_done - d["value"][t]
            advantage = delta + gamma * lam * not_done * advantage
            d["returns"][t] = advantage + d["value"][t]
        adv = d["returns"] - d["value"]
        d["advantages"] = (adv - adv.mean()) / (adv.std() + 1e-8)

    def minibatches(self, count: int, generator: torch.Generator) -> list[dict[str, torch.Tensor]]:
        """`count` random disjoint minibatches over all T·N samples."""
        total = self.steps * self.num_envs
        order = torch.randperm(total, generator=generator).to(next(iter(self.data.values())).device)
        flat = {name: v.reshape(total, *v.shape[2:]) for name, v in self.data.items()}
        size = total // count
        return [{n: v[order[i * size : (i + 1) * size]] for n, v in flat.items()} for i in range(count)]
