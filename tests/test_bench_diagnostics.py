"""The training diagnostics: time to walk (train for wall minutes, check along the way), the
KL attribution of one PPO update, the update's arithmetic count, and the soak benchmarks
(shortened)."""

import csv
import json
from pathlib import Path

import pytest
from torch import nn

from forceloco.algo.ppo import PPOConfig
from forceloco.bench import kl, learn, time_to_walk
from forceloco.errors import UsageError
from forceloco.nets.actor_critic import ActorCritic
from forceloco.train import checkpoint
from forceloco.train.config import preset_config

CHECKPOINT = Path(__file__).resolve().parents[1] / "checkpoints" / "ours"


def test_time_to_walk_trains_for_its_minutes_and_checks_each_saved_checkpoint(tmp_path):
    out = tmp_path / "ttw.json"
    small = {"every": 0.05, "preset": "smoke", "robots": 2, "seconds": 1.0, "force_robots": 1}

    def measure(minutes: float) -> dict:
        return time_to_walk.run(minutes=minutes, out=tmp_path / "run", json_path=out, label="t", **small)

    def expected(minutes: float) -> list[int]:
        """From the run's log: the first iteration past each 0.05-minute mark, each once."""
        with (tmp_path / "run" / "metrics.csv").open() as f:
            walls = [(int(r["iteration"]), float(r["perf/wall_min"])) for r in csv.DictReader(f)]
        marks = [0.05 * k for k in range(1, round(minutes / 0.05) + 1)]
        return list(dict.fromkeys(next(i for i, w in walls if w >= m - 1e-9) for m in marks))

    # the rows follow the log, however long an iteration took: on a loaded box one smoke
    # iteration can pass several marks (then one row stands for them), idle it takes ≈ 1 s
    result = measure(0.15)
    rows = json.loads(out.read_text())["rows"]
    assert rows == result["rows"] and rows
    assert [r["iteration"] for r in rows] == expected(0.15)
    assert rows[-1]["minutes"] >= 0.15 - 0.005  # training time, env construction excluded
    assert set(rows[0]) == {"minutes", "iteration", "samples", "E_vel", "falls", "force_rmse_worst"}
    assert out.with_suffix(".png").stat().st_size > 5_000
    # the saved checkpoints carry their training wall time: an existing run can be scored again,
    # by the first checkpoint past each mark; a mark it had not reached yet gets no row
    picked = time_to_walk.from_run(tmp_path / "run", minutes=0.25, every=0.05)
    assert [p["iteration"] for p in picked] == [r["iteration"] for r in rows]
    with pytest.raises(UsageError, match="no checkpoint with 1 minutes of training"):
        time_to_walk.from_run(tmp_path / "run", minutes=2.0, every=1.0)
    # a second call continues the same run (bit for bit) and keeps the rows already checked
    longer = measure(0.25)
    assert longer["rows"][: len(rows)] == rows and longer["rows"][-1]["minutes"] >= 0.25 - 0.005
    assert [r["iteration"] for r in longer["rows"]] == expected(0.25)


def test_kl_attribution_steps_one_group_at_a_time(tmp_path):
    from forceloco.train.config import preset_config
    from forceloco.train.runner import train

    ckpt = train(preset_config("smoke", iterations=2), tmp_path / "r", progress=False)
    result = kl.run(ckpt, lrs=(1e-3,), json_path=tmp_path / "kl.json")
    rows = {r["group"]: r for r in result["rows"]}
    assert set(rows) == {"context", "actor", "log_std", "critic", "all", "trained"}
    assert rows["critic"]["kl_after"] == pytest.approx(0.0, abs=1e-9)  # the critic moves no action
    assert rows["all"]["kl_after"] > 0.0 and rows["actor"]["kl_after"] > 0.0
    before = checkpoint.load(ckpt)
    assert before["iteration"] == 2  # the measured runner is a copy: the run is unchanged


def test_soak_benchmarks_count_slow_ticks_nan_leaks_and_divergences(tmp_path):
    from forceloco.bench import soak
    from forceloco.deploy.export import runtime_for

    loop = soak.closed_loop(runtime_for(checkpoint.resolve(CHECKPOINT)), minutes=0.02)  # 60 ticks
    assert loop["ticks"] == 60 and 0 < loop["tick_ms_p50"] <= loop["tick_ms_p99"] <= loop["tick_ms_max"]
    env = soak.env_soak(env_steps=2_000, num_envs=16)
    assert env["env_steps"] == 2_000 - 2_000 % 16 and env["non_finite_observation_values"] == 0
    assert env["diverged_resets"] >= 0 and env["force_max_n"] == 140.0


def test_update_flop_counts_every_matrix_product_of_the_update():
    """A known network shape in, its FLOP count out: per sample and epoch the update runs the
    estimator, actor and critic forward (F multiply-adds), the weight gradients (F) and the
    input gradients of every layer but the two whose inputs are data (the estimator's and the
    critic's first), each multiply-add 2 FLOP."""
    policy = ActorCritic("ours")
    num_envs, steps = 32, 3
    cfg = PPOConfig()
    assert cfg.schedule_kl == "policy"  # no extra actor forward for the schedule's KL

    def linears(module):
        return [m for m in module.modules() if isinstance(m, nn.Linear)]

    def macs(layers):
        return sum(m.in_features * m.out_features for m in layers)

    nets = [policy.context.estimator, policy.actor, policy.critic]
    forward = sum(macs(linears(net)) for net in nets)
    data_fed = macs([linears(policy.context.estimator)[0], linears(policy.critic)[0]])
    per_sample = forward + forward + (forward - data_fed)
    expected = 2 * cfg.epochs * num_envs * steps * per_sample
    rollout = learn.random_rollout(num_envs, steps)
    assert learn.update_flop(policy, rollout) == expected
    # the cpu preset schedules on the actor's KL: the rollout's context once (one estimator
    # forward per sample) and the actor's mean on it in every minibatch (one actor forward)
    recipe = preset_config("cpu").ppo
    assert recipe.schedule_kl == "actor"
    extra = (
        num_envs
        * steps
        * (macs(linears(policy.context.estimator)) + cfg.epochs * macs(linears(policy.actor)))
    )
    assert learn.update_flop(policy, rollout, recipe) == expected + 2 * extra
