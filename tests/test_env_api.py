"""The env's programmatic API: observations, history, schedules, pins, errors, seeding."""

import numpy as np
import pytest

import forceloco
from forceloco.config import ConfigError
from forceloco.env import layout
from forceloco.robot import go1


def test_observation_layout_sizes(eval_env_factory):
    obs = eval_env_factory(2).reset()
    assert obs["policy"].shape == (2, 45) and obs["policy"].dtype == np.float32
    assert obs["history"].shape == (2, 450)
    assert obs["critic"].shape == (2, 51)
    assert obs["targets"].shape == (2, 6)
    assert layout.POLICY.size == 45 and layout.CRITIC.size == 51 and layout.HISTORY_SIZE == 450


def test_observation_matches_state(eval_env_factory):
    env = eval_env_factory(2)
    env.reset()
    env.set_command(np.array([0.5, -0.2, 0.3]))
    actions = np.full((2, 12), 0.25)
    obs, *_ = env.step(actions)
    o = obs["policy"]
    b = env.backend
    np.testing.assert_allclose(o[:, layout.POLICY.slice("ang_vel")], b.qvel[:, 3:6], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(
        o[:, layout.POLICY.slice("joint_pos")], b.joint_pos() - go1.Q_NOMINAL, rtol=1e-5, atol=1e-5
    )
    np.testing.assert_allclose(o[:, layout.POLICY.slice("last_action")], actions)
    np.testing.assert_allclose(o[:, layout.POLICY.slice("command")], [[0.5, -0.2, 0.3]] * 2, rtol=1e-6)
    g = o[:, layout.POLICY.slice("gravity")]
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 1.0, rtol=1e-5)
    # eval: no noise, and the critic's o_t equals the policy's
    np.testing.assert_array_equal(obs["critic"][:, :45], o)
    np.testing.assert_array_equal(obs["critic"][:, 45:], obs["targets"])


def test_training_noise_has_configured_half_widths():
    env = forceloco.make_env(64, seed=1, mode="train", nthread=1)
    obs = env.reset()
    diff = obs["policy"] - obs["critic"][:, :45]
    s = layout.POLICY
    for name, width in (("ang_vel", 0.2), ("gravity", 0.05), ("joint_pos", 0.01), ("joint_vel", 1.5)):
        d = np.abs(diff[:, s.slice(name)])
        assert d.max() <= width + 1e-6 and d.max() > 0.8 * width
    assert np.abs(diff[:, s.slice("command")]).max() == 0.0


def test_history_is_newest_first_and_shifts_by_one(eval_env_factory):
    env = eval_env_factory(2)
    obs = env.reset()
    h = obs["history"].reshape(2, 10, 45)
    for k in range(10):  # reset fills every slot with the first observation
        np.testing.assert_array_equal(h[:, k], obs["policy"])
    previous = obs["history"]
    for _ in range(3):
        obs, *_ = env.step(np.random.default_rng(0).uniform(-1, 1, (2, 12)))
        np.testing.assert_array_equal(obs["history"][:, :45], obs["policy"])
        np.testing.assert_array_equal(obs["history"][:, 45:], previous[:, :-45])
        previous = obs["history"]


def test_history_refilled_for_reset_envs_only(eval_env_factory):
    env = eval_env_factory(2, episode_s=0.1)  # 5-step episodes
    env.reset()
    zero = np.zeros((2, 12))
    for _ in range(4):
        env.step(zero)
    env.state.episode_step[1] = 0  # env 1 runs one step behind
    obs, _, done, info = env.step(zero)
    assert done.tolist() == [True, False]
    assert info["time_outs"].tolist() == [True, False] and not info["terminated"].any()
    h = obs["history"].reshape(2, 10, 45)
    assert all(np.array_equal(h[0, k], obs["policy"][0]) for k in range(10))
    assert not np.array_equal(h[1, 1], obs["policy"][1])


def test_seeded_runs_repeat():
    def run(seed):
        env = forceloco.make_env(4, seed=seed, mode="train", nthread=2)
        obs = env.reset()
        rng = np.random.default_rng(7)
        total = 0.0
        for _ in range(30):
            obs, r, _, _ = env.step(rng.uniform(-1, 1, (4, 12)))
            total += float(r.sum())
        return obs["history"], total

    h1, r1 = run(3)
    h2, r2 = run(3)
    h3, _ = run(4)
    np.testing.assert_array_equal(h1, h2)
    assert r1 == r2
    assert not np.array_equal(h1, h3)


