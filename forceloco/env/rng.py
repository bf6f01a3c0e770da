"""Counter-based random numbers per environment.

Draw k of env i depends only on (seed, key_i, k): not on how many other envs there are or
what they drew. So a robot in a 63-condition sweep sees exactly the random numbers it would
see alone (same seed and key), and conditions can share robots' randomness (common random
numbers). Everything is vectorized (splitmix64 on uint64 arrays), no loop over envs.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from forceloco.errors import UsageError

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_TO_UNIT = 2.0**-53


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64 finalizer (uint64 arrays wrap on overflow)."""
    x = x + _GOLDEN
    x = (x ^ (x >> np.uint64(30))) * _M1
    x = (x ^ (x >> np.uint64(27))) * _M2
    return x ^ (x >> np.uint64(31))


class RandomSource(Protocol):
    """What the samplers need of a random source (numpy's Generator or an EnvRandom view);
    axis 0 of every size is the envs drawn for."""

    def random(self, size) -> np.ndarray: ...

    def uniform(self, low=0.0, high=1.0, size=None) -> np.ndarray: ...

    def standard_normal(self, size) -> np.ndarray: ...

    def integers(self, low, high=None, size=None) -> np.ndarray: ...


class EnvRandom:
    """Per-env streams: `for_ids(ids)` gives a numpy-Generator-like view over those envs."""

    def __init__(self, seed: int, keys: np.ndarray):
        self.keys = _mix(np.asarray(keys, dtype=np.uint64) ^ _mix(np.array([seed], dtype=np.uint64)))
        self.count = np.zeros(len(keys), dtype=np.uint64)

    def _unit(self, ids: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        """Uniform [0, 1) floats of shape (len(ids), *rest); advances each env's counter."""
        base = _mix(self.keys[ids] ^ _mix(self.count[ids]))
        self.count[ids] += np.uint64(1)
        width = int(np.prod(shape[1:], dtype=np.int64)) if len(shape) > 1 else 1
        cols = np.arange(1, width + 1, dtype=np.uint64) * _GOLDEN
        bits = _mix(base[:, None] ^ cols[None, :])
        return ((bits >> np.uint64(11)).astype(np.float64) * _TO_UNIT).reshape(shape)

    def for_ids(self, ids: np.ndarray) -> EnvRandomView:
        return EnvRandomView(self, np.asarray(ids, dtype=np.int64))

    def state(self) -> dict:
        return {"count": self.count.copy()}

    def set_state(self, state: dict) -> None:
        self.count[:] = state["count"]


class EnvRandomView:
    """The subset of numpy.random.Generator that the env's samplers use; axis 0 = the envs."""

    def __init__(self, parent: EnvRandom, ids: np.ndarray):
        self.parent, self.ids = parent, ids

    def _shape(self, size) -> tuple[int, ...]:
        shape = (size,) if isinstance(size, int | np.integer) else tuple(size)
        if shape[0] != len(self.ids):
            raise UsageError(f"draw of shape {shape} for {len(self.ids)} envs")
        return shape

    def random(self, size) -> np.ndarray:
        return self.parent._unit(self.ids, self._shape(size))

    def uniform(self, low=0.0, high=1.0, size=None) -> np.ndarray:
        shape = self._shape(size if size is not None else len(self.ids))
        return low + (np.asarray(high) - low) * self.random(shape)

    def standard_normal(self, size) -> np.ndarray:
        shape = self._shape(size)
        u = self.random((*shape, 2)) if len(shape) > 1 else self.random((shape[0], 2))
        u1, u2 = 1.0 - u[..., 0], u[..., 1]  # u1 in (0, 1]: log is finite
        return (np.sqrt(-2.0 * np.log(u1)) * np.cos(2 * np.pi * u2)).reshape(shape)

    def integers(self, low, high=None, size=None) -> np.ndarray:
        if high is None:
            low, high = 0, low
        shape = self._shape(size if size is not None else len(self.ids))
        return (low + np.floor(self.random(shape) * (high - low))).astype(np.int64)
