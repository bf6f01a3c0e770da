"""GPU backend: N Go1 worlds in MuJoCo Warp (`pip install 'forceloco[gpu]'`), behind the same
`PhysicsBackend` interface as the CPU batch backend.

The env's observation, reward and disturbance code is unchanged: this backend keeps host
(numpy, float64) mirrors of the state the env reads and writes, and copies per control step:
joint targets and base forces to the device before the 4 physics substeps; qpos, qvel,
sensordata, cfrc_ext and actuator_force back after them (with 18 DoF, 23 sensor values and
18 bodies that is ≈ 0.6 kB per world and step each way; docs/design.md, GPU backend).
Warp computes in float32. MuJoCo's autoreset is off in our model; Warp refuses it anyway, so
diverged worlds are detected here (non-finite or huge state) and reset by the env alone.
Per-world fields: friction, contact time constants and PD gains. Menagerie's per-world
condim and friction cone are not per-world fields in Warp: `use_menagerie_feet` refuses.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from forceloco.errors import UsageError
from forceloco.robot import go1
from forceloco.robot.model import ModelIndex, model_index, physics_model
from forceloco.sim.backend import ModelWriters, StateReadout
from forceloco.sim.mujoco_batch import MAX_ABS_QPOS, MAX_ABS_QVEL

INSTALL_HINT = "pip install 'forceloco[gpu]'  (mujoco-warp 4.0.0, warp-lang)"
#: per-world model fields (Warp's batched `*` fields)
PER_WORLD = ("geom_friction", "geom_solref", "actuator_gainprm", "actuator_biasprm")
NCONMAX = 48  # contacts per world (the robot touches the floor with ≤ 13 geoms)
NJMAX = 256  # constraint rows per world


def _warp():
    try:
        import mujoco_warp as mjw
        import warp as wp
    except ImportError as err:
        raise UsageError(f"the warp backend needs MuJoCo Warp: {INSTALL_HINT}") from err
    return wp, mjw


class MujocoWarpBackend(StateReadout, ModelWriters):
    """Go1 worlds stepped by `mujoco_warp.step` on `device` ("cpu" or "cuda[:i]")."""

    def __init__(self, num_envs: int, device: str = "cpu", model: mujoco.MjModel | None = None):
        wp, mjw = _warp()
        self.wp, self.mjw = wp, mjw
        base = model if model is not None else physics_model()
        self.model = _without_autoreset(base)
        self.index: ModelIndex = model_index(self.model)
        self.num_envs = n = num_envs
        self.device = wp.get_device(device)
        data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, data, 0)
        mujoco.mj_forward(self.model, data)
        with wp.ScopedDevice(self.device):
            self.m = mjw.put_model(self.model, batch_sizes=dict.fromkeys(PER_WORLD, n))
            self.d = mjw.put_data(self.model, data, nworld=n, nconmax=NCONMAX, njmax=NJMAX)
        self._qpos = np.tile(data.qpos, (n, 1))
        self._qvel = np.tile(data.qvel, (n, 1))
        self._ctrl = np.tile(data.ctrl, (n, 1))
        self._xfrc = np.zeros((n, self.model.nbody, 6))
        self._sensordata = np.tile(data.sensordata, (n, 1))
        self._cfrc_ext = np.tile(data.cfrc_ext, (n, 1, 1))
        self._actuator_force = np.tile(data.actuator_force, (n, 1))
        self._per_world = {name: np.tile(getattr(self.model, name), (n, 1, 1)) for name in PER_WORLD}
        self._friction = self._per_world["geom_friction"]
        self._state_dirty = False
        self._model_dirty = False
        self.physics_s = 0.0

    # ------------------------------------------------------------------ state the env reads
    @property
    def qpos(self) -> np.ndarray:
        self._state_dirty = True  # the env may write into it (resets, pushes)
        return self._qpos

    @property
    def qvel(self) -> np.ndarray:
        self._state_dirty = True
        return self._qvel

    # ------------------------------------------------------------------ stepping
    def _push(self, name: str, values: np.ndarray) -> None:
        target = getattr(self.d, name) if hasattr(self.d, name) else getattr(self.m, name)
        target.assign(self.wp.array(values.astype(np.float32), dtype=target.dtype, device=self.device))

    def _pull(self, name: str) -> np.ndarray:
        return getattr(self.d, name).numpy().astype(np.float64).reshape(self.num_envs, -1)

    def step(self, q_target: np.ndarray, base_force_world: np.ndarray) -> np.ndarray:
        self._ctrl[:] = q_target
        self._xfrc[:, self.index.base_body, :3] = base_force_world
        start = time.perf_counter()
        with self.wp.ScopedDevice(self.device):
            if self._model_dirty:
                for name, values in self._per_world.items():
                    getattr(self.m, name).assign(
                        self.wp.array(values.astype(np.float32), dtype=getattr(self.m, name).dtype)
                    )
                self._model_dirty = False
            if self._state_dirty:
                self._push("qpos", self._qpos)
                self._push("qvel", self._qvel)
                self._state_dirty = False
            self._push("ctrl", self._ctrl)
            self._push("xfrc_applied", self._xfrc)
            for _ in range(go1.SUBSTEPS):
                self.mjw.step(self.m, self.d)
            self._qpos[:] = self._pull("qpos")
            self._qvel[:] = self._pull("qvel")
            self._sensordata[:] = self._pull("sensordata")
            self._cfrc_ext[:] = self._pull("cfrc_ext").reshape(self._cfrc_ext.shape)
            self._actuator_force[:] = self._pull("actuator_force")
        self.physics_s += time.perf_counter() - start
        finite = (np.abs(self._qpos) < MAX_ABS_QPOS).all(axis=1) & (np.abs(self._qvel) < MAX_ABS_QVEL).all(
            axis=1
        )
        return ~finite

    def reset(self, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        if len(ids) == 0:
            return
        self._qpos[ids] = qpos
        self._qvel[ids] = qvel
        self._ctrl[ids] = go1.Q_NOMINAL
        self._xfrc[ids] = 0.0
        self._state_dirty = True
        with self.wp.ScopedDevice(self.device):
            warmstart = self._pull("qacc_warmstart")
            warmstart[ids] = 0.0  # a diverged world must not warm-start from its NaNs
            self._push("qacc_warmstart", warmstart)

    # ------------------------------------------------------------------ per-world model fields
    def _model_field(self, name: str) -> np.ndarray:
        self._model_dirty = True  # uploaded before the next step
        return self._per_world[name]

    def use_menagerie_feet(self, ids: np.ndarray) -> None:
        if len(ids):
            raise UsageError(
                "the warp backend cannot give single worlds Menagerie's foot contacts (condim and "
                "friction cone are not per-world fields in MuJoCo Warp); set "
                "randomization.menagerie_share=0 or use the mujoco backend"
            )

    def add_base_velocity(self, ids: np.ndarray, dv_world: np.ndarray) -> None:
        self._qvel[ids, :3] += dv_world
        self._state_dirty = True

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        with self.wp.ScopedDevice(self.device):
            state = {f"data.{name}": self._pull(name) for name in ("qpos", "qvel", "ctrl", "qacc_warmstart")}
        state.update({f"model.{name}": v.copy() for name, v in self._per_world.items()})
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        for key, value in state.items():
            kind, name = key.split(".", 1)
            if kind == "model":
                self._per_world[name][...] = value
            elif name in ("qpos", "qvel", "ctrl"):
                getattr(self, f"_{name}")[...] = value
        self._model_dirty = self._state_dirty = True
        with self.wp.ScopedDevice(self.device):
            self._push("qacc_warmstart", state["data.qacc_warmstart"])


def _without_autoreset(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of `model` with MuJoCo's autoreset enabled (Warp refuses the disable flag; this
    backend detects diverged worlds itself)."""
    import copy

    out = copy.deepcopy(model)
    out.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    return out
