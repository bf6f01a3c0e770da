"""Physics checks against known answers: a known force in, that force out of the contact balance."""

import numpy as np
import pytest

from forceloco.env.spatial import quat_to_rotmat, yaw_quat
from tests.conftest import settle

GRAVITY = np.array([0.0, 0.0, -9.81])


def robot_weight(env):
    model = env.backend.model
    return model.body_subtreemass[env.backend.index.base_body] * GRAVITY


@pytest.mark.parametrize(
    ("force", "feet_only"),
    [
        ([0.0, 0.0, -40.0], False),  # the zero-action stance sags until a calf touches down
        ([0.0, 0.0, 30.0], True),
        ([25.0, 0.0, 0.0], True),
        ([0.0, -20.0, 0.0], False),  # the passive stance leans onto a thigh
        ([15.0, 15.0, -10.0], False),
    ],
)
def test_contact_forces_balance_pinned_force(eval_env_factory, force, feet_only):
    """Standing still: Σ f_contact = −(F_world + m g) within 2 %, and the label equals F."""
    env = eval_env_factory(2)
    env.reset()
    env.set_friction(1.25)
    env.set_force(np.array(force))
    feet, total = settle(env, 150)
    rot = quat_to_rotmat(env.backend.qpos[:, 3:7])  # random yaw: F is fixed in the base frame
    expected = -(np.einsum("nij,j->ni", rot, np.array(force)) + robot_weight(env))
    tolerance = np.broadcast_to(0.02 * np.linalg.norm(expected, axis=1, keepdims=True), expected.shape)
    np.testing.assert_array_less(np.abs(total - expected), tolerance)
    if feet_only:
        np.testing.assert_array_less(np.abs(feet - expected), tolerance)
    np.testing.assert_allclose(env.observation["targets"][:, 3:], np.tile(force, (2, 1)), atol=1e-5)
    assert env.state.episode_step.min() == 150  # nobody fell


def test_label_is_base_frame_when_yawed(eval_env_factory):
    """A world-x push on a robot yawed by +90° reads as −y in the base frame."""
    env = eval_env_factory(1)
    env.reset()
    qpos = env.backend.qpos.copy()
    qpos[:, 3:7] = yaw_quat(np.array([np.pi / 2]))
    env.backend.reset(np.array([0]), qpos, np.zeros_like(env.backend.qvel))
    env.set_force(np.array([0.0, -20.0, 0.0]))
    zero = np.zeros((1, 12))
    env.step(zero)
    applied_world = env.backend.body_contact_force(np.array([env.backend.index.base_body]))
    assert applied_world.shape == (1, 1, 3)
    np.testing.assert_allclose(env.backend._xfrc[0, 1, :3], [20.0, 0.0, 0.0], atol=0.5)
    np.testing.assert_allclose(env.observation["targets"][0, 3:], [0.0, -20.0, 0.0])
    np.testing.assert_allclose(env.applied_force()[0], [0.0, -20.0, 0.0])


def test_standing_robot_does_not_creep_under_side_force(eval_env_factory):
    """Static friction holds a 20 N side force at μ = 0.7: < 5 cm drift in 4 s after settling."""
    env = eval_env_factory(1)
    env.reset()
    env.set_force(np.array([0.0, 20.0, 0.0]))
    settle(env, 50, average_last=1)
    start = env.backend.qpos[0, :2].copy()
    _, total = settle(env, 200)
    assert np.linalg.norm(env.backend.qpos[0, :2] - start) < 0.05
    rot = quat_to_rotmat(env.backend.qpos[:, 3:7])
    expected = -(rot[0] @ np.array([0.0, 20.0, 0.0]) + robot_weight(env))
    np.testing.assert_allclose(total[0], expected, atol=0.02 * np.linalg.norm(expected))


def test_friction_is_per_environment(eval_env_factory):
    """Same forward force 0.8 m g: μ = 0.5 (holds ≤ 0.5 m g) slides, μ = 1.25 does not."""
    env = eval_env_factory(2)
    env.reset()
    env.set_friction(np.array([0.5, 1.25]))
    np.testing.assert_allclose(env.backend.friction(), [0.5, 1.25])
    settle(env, 50, average_last=1)
    start = env.backend.qpos[:, :2].copy()
    env.set_force(np.array([0.8 * 9.81 * 12.743, 0.0, 0.0]))
    settle(env, 50, average_last=1)
    moved = np.linalg.norm(env.backend.qpos[:, :2] - start, axis=1)
    assert moved[0] > 0.3, moved
    assert moved[1] < 0.1, moved


def test_diverged_sim_is_reset_without_touching_others(eval_env_factory):
    """Blow up sim 1; sims 0 and 2 match an untouched twin exactly, sim 1 is reset and counted."""
    env, twin = eval_env_factory(3, seed=4), eval_env_factory(3, seed=4)
    env.reset()
    twin.reset()
    zero = np.zeros((3, 12))
    for _ in range(5):
        env.step(zero)
        twin.step(zero)
    env.backend.qvel[1, 6:] = 1e9
    _, reward, done, info = env.step(zero)
    twin.step(zero)
    assert info["diverged"] == 1 and done.tolist() == [False, True, False]
    assert info["terminated"][1] and not info["time_outs"][1]
    assert np.isfinite(env.backend.qpos).all() and np.isfinite(reward).all()
    assert env.state.episode_step[1] == 0 and env.diverged_total == 1
    np.testing.assert_array_equal(env.backend.qpos[[0, 2]], twin.backend.qpos[[0, 2]])


def _drift_under_push(env, yaws: np.ndarray, share_of_grip: float) -> np.ndarray:
    """Metres each zero-action robot, yawed by `yaws` (rad) on μ = 0.3, moves in 2 s once it
    has settled under a base-x force of `share_of_grip` · μ m g."""
    env.reset()
    env.set_friction(0.3)
    qpos = env.backend.qpos.copy()
    qpos[:, 3:7] = yaw_quat(yaws)
    env.backend.reset(env._all, qpos, np.zeros_like(env.backend.qvel))
    settle(env, 50, average_last=1)
    weight = -robot_weight(env)[2]
    env.set_force(np.array([share_of_grip * 0.3 * weight, 0.0, 0.0]))
    settle(env, 50, average_last=1)  # the legs deflect, the base leans into the push
    start = env.backend.qpos[:, :2].copy()
    settle(env, 100, average_last=1)
    return np.linalg.norm(env.backend.qpos[:, :2] - start, axis=1)


def test_elliptic_cone_holds_a_push_below_the_grip_in_every_direction(eval_env_factory):
    """0.8 μ m g along the robot's heading: the elliptic (Coulomb) cone holds it whatever the
    yaw; MuJoCo's pyramidal cone holds it along the world axes but only μN/√2 at 45° to them."""
    yaws = np.radians([0.0, 22.5, 45.0, 90.0])
    elliptic = _drift_under_push(eval_env_factory(4, friction_cone="elliptic"), yaws, 0.8)
    pyramidal = _drift_under_push(eval_env_factory(4), yaws, 0.8)
    np.testing.assert_array_less(elliptic, 0.01)
    np.testing.assert_array_less(pyramidal[[0, 3]], 0.05)
    assert pyramidal[2] > 0.5, pyramidal  # at 45° the grip is 0.71 μ m g: it slides
