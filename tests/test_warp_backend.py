"""The MuJoCo Warp backend (on Warp's CPU device) against the CPU batch backend: same
trajectories and observations with forces and per-env friction, divergence handling, resets.
Skipped where mujoco-warp is not installed (`pip install 'forceloco[gpu]'`)."""

import numpy as np
import pytest

pytest.importorskip("mujoco_warp")

import forceloco
from forceloco.errors import UsageError

N = 4


def _env(backend: str):
    env = forceloco.make_env(N, seed=3, mode="eval", nthread=1, backend=backend)
    env.reset()
    env.set_force(np.array([[20.0, 0, 0], [0, -30.0, 0], [0, 0, -40.0], [10.0, 10.0, 10.0]]))
    env.set_friction(np.array([0.5, 0.7, 1.0, 1.25]))
    env.set_command(np.array([0.5, 0.0, 0.2]))
    return env


def test_warp_matches_the_batch_backend_over_50_control_steps():
    cpu, warp = _env("mujoco"), _env("warp")
    for k in range(50):
        actions = 0.3 * np.sin(0.2 * k + np.arange(12))[None].repeat(N, 0)
        obs_cpu, reward_cpu, _, _ = cpu.step(actions)
        obs_warp, reward_warp, _, _ = warp.step(actions)
    np.testing.assert_allclose(warp.backend.qpos, cpu.backend.qpos, atol=2e-3)
    for name in ("policy", "critic", "targets"):
        np.testing.assert_allclose(obs_warp[name], obs_cpu[name], atol=5e-2, err_msg=name)
    np.testing.assert_allclose(reward_warp, reward_cpu, atol=1e-3)
    np.testing.assert_allclose(warp.foot_contact_forces(), cpu.foot_contact_forces(), atol=1.0)


def test_a_diverged_world_is_flagged_and_reset_alone():
    env = _env("warp")
    env.backend.qvel[1, :] = 1e6  # blow up world 1
    _, _, done, info = env.step(np.zeros((N, 12)))
    assert info["diverged"] == 1 and done[1] and not done[[0, 2, 3]].any()
    obs, _, _, info = env.step(np.zeros((N, 12)))
    assert info["diverged"] == 0 and np.isfinite(obs["policy"]).all()


def test_menagerie_feet_are_refused_with_the_reason():
    with pytest.raises(UsageError, match="not per-world fields"):
        forceloco.make_env(N, seed=0, mode="train", backend="warp", randomization={"menagerie_share": 1.0})


def test_check_and_the_protocols_run_on_the_warp_backend(tmp_path):
    from forceloco.eval import check, protocols
    from forceloco.eval.controller import Controller
    from forceloco.eval.settings import CheckSettings
    from forceloco.train.config import preset_config
    from forceloco.train.runner import train

    ckpt = train(preset_config("smoke"), tmp_path / "run", progress=False)
    quick = CheckSettings(robots=2, seconds=0.2, force_robots=1, force_seconds=2.1, backend="warp")
    result = check.check(ckpt, quick, progress=False)
    assert result["walking"]["falls"] >= 0
    settings = protocols.Settings(
        survival_robots=1, seconds=0.1, progress=False, backend="warp", friction_cone="pyramidal"
    )
    ctl = Controller.load(ckpt)
    rates = protocols.survival("ours", ctl, settings)["summary"]["ours"]
    assert 0.0 <= rates["mean"] <= 1.0
