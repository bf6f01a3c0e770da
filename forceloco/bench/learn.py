"""One PPO update (5 epochs × 4 minibatches) of the Ours networks on a fixed random batch:
forceloco's update (fp32 and bf16 autocast) vs rsl-rl-lib 5.5.1's `PPO.update`, one process.

rsl-rl-lib is installed only for this benchmark (`pip install rsl-rl-lib==5.5.1`). Its actor is
given the very same modules (estimator → actor composite on [o_t; h_t]) and critic, with the
same initial weights; it cannot add the estimation loss, so forceloco's update does strictly
more work (L_adapt and its backward).

Beside the times it counts the update's arithmetic (torch's FlopCounterMode: the matrix
products of every forward and backward) and measures the machine's rate on one matrix product
of the update's widest layer shape, so the update's speed reads as a share of what this CPU's
matrix units deliver, and `update_floor_s` is the least time any update of these networks and
PPO settings can take here.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import time
from pathlib import Path

import torch
from torch import nn
from torch.utils.flop_counter import FlopCounterMode

from forceloco.algo.ppo import PPO, PPOConfig, precision
from forceloco.algo.storage import RolloutStorage
from forceloco.bench.common import peak_rss_mib, report
from forceloco.env import layout
from forceloco.nets.actor_critic import ActorCritic
from forceloco.train.config import preset_config

RSL_RL_VERSION = "5.5.1"


def random_rollout(num_envs: int, steps: int, seed: int = 0) -> list[dict[str, torch.Tensor]]:
    """Raw observations, rewards and dones for `steps` steps (fixed by `seed`)."""
    g = torch.Generator().manual_seed(seed)
    return [
        {
            "policy": torch.randn(num_envs, layout.POLICY.size, generator=g),
            "history": torch.randn(num_envs, layout.HISTORY_SIZE, generator=g),
            "critic": torch.randn(num_envs, layout.CRITIC.size, generator=g),
            "targets": torch.randn(num_envs, layout.TARGETS.size, generator=g) * 10,
            "reward": torch.rand(num_envs, generator=g) * 0.05,
            "done": (torch.rand(num_envs, generator=g) < 0.01).float(),
        }
        for _ in range(steps)
    ]


def fill_ours(policy: ActorCritic, rollout, bf16: bool) -> RolloutStorage:
    n = rollout[0]["policy"].shape[0]
    storage = RolloutStorage(len(rollout), n, store_history=True)
    for raw in rollout:
        policy.update_normalizers(raw)
        x = policy.normalize(raw)
        with precision(bf16):
            out = policy.act(x)
        storage.add_step(x, raw, out, raw["reward"], raw["done"])
    with torch.no_grad(), precision(bf16):
        last = policy.value(policy.normalize(rollout[-1])).float()
    storage.compute_returns(last, 0.99, 0.95)
    return storage


def prepared_update(policy: ActorCritic, rollout, cfg: PPOConfig) -> tuple[PPO, RolloutStorage]:
    """A copy of `policy` with its PPO (`cfg`) and the storage filled from `rollout`, ready
    for one update."""
    policy = copy.deepcopy(policy)
    return PPO(policy, cfg), fill_ours(policy, rollout, cfg.bf16)


def time_ours(policy: ActorCritic, rollout, bf16: bool) -> tuple[float, dict]:
    algo, storage = prepared_update(policy, rollout, PPOConfig(bf16=bf16))
    start = time.perf_counter()
    losses = algo.update(storage)
    return time.perf_counter() - start, losses


def update_flop(policy: ActorCritic, rollout, cfg: PPOConfig | None = None) -> int:
    """Floating-point operations of one forceloco update on `rollout` with `cfg` (default
    PPOConfig()): the matrix products of the forwards and backwards, 2·m·n·k each; untimed,
    on a copy."""
    algo, storage = prepared_update(policy, rollout, dataclasses.replace(cfg or PPOConfig(), bf16=False))
    with FlopCounterMode(display=False) as counter:
        algo.update(storage)
    return counter.get_total_flops()


def matmul_rate(
    rows: int, inner: int, outer: int, bf16: bool, windows: int = 5, seconds: float = 0.2
) -> float:
    """FLOP/s of (rows × inner) @ (inner × outer) on this machine, fp32 or under the update's
    bf16 autocast: the best of `windows` timed windows of at least `seconds` each after a
    warm-up (a shared box's neighbours only ever slow a window down)."""
    g = torch.Generator().manual_seed(0)
    a, b = torch.randn(rows, inner, generator=g), torch.randn(inner, outer, generator=g)
    best = 0.0
    with precision(bf16):
        a @ b
        for _ in range(windows):
            reps, start = 0, time.perf_counter()
            while (elapsed := time.perf_counter() - start) < seconds or reps < 3:
                a @ b
                reps += 1
            best = max(best, 2 * rows * inner * outer * reps / elapsed)
    return best


class _ComposedActor(nn.Module):
    """forceloco's estimator → actor, as one module on [o_t; h_t] for rsl-rl-lib's MLPModel."""

    def __init__(self, policy: ActorCritic):
        super().__init__()
        self.estimator = policy.context.estimator
        self.actor = policy.actor

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        obs, history = x[:, : layout.POLICY.size], x[:, layout.POLICY.size :]
        return self.actor(torch.cat([obs, self.estimator(history)], dim=-1))


def time_rsl_rl(policy: ActorCritic, rollout) -> tuple[float, dict]:
    os.environ.setdefault("GIT_PYTHON_REFRESH", "quiet")
    try:
        from rsl_rl.algorithms import PPO as RslPPO
        from rsl_rl.models import MLPModel
        from rsl_rl.storage import RolloutStorage as RslStorage
        from tensordict import TensorDict
    except ImportError as err:
        raise ImportError(
            f"the learner benchmark compares against rsl-rl-lib; install it: "
            f"pip install rsl-rl-lib=={RSL_RL_VERSION} ({err})"
        ) from err
    policy = copy.deepcopy(policy)
    n = rollout[0]["policy"].shape[0]

    def obs(raw):
        return TensorDict({k: raw[k] for k in ("policy", "history", "critic")}, batch_size=[n])

    groups = {"actor": ["policy", "history"], "critic": ["critic"]}
    gaussian = {"class_name": "rsl_rl.modules.distribution:GaussianDistribution", "init_std": 1.0}
    hidden = [512, 256, 128]
    first = obs(rollout[0])
    actor = MLPModel(first, groups, "actor", 12, hidden, "elu", True, gaussian)
    critic = MLPModel(first, groups, "critic", 1, hidden, "elu", True)
    actor.mlp = _ComposedActor(policy)
    critic.mlp = policy.critic
    storage = RslStorage("rl", n, len(rollout), first, (12,))
    algo = RslPPO(actor, critic, storage)
    for raw in rollout:
        o = obs(raw)
        actor.update_normalization(o)
        critic.update_normalization(o)
        with torch.no_grad():
            algo.act(o)
        algo.process_env_step(o, raw["reward"], raw["done"], {})
    with torch.no_grad():
        algo.compute_returns(obs(rollout[-1]))
    start = time.perf_counter()
    losses = algo.update()
    return time.perf_counter() - start, losses


def run(num_envs: int = 4096, steps: int = 24, json_path: Path | None = None) -> dict:
    """Time the three updates on the same batch and initial weights; print and save."""
    torch.manual_seed(0)
    policy = ActorCritic("ours")
    rollout = random_rollout(num_envs, steps)
    rsl, rsl_losses = time_rsl_rl(policy, rollout)
    fp32, fp32_losses = time_ours(policy, rollout, bf16=False)
    bf16, bf16_losses = time_ours(policy, rollout, bf16=True)
    flop = update_flop(policy, rollout)
    # the cpu recipe schedules on the actor's KL: one estimator pass over the rollout and one
    # more actor forward per minibatch
    recipe_flop = update_flop(policy, rollout, preset_config("cpu").ppo)
    widest = max((m for m in policy.modules() if isinstance(m, nn.Linear)), key=lambda m: m.weight.numel())
    shape = (num_envs * steps // PPOConfig().minibatches, widest.in_features, widest.out_features)
    rate = {name: matmul_rate(*shape, bf16=name == "bf16") for name in ("fp32", "bf16")}
    gflops = {"fp32": flop / fp32 / 1e9, "bf16": flop / bf16 / 1e9}
    result = {
        "benchmark": "ppo_update",
        "samples": num_envs * steps,
        "epochs_x_minibatches": "5 x 4",
        "torch_threads": torch.get_num_threads(),
        "rsl_rl_lib_s": rsl,
        "forceloco_fp32_s": fp32,
        "forceloco_bf16_s": bf16,
        "speedup_fp32_vs_rsl_rl": rsl / fp32,
        "speedup_bf16_vs_rsl_rl": rsl / bf16,
        "update_gflop": flop / 1e9,
        "update_gflop_cpu_preset": recipe_flop / 1e9,
        "update_gflop_per_s": gflops,
        "matmul_gflop_per_s": {name: r / 1e9 for name, r in rate.items()},
        "update_share_of_matmul_rate": {name: gflops[name] * 1e9 / rate[name] for name in rate},
        "update_floor_s": {name: flop / r for name, r in rate.items()},
        "losses": {"rsl_rl": rsl_losses, "forceloco_fp32": fp32_losses, "forceloco_bf16": bf16_losses},
        "peak_rss_mib": peak_rss_mib(),
    }
    rows = [
        (
            "batch",
            f"{num_envs} envs × {steps} steps = {num_envs * steps:,} samples, 5 epochs × 4 minibatches",
        ),
        (f"rsl-rl-lib {RSL_RL_VERSION} PPO.update (fp32)", f"{rsl:.2f} s"),
        ("forceloco PPO.update fp32 (+ L_adapt)", f"{fp32:.2f} s  ({rsl / fp32:.2f}× rsl-rl-lib)"),
        ("forceloco PPO.update bf16 (+ L_adapt)", f"{bf16:.2f} s  ({rsl / bf16:.2f}× rsl-rl-lib)"),
        (
            "forceloco update arithmetic",
            f"{flop / 1e9:,.0f} GFLOP (FlopCounterMode); with the cpu preset's PPO {recipe_flop / 1e9:,.0f}",
        ),
        *(
            (
                f"  {name}: update / one {shape[0]}×{shape[1]} @ {shape[1]}×{shape[2]} matmul",
                f"{gflops[name]:.0f} / {rate[name] / 1e9:.0f} GFLOP/s = "
                f"{result['update_share_of_matmul_rate'][name]:.0%}; floor {flop / rate[name]:.2f} s",
            )
            for name in ("fp32", "bf16")
        ),
        ("peak RSS", f"{result['peak_rss_mib']:.0f} MiB"),
    ]
    report("PPO update benchmark", rows, result, json_path)
    return result
