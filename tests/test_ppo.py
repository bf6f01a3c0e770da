"""PPO pieces against hand-computed values, and rollout/update consistency."""

import math

import numpy as np
import pytest
import torch

from forceloco.algo import ppo
from forceloco.algo.storage import RolloutStorage
from forceloco.nets.actor_critic import ActorCritic

CFG = ppo.PPOConfig()


def test_adaptive_kl_schedule():
    assert ppo.adapt_learning_rate(1e-3, 0.03, CFG) == pytest.approx(1e-3 / 1.5)
    assert ppo.adapt_learning_rate(1e-3, 0.004, CFG) == pytest.approx(1.5e-3)
    assert ppo.adapt_learning_rate(1e-3, 0.01, CFG) == 1e-3
    assert ppo.adapt_learning_rate(1e-3, 0.0, CFG) == 1e-3  # KL 0: no change (rsl_rl)
    assert ppo.adapt_learning_rate(1.2e-5, 1.0, CFG) == 1e-5
    assert ppo.adapt_learning_rate(9e-3, 1e-4, CFG) == 1e-2


@pytest.mark.parametrize("native", [False, True])
def test_bf16_autocast_only_where_the_device_does_bf16_natively(monkeypatch, native):
    """An AVX2-only CPU emulates bf16 matrix products (23–33× slower): there bf16=True runs fp32."""
    monkeypatch.setattr(ppo, "native_bf16", lambda device="cpu": native)
    layer, x = torch.nn.Linear(4, 3), torch.randn(2, 4)
    with torch.no_grad(), ppo.precision(True):
        y = layer(x)
    assert y.dtype == (torch.bfloat16 if native else torch.float32)
    with torch.no_grad(), ppo.precision(False):
        assert layer(x).dtype == torch.float32


def test_every_gpu_counts_as_native_bf16():
    assert ppo.native_bf16("cuda")


def test_gaussian_kl_hand_computed():
    mu_old, mu_new = torch.zeros(1, 2), torch.tensor([[1.0, 0.0]])
    s_old, s_new = torch.ones(2), torch.tensor([1.0, 2.0])
    # dim 0: (1 + 1)/2 − 0.5 = 0.5; dim 1: ln 2 + 1/8 − 0.5
    expected = 0.5 + math.log(2) + 0.125 - 0.5
    assert float(ppo.gaussian_kl(mu_old, s_old, mu_new, s_new)) == pytest.approx(expected)


def test_clipped_surrogate_hand_computed():
    old = torch.zeros(3)
    new = torch.log(torch.tensor([1.5, 0.5, 1.1]))
    adv = torch.tensor([1.0, 1.0, -2.0])
    # max(−A·r, −A·clip(r)): 1: max(−1.5, −1.2) = −1.2; 2: max(−0.5, −0.8) = −0.5; 3: max(2.2, 2.2)
    expected = (-1.2 - 0.5 + 2.2) / 3
    assert float(ppo.surrogate_loss(new, old, adv, 0.2)) == pytest.approx(expected)


def test_clipped_value_loss_hand_computed():
    value, old, returns = torch.tensor([1.0, 0.0]), torch.tensor([0.5, 0.0]), torch.tensor([2.0, 0.1])
    # 1: clipped 0.7 → max(1, 1.69) = 1.69; 2: max(0.01, 0.01)
    assert float(ppo.clipped_value_loss(value, old, returns, 0.2)) == pytest.approx((1.69 + 0.01) / 2)


def test_gae_hand_computed():
    s = RolloutStorage(steps=3, num_envs=1, store_history=False)
    rewards, values, dones = [1.0, 0.0, 2.0], [0.5, 0.2, 0.1], [0.0, 1.0, 0.0]
    for r, v, d in zip(rewards, values, dones, strict=True):
        s.add(reward=torch.tensor([r]), value=torch.tensor([v]), done=torch.tensor([d]))
    g, lam, last = 0.9, 0.8, torch.tensor([1.0])
    s.compute_returns(last, g, lam)
    d2 = 2.0 + g * 1.0 - 0.1
    d1 = 0.0 - 0.2  # done: no bootstrap from step 2
    d0 = 1.0 + g * 0.2 - 0.5
    a = np.array([d0 + g * lam * d1, d1, d2])
    np.testing.assert_allclose(s.data["returns"][:, 0], a + np.array(values), rtol=1e-6)
    np.testing.assert_allclose(s.data["advantages"][:, 0], (a - a.mean()) / a.std(ddof=1), rtol=1e-5)


