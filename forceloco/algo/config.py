"""PPO settings (rsl_rl semantics, §IV-A) as a frozen dataclass; no torch import, so configs
and the CLI load fast."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class PPOConfig:
    learning_rate: float = 1e-3
    desired_kl: float = 0.01
    lr_min: float = 1e-5
    lr_max: float = 1e-2
    clip: float = 0.2
    entropy_coef: float = 0.01
    value_coef: float = 1.0
    aux_coef: float = 3.0  # c in L = L_PPO + c·L_adapt
    gamma: float = 0.99
    lam: float = 0.95
    epochs: int = 5
    minibatches: int = 4
    max_grad_norm: float = 1.0
    #: the context encoder's (estimator's, VAE's) learning rate as a share of the scheduled
    #: one. Its 450-input first layer makes its Adam steps ≈ 10× more KL per unit of lr than
    #: the actor's (measured by `forceloco bench kl`), so with one lr the adaptive-KL schedule
    #: held everything near 1e−5; at 0.1 both make a like share of the KL (docs/design.md, PPO)
    context_lr_scale: float = 0.1
    #: what the adaptive-KL schedule measures: "policy", the KL of the whole policy (rsl_rl),
    #: or "actor", the KL with the context held at its rollout values, so that the context
    #: encoder's supervised steps do not throttle the actor's learning rate (docs/design.md, PPO)
    schedule_kl: Literal["policy", "actor"] = "policy"
    #: the critic's learning rate, held fixed (None: it follows the schedule like the rest).
    #: The critic moves no action, so the KL schedule has nothing to guard in it; tied to the
    #: schedule it learned at ≈ 1e−4 and below (docs/design.md, PPO)
    critic_lr: float | None = 1e-3
    #: autocast rollout and update forwards to bf16 where the device does bf16 natively (a GPU,
    #: a CPU with AMX or AVX512-BF16); elsewhere they run in fp32 (`ppo.native_bf16`)
    bf16: bool = True
