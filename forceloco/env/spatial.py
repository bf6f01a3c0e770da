"""Batched rotations. Quaternions are MuJoCo's (w, x, y, z); R maps base frame to world frame."""

from __future__ import annotations

import numpy as np


def quat_to_rotmat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) from unit quaternions (N, 4) wxyz."""
    w, x, y, z = (quat[:, i] for i in range(4))
    r = np.empty((quat.shape[0], 3, 3), dtype=quat.dtype)
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - w * z)
    r[:, 0, 2] = 2 * (x * z + w * y)
    r[:, 1, 0] = 2 * (x * y + w * z)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - w * x)
    r[:, 2, 0] = 2 * (x * z - w * y)
    r[:, 2, 1] = 2 * (y * z + w * x)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def to_world(rot: np.ndarray, v_base: np.ndarray) -> np.ndarray:
    """World-frame vectors (N, 3) from base-frame vectors (N, 3)."""
    return np.einsum("nij,nj->ni", rot, v_base)


def to_base(rot: np.ndarray, v_world: np.ndarray) -> np.ndarray:
    """Base-frame vectors (N, 3) from world-frame vectors (N, 3): Rᵀ v."""
    return np.einsum("nji,nj->ni", rot, v_world)


def projected_gravity(rot: np.ndarray) -> np.ndarray:
    """Unit gravity direction in the base frame (N, 3): Rᵀ (0, 0, −1)."""
    return -rot[:, 2, :]


def projected_gravity_quat(quat: np.ndarray) -> np.ndarray:
    """Projected gravity (N, 3) straight from unit quaternions (N, 4) wxyz: −(third row of R)."""
    w, x, y, z = (quat[:, i] for i in range(4))
    return -np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1)


def yaw(rot: np.ndarray) -> np.ndarray:
    """Heading angle (N,), rad, of the base x-axis about world z."""
    return np.arctan2(rot[:, 1, 0], rot[:, 0, 0])


def yaw_quat(angle: np.ndarray) -> np.ndarray:
    """Quaternions (N, 4) wxyz of pure rotations by `angle` (N,) rad about z."""
    half = 0.5 * np.asarray(angle)
    zeros = np.zeros_like(half)
    return np.stack([np.cos(half), zeros, zeros, np.sin(half)], axis=-1)


def rotate_xy(xy: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotate planar vectors (N, K, 2) by −angle (N,): world xy into the yaw-aligned frame."""
    c = np.cos(angle)[:, None]
    s = np.sin(angle)[:, None]
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([c * x + s * y, -s * x + c * y], axis=-1)