@pytest.mark.parametrize("bf16", [False, True])
@pytest.mark.parametrize("variant", ["ours", "dr", "ia", "oracle"])
def test_update_starts_where_the_rollout_was(variant, bf16):
    """Before any optimizer step the update's log-probs equal the rollout's: KL 0, ratio 1."""
    torch.manual_seed(0)
    policy = ActorCritic(variant)
    raw = {
        "policy": torch.randn(64, 45),
        "history": torch.randn(64, 450),
        "critic": torch.randn(64, 51),
        "targets": torch.randn(64, 6),
    }
    policy.update_normalizers(raw)
    x = policy.normalize(raw)
    with torch.no_grad(), ppo.precision(bf16):
        out = policy.act(x)
        mean, _ = policy.actor_mean(x)
    dist = policy.distribution(mean.float())
    log_prob = dist.log_prob(out["actions"]).sum(-1)
    assert torch.allclose(log_prob, out["log_prob"], atol=1e-5)
    with torch.no_grad():
        assert float(ppo.gaussian_kl(out["mean"], policy.std, mean.float(), policy.std)) < 1e-9


def test_ppo_loss_reaches_the_estimator():
    """The PPO loss back-propagates through all 16 encoder outputs (no detach)."""
    torch.manual_seed(0)
    policy = ActorCritic("ours")
    x = {"policy": torch.randn(8, 45), "history": torch.randn(8, 450)}
    mean, context = policy.actor_mean(x)
    mean.sum().backward()
    grad = policy.context.estimator[0].weight.grad
    assert grad is not None and grad.abs().sum() > 0
    assert context.shape == (8, 16)


def test_parameter_groups_context_scaled_and_critic_fixed():
    from forceloco.algo.config import PPOConfig
    from forceloco.algo.ppo import PPO
    from forceloco.nets.actor_critic import ActorCritic

    policy = ActorCritic("ours")
    ppo = PPO(policy, PPOConfig(learning_rate=4e-4, context_lr_scale=0.1, critic_lr=1e-3))
    lrs = {}
    for group in ppo.optimizer.param_groups:
        ids = {id(p) for p in group["params"]}
        name = (
            "critic"
            if ids == {id(p) for p in policy.critic.parameters()}
            else ("context" if ids == {id(p) for p in policy.context.parameters()} else "actor")
        )
        lrs[name] = group["lr"]
    assert lrs == pytest.approx({"actor": 4e-4, "context": 4e-5, "critic": 1e-3})
    ppo.set_learning_rate(1e-5)  # the schedule moves actor and context, not the critic
    assert sorted(g["lr"] for g in ppo.optimizer.param_groups) == pytest.approx([1e-6, 1e-5, 1e-3])
    assert sum(len(g["params"]) for g in ppo.optimizer.param_groups) == len(list(policy.parameters()))


def _filled_storage(policy: ActorCritic, steps: int = 2, envs: int = 32) -> RolloutStorage:
    storage = RolloutStorage(steps, envs, store_history=policy.context.uses_history)
    for _ in range(steps):
        raw = {
            "policy": torch.randn(envs, 45),
            "history": torch.randn(envs, 450),
            "critic": torch.randn(envs, 51),
            "targets": torch.randn(envs, 6),
        }
        policy.update_normalizers(raw)
        x = policy.normalize(raw)
        with torch.no_grad(), ppo.precision(CFG.bf16):
            out = policy.act(x)
        storage.add_step(x, raw, out, torch.randn(envs), torch.zeros(envs))
    storage.compute_returns(torch.zeros(envs), 0.99, 0.95)
    return storage


def test_actor_schedule_kl_ignores_context_steps():
    """schedule_kl "actor": a change of the context encoder alone moves the policy's KL but not
    the schedule's; a change of the actor moves both."""
    torch.manual_seed(0)
    policy = ActorCritic("ours")
    storage = _filled_storage(policy)
    learner = ppo.PPO(policy, ppo.PPOConfig(schedule_kl="actor"))
    learner._store_rollout_context(storage)
    batch = storage.minibatches(1, torch.Generator().manual_seed(0))[0]

    @torch.no_grad()
    def kls() -> tuple[float, float]:
        with ppo.precision(CFG.bf16):
            mean, _ = policy.actor_mean(batch)
        mean, std = mean.float(), policy.std
        full = float(ppo.gaussian_kl(batch["mean"], std, mean, std))
        actor = float(ppo.gaussian_kl(batch["mean"], std, learner._schedule_mean(batch, mean), std))
        return full, actor

    assert kls() == pytest.approx((0.0, 0.0), abs=1e-6)
    with torch.no_grad():
        last = policy.context.estimator[-1].weight
        last.add_(torch.randn_like(last))
    full, actor = kls()
    assert full > 1e-3 and actor == pytest.approx(0.0, abs=1e-6)
    with torch.no_grad():
        last = policy.actor[-1].weight
        last.add_(torch.randn_like(last))
    assert kls()[1] > 1e-3


@pytest.mark.parametrize("variant", ["ours", "dr", "ia", "oracle"])
def test_update_with_the_actor_schedule_kl(variant):
    torch.manual_seed(0)
    policy = ActorCritic(variant)
    learner, storage = ppo.PPO(policy, ppo.PPOConfig(schedule_kl="actor")), _filled_storage(policy)
    for _ in range(2):  # the second iteration's storage still holds the first one's context
        out = learner.update(storage)
        assert np.isfinite(list(out.values())).all() and out["kl"] > 0.0
