"""rsl-rl-lib's OnPolicyRunner trains DR and Oracle on forceloco's env through the VecEnv adapter
(skipped where rsl-rl-lib is not installed)."""

import os

import numpy as np
import pytest

pytest.importorskip("rsl_rl")
os.environ.setdefault("GIT_PYTHON_REFRESH", "quiet")  # rsl_rl.runners imports GitPython

import forceloco
from forceloco.integrations.rsl_rl import RslRlEnv, train_cfg


@pytest.mark.parametrize("variant", ["dr", "oracle"])
def test_on_policy_runner_trains_on_the_adapter(tmp_path, variant):
    from rsl_rl.runners import OnPolicyRunner

    env = RslRlEnv(forceloco.make_env(64, seed=0, mode="train", nthread=1))
    obs = env.get_observations()
    assert (
        obs["policy"].shape == (64, 45)
        and obs["oracle"].shape == (64, 51)
        and obs["critic"].shape == (64, 51)
    )
    runner = OnPolicyRunner(env, train_cfg(variant), log_dir=str(tmp_path), device="cpu")
    runner.learn(3, init_at_random_ep_len=True)
    assert runner.current_learning_iteration == 2
    assert list(tmp_path.glob("model_*.pt"))
    env.episode_length_buf = env.episode_length_buf * 0 + 5  # the runner's setter writes into the env
    assert np.all(env.env.state.episode_step == 5)


def test_ours_is_refused_with_the_reason():
    with pytest.raises(ValueError, match="auxiliary loss"):
        train_cfg("ours")
