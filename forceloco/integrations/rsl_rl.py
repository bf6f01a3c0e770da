"""forceloco's Go1 env as an rsl-rl-lib 5.x `VecEnv`, so DR and Oracle train under
rsl-rl-lib's `OnPolicyRunner` (`pip install rsl-rl-lib==5.5.1`).

Observation groups of the TensorDict: ``policy`` (N, 45) noisy o_t, ``critic`` (N, 51) the
privileged s_t, ``oracle`` (N, 51) [o_t; v_t; ξ_t] with the true velocity and force (the
Oracle's actor input), ``history`` (N, 450). `train_cfg(variant)` maps them to the actor and
critic. Ours is not offered: its estimator shares the encoder between PPO and c·L_adapt
(§III-D), which rsl-rl-lib's PPO, with its fixed loss, cannot add (docs/design.md, PPO).
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict

from forceloco.env.core import Go1Env
from forceloco.errors import UsageError
from forceloco.robot import go1

try:  # rsl-rl-lib's base class where it is installed; the interface is the same without it
    from rsl_rl.env import VecEnv
except ImportError:  # pragma: no cover - exercised only without rsl-rl-lib
    VecEnv = object  # type: ignore[assignment,misc]

#: actor inputs per variant that rsl-rl-lib can train
ACTOR_GROUPS = {"dr": ["policy"], "oracle": ["oracle"]}


class RslRlEnv(VecEnv):
    """A Go1Env behind rsl-rl-lib's VecEnv interface (CPU tensors sharing the env's arrays)."""

    def __init__(self, env: Go1Env, device: str = "cpu"):
        self.env = env
        self.num_envs = env.num_envs
        self.num_actions = go1.NUM_JOINTS
        self.max_episode_length = env.max_steps
        self.device = device
        self.cfg = {"env": "forceloco Go1Env", "num_envs": env.num_envs, "episode_s": env.cfg.episode_s}
        self._obs = env.reset() if env._obs is None else env.observation

    @property
    def episode_length_buf(self) -> torch.Tensor:
        """Steps into each env's episode (a view of the env's own counter)."""
        return torch.from_numpy(self.env.state.episode_step)

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:  # the runner randomizes it at start
        self.env.state.episode_step[:] = value.cpu().numpy()

    def _tensordict(self, obs: dict[str, np.ndarray]) -> TensorDict:
        oracle = np.concatenate([obs["policy"], obs["targets"]], axis=1)
        groups = {
            "policy": obs["policy"],
            "critic": obs["critic"],
            "oracle": oracle,
            "history": obs["history"],
        }
        return TensorDict(
            {k: torch.from_numpy(np.ascontiguousarray(v)).to(self.device) for k, v in groups.items()},
            batch_size=[self.num_envs],
            device=self.device,
        )

    def get_observations(self) -> TensorDict:
        return self._tensordict(self._obs)

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        self._obs, reward, done, info = self.env.step(actions.detach().cpu().numpy().astype(np.float64))
        episode = info["episode"]
        log = {
            f"Episode_Reward/{name}": torch.tensor(float(np.mean(v)) if len(v) else 0.0)
            for name, v in episode["sums"].items()
        }
        extras = {"time_outs": torch.from_numpy(info["time_outs"]).to(self.device), "log": log}
        to = self.device
        return (
            self._tensordict(self._obs),
            torch.from_numpy(reward).to(to),
            torch.from_numpy(done).to(to),
            extras,
        )


def train_cfg(variant: str = "dr", iterations_between_saves: int = 50) -> dict:
    """An rsl-rl-lib 5.x train config with forceloco's networks and the paper's PPO settings."""
    if variant not in ACTOR_GROUPS:
        raise UsageError(
            f"rsl-rl-lib can train {', '.join(ACTOR_GROUPS)}, not {variant!r}: Ours (and IA) need "
            "forceloco's own PPO, whose loss adds the encoder's auxiliary loss"
        )
    mlp = {
        "class_name": "MLPModel",
        "hidden_dims": [512, 256, 128],
        "activation": "elu",
        "obs_normalization": True,
    }
    return {
        "num_steps_per_env": 24,
        "save_interval": iterations_between_saves,
        "obs_groups": {"actor": ACTOR_GROUPS[variant], "critic": ["critic"]},
        "actor": {**mlp, "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0}},
        "critic": dict(mlp),
        "algorithm": {
            "class_name": "PPO",
            "num_learning_epochs": 5,
            "num_mini_batches": 4,
            "clip_param": 0.2,
            "gamma": 0.99,
            "lam": 0.95,
            "value_loss_coef": 1.0,
            "entropy_coef": 0.01,
            "learning_rate": 1e-3,
            "max_grad_norm": 1.0,
            "schedule": "adaptive",
            "desired_kl": 0.01,
        },
    }
