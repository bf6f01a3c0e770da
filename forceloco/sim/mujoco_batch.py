"""CPU backend: N simulations in one `mujoco.batch.Batch` (threaded C, persistent MjData)."""

from __future__ import annotations

import time

import mujoco
import numpy as np
from mujoco.batch import Batch, SimulationError

from forceloco.errors import UsageError
from forceloco.robot import go1
from forceloco.robot.model import CONES, ModelIndex, model_index, physics_model
from forceloco.sim.backend import ModelWriters, StateReadout

#: Menagerie's foot contact: condim 6 with torsional and rolling friction coefficients
MENAGERIE_FOOT_CONDIM = 6
MENAGERIE_FOOT_FRICTION = (0.02, 0.01)
#: a state beyond these bounds counts as diverged (m, m/s or rad/s)
MAX_ABS_QPOS = 1e3
MAX_ABS_QVEL = 1e3


class MujocoBatchBackend(StateReadout, ModelWriters):
    """Go1 simulations stepped by `Batch.step(nstep=4, stage=mjSTAGE_VEL)`."""

    def __init__(self, num_envs: int, nthread: int = 0, model: mujoco.MjModel | None = None):
        self.model = model if model is not None else physics_model()
        self.index: ModelIndex = model_index(self.model)
        self.num_envs = num_envs
        self.batch = Batch(self.model, num_envs, nthread, persistent=True)
        b = self.batch
        self._qpos = b.bind("qpos")
        self._qvel = b.bind("qvel")
        self._ctrl = b.bind("ctrl")
        self._xfrc = b.bind("xfrc_applied")
        self._sensordata = b.bind("sensordata")
        self._cfrc_ext = b.bind("cfrc_ext")
        self._actuator_force = b.bind("actuator_force")
        self._per_sim: dict[str, np.ndarray] = {"geom_friction": b.expand("geom_friction")}
        self._friction = self._per_sim["geom_friction"]
        self.physics_s = 0.0  # wall time spent inside Batch.step, s (for the training benchmark)
        self._warnings = np.zeros(num_envs, dtype=np.int64)
        self._all = np.arange(num_envs)
        b.reset(keyframe=0)

    @property
    def qpos(self) -> np.ndarray:
        return self._qpos

    @property
    def qvel(self) -> np.ndarray:
        return self._qvel

    def reset(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        if len(ids) == 0:
            return
        self.batch.reset(ids, keyframe=0, stage=mujoco.mjtStage.mjSTAGE_NONE)
        self._qpos[ids] = qpos
        self._qvel[ids] = qvel
        self._ctrl[ids] = go1.Q_NOMINAL
        self._xfrc[ids] = 0.0
        self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        self._warnings[ids] = self.batch.warning[ids, :, 0].sum(axis=1)

    def step(self, q_target: np.ndarray, base_force_world: np.ndarray) -> np.ndarray:
        self._ctrl[:] = q_target
        self._xfrc[:, self.index.base_body, :3] = base_force_world
        failed = np.zeros(self.num_envs, dtype=bool)
        start = time.perf_counter()
        try:
            self.batch.step(nstep=go1.SUBSTEPS, stage=mujoco.mjtStage.mjSTAGE_VEL)
        except SimulationError as err:
            failed[err.ids] = True
        finally:
            self.physics_s += time.perf_counter() - start
        warnings = self.batch.warning[:, :, 0].sum(axis=1)
        failed |= warnings != self._warnings
        self._warnings = warnings
        failed |= ~(np.abs(self._qpos) < MAX_ABS_QPOS).all(axis=1)
        failed |= ~(np.abs(self._qvel) < MAX_ABS_QVEL).all(axis=1)
        return failed

    #: MjData fields that fix what the next step computes (MuJoCo's integration state)
    STATE_FIELDS = ("qpos", "qvel", "act", "ctrl", "qacc_warmstart", "qfrc_applied", "xfrc_applied", "time")

    def state_dict(self) -> dict[str, np.ndarray]:
        """Every simulation's integration state and per-simulation model fields (copies)."""
        state = {f"data.{name}": self.batch.bind(name).copy() for name in self.STATE_FIELDS}
        state.update({f"model.{name}": v.copy() for name, v in self._per_sim.items()})
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore `state_dict()`: the next step continues exactly where it was taken."""
        for key, value in state.items():
            kind, name = key.split(".", 1)
            target = self.batch.bind(name) if kind == "data" else self._model_field(name)
            if target.shape != value.shape:
                raise UsageError(f"saved {key} has shape {value.shape}, this backend {target.shape}")
            target[...] = value
        self.batch.forward(self._all, stage=mujoco.mjtStage.mjSTAGE_VEL)
        self._warnings = self.batch.warning[:, :, 0].sum(axis=1)  # this process's own counters

    def use_menagerie_feet(self, ids: np.ndarray) -> None:
        """Menagerie's foot contacts in sims `ids`: condim 6, torsional and rolling friction,
        elliptic friction cone."""
        if len(ids) == 0:
            return
        self._model_field("geom_condim")[np.ix_(ids, self.index.foot_geoms)] = MENAGERIE_FOOT_CONDIM
        self._friction[np.ix_(ids, self._contact_geoms, [1, 2])] = MENAGERIE_FOOT_FRICTION
        self._model_field("opt.cone")[ids] = CONES["elliptic"]

    def _model_field(self, name: str) -> np.ndarray:
        """Per-simulation copy of a model field, made on first use (unexpanded fields are shared;
        Batch.step reads the copies in place)."""
        if name not in self._per_sim:
            self._per_sim[name] = self.batch.expand(name)
        return self._per_sim[name]

    def add_base_velocity(self, ids: np.ndarray, dv_world: np.ndarray) -> None:
        self._qvel[ids, :3] += dv_world
