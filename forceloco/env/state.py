"""The per-env arrays the env carries from one step to the next, in one place: what starts
anew with each episode is cleared by one `reset(ids)`, and one `state_dict()` saves it all
with a checkpoint."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from forceloco.robot import go1

#: arrays that start from zero with every episode; the rest are commands, forces and pins,
#: which a reset resamples or keeps
EPISODE = (
    "actions",
    "last_actions",
    "last_joint_vel",
    "air_time",
    "last_contact",
    "episode_step",
    "tracking_sum",
)


@dataclass
class EnvState:
    """(N, …) arrays, base frame where a frame applies."""

    actions: np.ndarray  # (N, 12) a_t, the last action applied
    last_actions: np.ndarray  # (N, 12) a_{t−1}
    last_joint_vel: np.ndarray  # (N, 12) rad/s, for the joint-acceleration term
    command: np.ndarray  # (N, 3) v_x, v_y m/s, ω_z rad/s
    force_base: np.ndarray  # (N, 3) N, the external force ξ_t
    force_pinned: np.ndarray  # (N,) bool: set_force holds it (no resampling)
    command_pinned: np.ndarray  # (N,) bool: set_command holds it
    friction_pinned: np.ndarray  # (N,) bool: set_friction holds it across resets
    episode_step: np.ndarray  # (N,) int, control steps since the episode began
    air_time: np.ndarray  # (N, 4) s since each foot left the floor
    last_contact: np.ndarray  # (N, 4) bool, last step's raw foot contact
    tracking_sum: np.ndarray  # (N,) the episode's unweighted linear-tracking reward (curriculum)
    #: per reward term, the episode's sum Δt·w_j·Σ r_j (N,)
    episode_sums: dict[str, np.ndarray]

    @classmethod
    def zeros(cls, n: int, reward_terms: list[str]) -> EnvState:
        joints, legs = (n, go1.NUM_JOINTS), (n, len(go1.LEGS))
        return cls(
            actions=np.zeros(joints),
            last_actions=np.zeros(joints),
            last_joint_vel=np.zeros(joints),
            command=np.zeros((n, 3)),
            force_base=np.zeros((n, 3)),
            force_pinned=np.zeros(n, dtype=bool),
            command_pinned=np.zeros(n, dtype=bool),
            friction_pinned=np.zeros(n, dtype=bool),
            episode_step=np.zeros(n, dtype=np.int64),
            air_time=np.zeros(legs),
            last_contact=np.zeros(legs, dtype=bool),
            tracking_sum=np.zeros(n),
            episode_sums={name: np.zeros(n) for name in reward_terms},
        )

    def reset(self, ids: np.ndarray) -> None:
        """Start the episodes of envs `ids` from zero."""
        for name in EPISODE:
            getattr(self, name)[ids] = 0
        for sums in self.episode_sums.values():
            sums[ids] = 0.0

    def state_dict(self) -> dict[str, dict[str, np.ndarray]]:
        """Copies: ``arrays`` (every field but the sums) and ``episode_sums``."""
        return {
            "arrays": {
                f.name: getattr(self, f.name).copy() for f in fields(self) if f.name != "episode_sums"
            },
            "episode_sums": {name: v.copy() for name, v in self.episode_sums.items()},
        }

    def load_state_dict(self, state: dict[str, dict[str, np.ndarray]]) -> None:
        for name, value in state["arrays"].items():
            getattr(self, name)[...] = value
        for name, value in state["episode_sums"].items():
            self.episode_sums[name][...] = value
