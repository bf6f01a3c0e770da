"""One Go1 in plain MuJoCo driven through the deployment runtime (sim-to-sim, leash trials).

The runtime sees only raw readings, as on hardware; MuJoCo's position actuators are the joint
PD (kp 30, kv 1), evaluated every physics step (500 Hz at dt 0.002 s) on the 50 Hz targets.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from forceloco.deploy.runtime import Reading, Runtime
from forceloco.env.config import EnvConfig
from forceloco.env.spatial import projected_gravity, quat_to_rotmat, to_base, yaw
from forceloco.env.terminations import overturned
from forceloco.errors import UsageError
from forceloco.interaction.guidance import Guidance, GuidanceConfig
from forceloco.interaction.tether import HandlePath, Tether
from forceloco.robot import go1
from forceloco.robot.model import Contacts, build_spec, model_index, with_friction_cone, with_home_pose
from forceloco.robot.payload import add_payload

#: reset height and tilt limit as in the env (docs/design.md#falls)
ENV_DEFAULTS = EnvConfig()
MIN_HEIGHT = 0.1  # m: a base below this has fallen (the env detects falls by trunk contact)


class SimGo1:
    """A single simulated Go1: `reading()` gives raw sensors, `tick(q_des)` advances 0.02 s."""

    def __init__(
        self,
        contacts: Contacts = "menagerie",
        timestep: float = 0.002,
        payload_kg: float = 0.0,
        visual: bool = False,
        training_cone: go1.FrictionCone = go1.FRICTION_CONE,
    ):
        """`visual`: keep the meshes (for the interactive viewer; they do not collide);
        `training_cone`: the friction cone of the "training" contacts (Menagerie's are elliptic)."""
        substeps = go1.CONTROL_DT / timestep
        if abs(substeps - round(substeps)) > 1e-9:
            raise UsageError(f"the physics step {timestep} s must divide the 0.02 s control step")
        spec = build_spec(visual=visual, contacts=contacts, timestep=timestep)
        if payload_kg > 0:
            add_payload(spec, payload_kg)
        self.model = with_home_pose(spec.compile())
        if contacts == "training":
            with_friction_cone(self.model, training_cone)
        self.data = mujoco.MjData(self.model)
        self.index = model_index(self.model)
        self.substeps = round(substeps)
        self.contacts, self.timestep, self.payload_kg = contacts, timestep, payload_kg
        self.reset()

    def reset(self) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        self.data.qpos[2] = ENV_DEFAULTS.reset_height
        mujoco.mj_forward(self.model, self.data)

    @property
    def rot(self) -> np.ndarray:
        """Base-to-world rotation (3, 3)."""
        return quat_to_rotmat(self.data.qpos[None, 3:7])[0]

    def reading(self) -> Reading:
        d, i = self.data, self.index
        return Reading(
            joint_pos=d.qpos[i.qpos_adr].copy(),
            joint_vel=d.qvel[i.dof_adr].copy(),
            gyro=d.qvel[3:6].copy(),  # free joint: body-frame angular velocity
            quaternion=d.qpos[3:7].copy(),
        )

    def base_velocity(self) -> np.ndarray:
        """True base linear velocity (3,), m/s, base frame."""
        return to_base(self.rot[None], self.data.qvel[None, :3])[0]

    def base_point(self, point_base: np.ndarray) -> np.ndarray:
        """World position (3,) of a point given in the base frame, m."""
        return self.data.qpos[:3] + self.rot @ np.asarray(point_base)

    def overturned(self) -> bool:
        gravity = projected_gravity(self.rot[None])
        return bool(overturned(gravity, ENV_DEFAULTS.tilt_limit)[0] or self.data.qpos[2] < MIN_HEIGHT)

    def tick(
        self, q_des: np.ndarray, external: Callable[[SimGo1], tuple[np.ndarray, np.ndarray]] | None = None
    ):
        """Hold q_des (12,) rad for 0.02 s. `external(sim)` → (force (3,) N world, point (3,) m world)
        is re-evaluated each physics step and applied as a force at that point on the trunk."""
        self.data.ctrl[:] = q_des
        base = self.index.base_body
        for _ in range(self.substeps):
            if external is not None:
                force, point = external(self)
                torque = np.cross(point - self.data.xipos[base], force)
                self.data.xfrc_applied[base] = np.concatenate([force, torque])
            mujoco.mj_step(self.model, self.data)


@dataclass
class Leash:
    """Commands from the leash map, through the guidance layer, applied to the robot's own
    force estimate; a tether pulls it. `guidance=PAPER` is eq. (9) alone (clipped)."""

    path: HandlePath
    tether: Tether = field(default_factory=Tether)
    guidance: GuidanceConfig = field(default_factory=GuidanceConfig)
    origin: np.ndarray = field(default_factory=lambda: np.zeros(2))
    t: float = 0.0

    def external(self, sim: SimGo1) -> tuple[np.ndarray, np.ndarray]:
        attach = sim.base_point(self.tether.attach_base)
        return self.tether.force(self.path.handle(self.t, self.origin), attach), attach


def constant_force(force_base: np.ndarray) -> Callable[[SimGo1], tuple[np.ndarray, np.ndarray]] | None:
    """`SimGo1.tick`'s external force for a constant base-frame force (3,) N at the trunk's
    centre of mass (None for no force)."""
    if not np.any(force_base):
        return None
    return lambda sim: (sim.rot @ force_base, sim.data.xipos[sim.index.base_body].copy())


def simulate(
    runtime: Runtime,
    sim: SimGo1,
    seconds: float,
    command: np.ndarray | None = None,
    leash: Leash | None = None,
    on_tick: Callable[[SimGo1, dict], None] | None = None,
    force_base: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Run `seconds` of 50 Hz ticks under a fixed command (v_x, v_y, ω_z) or leash guidance;
    `force_base`: with a fixed command, a constant force (3,) N in the base frame on the
    trunk's centre of mass (the env's external force).

    Returns per-tick arrays (T, …): t, pos (3), yaw, velocity (3, true, base), yaw_rate,
    command (3), force_true (3, N base: tether pull plus payload weight), force_est (3),
    velocity_est (3), handle (3) when leashed, and `fell` (bool, first overturn time)."""
    if (command is None) == (leash is None):
        raise UsageError("give either a fixed command or a leash")
    if force_base is not None and leash is not None:
        raise UsageError("a constant force goes with a fixed command, not with the leash")
    pushed = np.zeros(3) if force_base is None else np.asarray(force_base, dtype=float)
    if pushed.shape != (3,) or not np.isfinite(pushed).all():
        raise UsageError(f"the force is three finite numbers FX FY FZ in N, got {force_base}")
    sim.reset()
    runtime.reset()
    if leash is not None:
        leash.origin = sim.data.qpos[:2].copy()
    steps = round(seconds / go1.CONTROL_DT)
    if steps < 1:
        raise UsageError(f"seconds must cover at least one {go1.CONTROL_DT} s tick, got {seconds}")
    log: dict[str, list] = {}
    cmd = np.zeros(3) if command is None else np.asarray(command, dtype=float)
    estimate = np.zeros(3)
    fell = False
    weight = np.array([0.0, 0.0, -go1.GRAVITY * sim.payload_kg])
    limits = tuple(runtime.spec["command_limits"])  # the model's own trained ranges
    guidance = Guidance(leash.guidance, limits, go1.CONTROL_DT) if leash is not None else None
    external = leash.external if leash is not None else constant_force(pushed)
    for k in range(steps):
        t = k * go1.CONTROL_DT
        pull_world = np.zeros(3)
        if leash is not None:
            leash.t = t
            pull_world, _ = leash.external(sim)
        reading = sim.reading()
        if guidance is not None:
            # M acts on the estimate of the previous tick: commands come only from the robot itself
            cmd = guidance(estimate[:2], reading.gyro[2])
        out = runtime.step(reading, cmd)
        estimate = out.force
        rot = sim.rot
        row = {
            "t": t,
            "pos": sim.data.qpos[:3].copy(),
            "yaw": float(yaw(rot[None])[0]),
            "velocity": sim.base_velocity(),
            "yaw_rate": float(sim.data.qvel[5]),
            "command": cmd.copy(),
            "force_true": rot.T @ (pull_world + weight) + pushed,
            "force_est": out.force,
            "velocity_est": out.velocity,
            "handle": leash.path.handle(t, leash.origin) if leash is not None else np.full(3, np.nan),
        }
        for key, value in row.items():
            log.setdefault(key, []).append(value)
        if on_tick is not None:
            on_tick(sim, row)
        sim.tick(out.q_des, external)
        if sim.overturned():
            fell = True
            break
    result = {k: np.asarray(v) for k, v in log.items()}
    result["fell"] = np.array(fell)
    return result
