import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from forceloco.env import disturbances, spatial

quats = arrays(np.float64, (5, 4), elements=st.floats(-1, 1)).filter(
    lambda q: np.all(np.linalg.norm(q, axis=1) > 0.1)
)
vecs = arrays(np.float64, (5, 3), elements=st.floats(-100, 100))


@given(quats, vecs)
@settings(max_examples=50, deadline=None)
def test_base_world_round_trip(q, v):
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    rot = spatial.quat_to_rotmat(q)
    np.testing.assert_allclose(
        np.einsum("nij,nkj->nik", rot, rot), np.broadcast_to(np.eye(3), rot.shape), atol=1e-9
    )
    np.testing.assert_allclose(spatial.to_base(rot, spatial.to_world(rot, v)), v, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(spatial.projected_gravity(rot), axis=1), 1.0)


@given(st.floats(-np.pi + 1e-6, np.pi - 1e-6))
def test_yaw_quat_and_yaw_agree(angle):
    rot = spatial.quat_to_rotmat(spatial.yaw_quat(np.array([angle])))
    assert np.isclose(spatial.yaw(rot)[0], angle)
    xy = np.array([[[np.cos(angle), np.sin(angle)]]])
    np.testing.assert_allclose(spatial.rotate_xy(xy, np.array([angle])), [[[1.0, 0.0]]], atol=1e-12)


def test_force_samples_are_isotropic_and_bounded():
    f = disturbances.sample_force(np.random.default_rng(0), 200000, 70.0)
    norm = np.linalg.norm(f, axis=1)
    assert norm.max() <= 70.0 and abs(norm.mean() - 35.0) < 0.3
    direction = f / norm[:, None]
    np.testing.assert_allclose(direction.mean(axis=0), 0.0, atol=0.01)
    np.testing.assert_allclose((direction**2).mean(axis=0), 1 / 3, atol=0.01)


def test_pushes_are_planar_and_bounded():
    dv = disturbances.sample_push(np.random.default_rng(0), 10000, 1.0)
    assert np.all(dv[:, 2] == 0) and np.linalg.norm(dv, axis=1).max() <= 1.0


def test_projected_gravity_from_quaternion_matches_rotation_matrix():
    q = np.random.default_rng(1).normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    want = spatial.projected_gravity(spatial.quat_to_rotmat(q))
    np.testing.assert_allclose(spatial.projected_gravity_quat(q), want, atol=1e-12)
