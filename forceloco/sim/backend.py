"""The interface every physics backend offers the environment (CPU `mujoco.batch` today).

The env never touches MuJoCo directly: it reads state arrays and contact forces from a backend
and writes joint targets and base forces to it, so a GPU backend (MuJoCo Warp, MJX) can be
added behind the same methods.
"""

from __future__ import annotations

from typing import Protocol

import mujoco
import numpy as np

from forceloco.errors import UsageError
from forceloco.robot.go1 import FRICTION_CONE, FrictionCone
from forceloco.robot.model import ModelIndex, physics_model


class PhysicsBackend(Protocol):
    """N Go1 simulations stepped together. All arrays are (N, ...), world frame unless noted."""

    num_envs: int
    model: mujoco.MjModel  # the compiled model (shared by all simulations)
    index: ModelIndex  # ids of the named parts, canonical order
    physics_s: float  # wall time spent stepping the physics so far, s

    def reset(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Set the full state of simulations `ids` (sorted, unique) and recompute kinematics."""

    def step(self, q_target: np.ndarray, base_force_world: np.ndarray) -> np.ndarray:
        """Advance one control step with joint targets (N, 12) rad and base forces (N, 3) N.

        Returns a (N,) bool mask of simulations that diverged in this step (MuJoCo error or
        warning, non-finite or huge state); their state is undefined until reset.
        """

    def set_friction(self, ids: np.ndarray, mu: np.ndarray) -> None:
        """Sliding friction coefficient (len(ids),) on the feet and the floor of each sim."""

    def state_dict(self) -> dict[str, np.ndarray]:
        """The simulations' integration state and per-simulation model fields."""

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore `state_dict()` so the next step continues exactly."""

    def set_pd_gains(self, ids: np.ndarray, kp: np.ndarray, kd: np.ndarray) -> None:
        """Joint PD gains (len(ids), 12): kp N·m/rad, kd N·m·s/rad."""

    def set_contact_timeconst(self, ids: np.ndarray, timeconst: np.ndarray) -> None:
        """Contact stiffness of feet and floor (solref time constant, s) per sim (len(ids),)."""

    def use_menagerie_feet(self, ids: np.ndarray) -> None:
        """Menagerie's foot contacts (condim 6, torsional/rolling friction, elliptic cone) in sims `ids`."""

    def add_base_velocity(self, ids: np.ndarray, dv_world: np.ndarray) -> None:
        """Add a world-frame linear velocity change (len(ids), 3) m/s to the base."""

    @property
    def qpos(self) -> np.ndarray:
        """Generalized positions (N, nq): base position (m), base quaternion wxyz, joints."""

    @property
    def qvel(self) -> np.ndarray:
        """Generalized velocities (N, nv): base linear (world), base angular (base frame), joints."""

    def joint_pos(self) -> np.ndarray:
        """Joint angles (N, 12), rad, canonical order."""

    def joint_vel(self) -> np.ndarray:
        """Joint velocities (N, 12), rad/s, canonical order."""

    def joint_torque(self) -> np.ndarray:
        """Applied joint torques (N, 12), N·m, canonical order (after saturation)."""

    def foot_pos(self) -> np.ndarray:
        """Foot positions (N, 4, 3), m, world frame, legs FR, FL, RR, RL."""

    def foot_vel(self) -> np.ndarray:
        """Foot velocities (N, 4, 3), m/s, world frame."""

    def foot_contact_force(self) -> np.ndarray:
        """Contact force on each foot (N, 4, 3), N, world frame."""

    def body_contact_force(self, bodies: np.ndarray) -> np.ndarray:
        """Contact force (N, len(bodies), 3), N, world frame, on the given body ids."""


class StateReadout:
    """The readers every backend shares, over its (N, …) host arrays `_qpos`, `_qvel`,
    `_actuator_force`, `_sensordata`, `_cfrc_ext`, `_xfrc`, `_friction` and its `index`."""

    index: ModelIndex

    def joint_pos(self) -> np.ndarray:
        return self._qpos[:, self.index.qpos_adr]

    def joint_vel(self) -> np.ndarray:
        return self._qvel[:, self.index.dof_adr]

    def joint_torque(self) -> np.ndarray:
        return self._actuator_force  # actuators are created in canonical order

    def foot_pos(self) -> np.ndarray:
        return self._sensordata[:, self.index.foot_pos_sensor]

    def foot_vel(self) -> np.ndarray:
        return self._sensordata[:, self.index.foot_vel_sensor]

    def foot_contact_force(self) -> np.ndarray:
        # feet are massless bodies with nothing applied: cfrc_ext's force part is the contact
        return self._cfrc_ext[:, self.index.foot_bodies, 3:]

    def body_contact_force(self, bodies: np.ndarray) -> np.ndarray:
        # cfrc_ext holds contact plus applied forces; only the base has an applied force
        force = self._cfrc_ext[:, bodies, 3:]
        applied = bodies == self.index.base_body
        if applied.any():
            force[:, applied] -= self._xfrc[:, self.index.base_body, None, :3]
        return force

    def friction(self) -> np.ndarray:
        """Sliding friction of the floor per simulation, (N,)."""
        return self._friction[:, self.index.floor_geom, 0]


class ModelWriters:
    """The per-simulation model fields every backend sets (domain randomization), through
    its `_model_field(name)`: the (N, …) per-simulation copy of a model field, marked as
    changed for the next step."""

    index: ModelIndex

    def _model_field(self, name: str) -> np.ndarray:
        raise NotImplementedError

    @property
    def _contact_geoms(self) -> np.ndarray:
        """Feet and floor: MuJoCo mixes a contact's friction (the larger) and solref from both
        geoms, so both get the value (Table III)."""
        return np.append(self.index.foot_geoms, self.index.floor_geom)

    def set_friction(self, ids: np.ndarray, mu: np.ndarray) -> None:
        """Sliding friction of feet and floor (len(ids),)."""
        self._model_field("geom_friction")[np.ix_(ids, self._contact_geoms, [0])] = np.asarray(mu)[
            :, None, None
        ]

    def set_pd_gains(self, ids: np.ndarray, kp: np.ndarray, kd: np.ndarray) -> None:
        """Position-actuator gains (len(ids), 12): kp N·m/rad, kd N·m·s/rad."""
        gain, bias = self._model_field("actuator_gainprm"), self._model_field("actuator_biasprm")
        gain[ids, :, 0] = kp
        bias[ids, :, 1] = -kp
        bias[ids, :, 2] = -kd

    def set_contact_timeconst(self, ids: np.ndarray, timeconst: np.ndarray) -> None:
        """Contact stiffness of feet and floor: solref time constant (len(ids),), s."""
        solref = self._model_field("geom_solref")
        solref[np.ix_(ids, self._contact_geoms, [0])] = np.asarray(timeconst)[:, None, None]


def make_backend(
    kind: str, num_envs: int, nthread: int = 0, device: str = "cpu", cone: FrictionCone = FRICTION_CONE
) -> PhysicsBackend:
    """The physics backend `kind` ("mujoco": CPU batch; "warp": MuJoCo Warp on `device`) of the
    training model with friction `cone`."""
    model = physics_model(cone)
    if kind == "mujoco":
        from forceloco.sim.mujoco_batch import MujocoBatchBackend

        return MujocoBatchBackend(num_envs, nthread, model=model)
    if kind == "warp":
        from forceloco.sim.mujoco_warp import MujocoWarpBackend

        return MujocoWarpBackend(num_envs, device, model=model)
    raise UsageError(f"unknown physics backend {kind!r}; choose 'mujoco' or 'warp'")