@pytest.mark.parametrize("old_format", [False, True])
def test_a_loaded_state_continues_the_saved_env_bit_for_bit(old_format):
    def make():
        return forceloco.make_env(4, seed=5, mode="train", nthread=1)

    rng = np.random.default_rng(2)
    actions = rng.uniform(-1, 1, (12, 4, 12))
    env = make()
    env.reset()
    for a in actions[:6]:
        env.step(a)
    state = env.state_dict()
    assert "history" not in state["observation"]  # it is the history buffer, stored once
    if old_format:  # states written before held an equal copy there
        state["observation"]["history"] = state["history"].copy()
    resumed = make()
    obs = resumed.load_state_dict(state)
    np.testing.assert_array_equal(obs["history"], env.history.buffer)
    for a in actions[6:]:
        want, reward, done, _ = env.step(a)
        got, reward_got, done_got, _ = resumed.step(a)
        for name in want:
            np.testing.assert_array_equal(got[name], want[name], err_msg=name)
        np.testing.assert_array_equal(reward_got, reward)
        np.testing.assert_array_equal(done_got, done)


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        (np.zeros((3, 12)), "shape"),
        (np.zeros((2, 11)), "shape"),
        (np.zeros((2, 12), dtype=np.int64), "float"),
        (np.full((2, 12), np.nan), "NaN"),
    ],
)
def test_bad_actions_raise_clear_errors(eval_env_factory, actions, message):
    env = eval_env_factory(2)
    env.reset()
    with pytest.raises(ValueError, match=message):
        env.step(actions)


def test_step_before_reset_and_bad_ids(eval_env_factory):
    env = eval_env_factory(2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 12)))
    with pytest.raises(ValueError, match="ids"):
        env.set_force(np.zeros(3), ids=np.array([5]))


def test_unknown_config_key_suggests_the_right_one():
    with pytest.raises(ConfigError, match="did you mean 'episode_s'"):
        forceloco.make_env(1, episode_sec=5)
    with pytest.raises(ConfigError, match=r"disturbances\.force_mx"):
        forceloco.make_env(1, disturbances={"force_mx": 5})
    with pytest.raises(ValueError, match="mode"):
        forceloco.make_env(1, mode="test")


def test_nested_override_applies():
    env = forceloco.make_env(1, disturbances={"force_max": 5.0}, nthread=1)
    assert env.cfg.disturbances.force_max == 5.0 and env.cfg.disturbances.pushes


def test_forces_resample_every_11_s_and_pins_hold():
    env = forceloco.make_env(8, seed=0, mode="train", nthread=2, stagger_start=False)
    env.reset()
    env.set_force(np.array([1.0, 2.0, 3.0]), ids=np.array([0]))
    first = env.applied_force()
    zero = np.zeros((8, 12))
    changed_at = np.full(8, -1)
    alive = np.ones(8, dtype=bool)
    for k in range(1, 560):
        _, _, done, _ = env.step(zero)
        alive &= ~done
        now = env.applied_force()
        newly = (np.abs(now - first).sum(axis=1) > 0) & (changed_at < 0) & alive
        changed_at[newly] = k
    np.testing.assert_array_equal(env.applied_force()[0], [1.0, 2.0, 3.0])
    assert changed_at[0] == -1
    resampled = changed_at[1:][alive[1:]]
    assert np.all(resampled == 550)  # 11 s at 50 Hz
    assert np.linalg.norm(env.applied_force(), axis=1).max() <= 70.0


def test_pushes_follow_per_env_schedule(eval_env_factory):
    env = eval_env_factory(2, disturbances={"pushes": True, "push_max": 1.0})
    env.reset()
    env.set_push_interval(np.array([0.1, np.inf]))  # env 0 every 5 steps, env 1 never
    pushed = []
    b = env.backend
    original = b.add_base_velocity
    b.add_base_velocity = lambda ids, dv: (pushed.append((ids.tolist(), dv.copy())), original(ids, dv))
    zero = np.zeros((2, 12))
    for _ in range(20):
        env.step(zero)
    assert [ids for ids, _ in pushed] == [[0]] * 4
    for _, dv in pushed:
        assert dv[0, 2] == 0.0 and np.linalg.norm(dv[0]) <= 1.0


def test_episode_info_reports_term_sums(eval_env_factory):
    from forceloco.env.config import RewardWeights

    # only the positive terms, so the clip at zero never bites and the sums must add up
    positive = {k: v for k, v in RewardWeights().__dict__.items() if v > 0 and k != "feet_air_time"}
    weights = {k: (positive.get(k, 0.0)) for k in RewardWeights().__dict__}
    env = eval_env_factory(3, episode_s=0.2, rewards=weights)
    env.reset()
    zero = np.zeros((3, 12))
    total = np.zeros(3)
    for _ in range(9):
        _, r, _, _ = env.step(zero)
        total += r
    _, r, done, info = env.step(zero)
    total += r
    assert done.all() and info["episode"]["length"].tolist() == [10, 10, 10]
    sums = info["episode"]["sums"]
    assert set(sums) == set(env.rewards.weights)
    assert sums["alive"] == pytest.approx(np.full(3, 10 * 0.02 * 0.5))
    # where the clip at 0 never bit, the term sums add up to the summed reward
    np.testing.assert_allclose(sum(sums.values()), total, rtol=1e-4)


