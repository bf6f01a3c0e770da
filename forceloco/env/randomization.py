"""Per-env physics randomization (docs/design.md, Robustness): actuator gains and contact
stiffness drawn at every reset, Menagerie's foot contacts in a fixed share of robots."""

from __future__ import annotations

import numpy as np

from forceloco.env.config import ModelRandomization
from forceloco.env.rng import RandomSource
from forceloco.robot import go1
from forceloco.sim.backend import PhysicsBackend


def menagerie_envs(rng: RandomSource, n: int, cfg: ModelRandomization) -> np.ndarray:
    """Ids of the envs whose feet take Menagerie's contacts (none, and no draw, at share 0)."""
    if cfg.menagerie_share <= 0.0:
        return np.zeros(0, dtype=np.int64)
    return np.flatnonzero(rng.random(n) < cfg.menagerie_share)


def randomize(backend: PhysicsBackend, ids: np.ndarray, rng: RandomSource, cfg: ModelRandomization) -> None:
    """Draw PD gains (per env, one scale for all joints) and the contact time constant for the
    envs `ids`; a term whose bounds are equal is left as built and draws nothing."""
    n = ids.size
    if n == 0:
        return
    (kp_lo, kp_hi), (kd_lo, kd_hi) = cfg.kp_scale, cfg.kd_scale
    if kp_lo != kp_hi or kd_lo != kd_hi:
        kp = go1.KP * rng.uniform(kp_lo, kp_hi, size=n)
        kd = go1.KD * rng.uniform(kd_lo, kd_hi, size=n)
        shape = (n, go1.NUM_JOINTS)
        backend.set_pd_gains(ids, np.broadcast_to(kp[:, None], shape), np.broadcast_to(kd[:, None], shape))
    low, high = cfg.contact_timeconst
    if low != high:
        backend.set_contact_timeconst(ids, rng.uniform(low, high, size=n))