def test_commands_standing_share_and_curriculum_ranges():
    from forceloco.env.commands import CommandCurriculum, sample_commands
    from forceloco.env.config import CommandConfig

    cfg = CommandConfig()
    cmd = sample_commands(np.random.default_rng(0), 20000, cfg, scale=0.5)
    assert np.abs(cmd[:, 0]).max() <= 0.75 and np.abs(cmd[:, 1]).max() <= 0.5
    assert np.abs(cmd[:, 2]).max() <= 1.0
    standing = np.all(cmd == 0, axis=1).mean()
    assert 0.13 < standing < 0.17
    planar = np.linalg.norm(cmd[:, :2], axis=1)
    assert np.all((planar == 0) | (planar >= 0.1))

    cur = CommandCurriculum(cfg, episode_steps=10)
    cur.record(np.array([9.0, 9.0]))  # 90 % of the maximum
    for _ in range(10):
        cur.tick()
    assert cur.scale == pytest.approx(0.6)
    cur.record(np.array([5.0]))  # 50 %: no raise
    for _ in range(10):
        cur.tick()
    assert cur.scale == pytest.approx(0.6)


def test_setters_refuse_non_finite_values(eval_env_factory):
    env = eval_env_factory(2)
    env.reset()
    for call, match in (
        (lambda: env.set_force(np.array([np.nan, 0.0, 0.0])), "force_base must be finite"),
        (lambda: env.set_command(np.array([np.inf, 0.0, 0.0])), "command must be finite"),
        (lambda: env.set_push_interval(-1.0), "push interval must be > 0"),
    ):
        with pytest.raises(ValueError, match=match):
            call()
    env.set_push_interval(np.inf)  # inf disables pushes


def test_command_reversals_flip_the_current_command():
    from forceloco.env.commands import reverse_some
    from forceloco.env.config import CommandConfig

    rng = np.random.default_rng(0)
    current = np.array([[1.0, 0.5, -0.8], [0.0, 0.0, 0.0], [0.05, 0.05, 0.3]])
    new = np.full((3, 3), 0.2)
    np.testing.assert_array_equal(reverse_some(rng, current, new, CommandConfig()), new)  # share 0: off
    out = reverse_some(rng, current, new, CommandConfig(reversal_share=1.0))
    scale = -out[0] / current[0]
    assert np.allclose(scale, scale[0]) and 0.5 <= scale[0] <= 1.0
    np.testing.assert_array_equal(out[1], 0.0)  # standing stays standing
    assert not out[2, :2].any() and out[2, 2] < 0  # a planar part below 0.1 m/s becomes zero


def test_model_randomization_draws_gains_contacts_and_menagerie_feet():
    env = forceloco.make_env(
        64,
        seed=3,
        mode="train",
        nthread=1,
        randomization={
            "kp_scale": "0.8,1.2",
            "kd_scale": "0.5,1.5",
            "contact_timeconst": "0.015,0.03",
            "menagerie_share": 0.5,
        },
    )
    env.reset()
    b = env.backend
    kp = b._per_sim["actuator_gainprm"][:, :, 0]
    assert kp.min() >= 0.8 * go1.KP - 1e-9 and kp.max() <= 1.2 * go1.KP + 1e-9 and kp.std() > 0.5
    np.testing.assert_array_equal(b._per_sim["actuator_biasprm"][:, :, 1], -kp)
    timeconst = b._per_sim["geom_solref"][:, b.index.floor_geom, 0]
    assert timeconst.min() >= 0.015 and timeconst.max() <= 0.03
    menagerie = b._per_sim["opt.cone"] == 1  # mjCONE_ELLIPTIC
    assert 10 < menagerie.sum() < 54
    assert (b._per_sim["geom_condim"][menagerie][:, b.index.foot_geoms] == 6).all()
    for _ in range(50):  # it steps without diverging
        _, _, _, info = env.step(np.zeros((64, 12)))
        assert info["diverged"] == 0
    plain = forceloco.make_env(4, seed=3, mode="train", nthread=1)
    assert set(plain.backend._per_sim) == {"geom_friction"}  # off by default: only friction (Table III)


def test_reversals_reach_the_env_schedule():
    env = forceloco.make_env(
        32, seed=2, mode="train", nthread=1, commands={"reversal_share": 1.0, "resample_s": 0.1}
    )
    env.reset()
    before = env.state.command.copy()
    for _ in range(5):  # the 0.1 s period: one resample
        env.step(np.zeros((32, 12)))
    after = env.state.command
    moved = np.any(before != after, axis=1) & np.any(before[:, :2] != 0, axis=1)
    assert moved.any()
    ratio = after[moved, 2] / before[moved, 2]
    assert np.all((ratio <= -0.5) & (ratio >= -1.0))  # every resample reversed the command


def test_absurd_finite_actions_are_clipped_before_they_reach_the_observation(eval_env_factory):
    env = eval_env_factory(2)
    env.reset()
    obs, _, _, _ = env.step(np.full((2, 12), 1e300))
    assert all(np.isfinite(v).all() for v in obs.values())
    assert obs["policy"][:, layout.POLICY.slice("last_action")].max() == 100.0
