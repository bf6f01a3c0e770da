"""The batched Go1 force-estimation environment: N robots, one `step` for all of them.

Physics lives behind `PhysicsBackend`; this module only wires the terms (observations,
rewards, disturbances, commands, terminations) together with array code, no loop over envs.
"""

from __future__ import annotations

import numpy as np

from forceloco.env.commands import CommandCurriculum, reverse_some, sample_commands
from forceloco.env.config import EnvConfig
from forceloco.env.disturbances import Schedule, sample_force, sample_friction, sample_push
from forceloco.env.observations import History, add_noise, noise_half_widths, policy_obs
from forceloco.env.randomization import menagerie_envs, randomize
from forceloco.env.rewards import RewardContext, RewardFunction, tracking_lin_vel
from forceloco.env.rng import EnvRandom
from forceloco.env.snapshot import Snapshot
from forceloco.env.spatial import (
    projected_gravity,
    quat_to_rotmat,
    rotate_xy,
    to_base,
    to_world,
    yaw,
    yaw_quat,
)
from forceloco.env.state import EnvState
from forceloco.env.terminations import fallen, overturned, timed_out
from forceloco.errors import UsageError
from forceloco.robot import go1
from forceloco.robot.model import nominal_foot_xy
from forceloco.sim.backend import PhysicsBackend, make_backend

Obs = dict[str, np.ndarray]


def _finite(name: str, value) -> np.ndarray:
    value = np.asarray(value, dtype=float)
    if not np.isfinite(value).all():
        raise UsageError(f"{name} must be finite, got {value}")
    return value


ACTION_CLIP = 100.0  # |a| bound, legged_gym's clip_actions


class Go1Env:
    """N Go1 robots under sustained base forces. Observations (float32):

    - ``policy`` (N, 45): o_t, noisy in training;  ``history`` (N, 450): h_t, newest first;
    - ``critic`` (N, 51): noise-free s_t = [o_t; v_t; ξ_t];
    - ``targets`` (N, 6): y = [v_t (m/s); ξ_t (N)], base frame, true values (also the Oracle's).
    """

    def __init__(
        self,
        num_envs: int,
        seed: int = 0,
        config: EnvConfig | None = None,
        backend: PhysicsBackend | None = None,
        robot_keys: np.ndarray | None = None,
    ):
        if num_envs < 1:
            raise UsageError(f"num_envs must be at least 1, got {num_envs}")
        self.cfg = config if config is not None else EnvConfig()
        self.num_envs = n = num_envs
        # per-env random streams: env i draws from (seed, robot_keys[i]) only, so a robot's
        # randomness does not depend on the batch around it (sweeps share keys across conditions)
        keys = np.arange(n) if robot_keys is None else np.asarray(robot_keys)
        if keys.shape != (n,):
            raise UsageError(f"robot_keys must have shape ({n},), got {keys.shape}")
        self.random = EnvRandom(seed, keys)
        self.backend = (
            backend
            if backend is not None
            else make_backend(self.cfg.backend, n, self.cfg.nthread, self.cfg.device, self.cfg.friction_cone)
        )
        self.dt = go1.CONTROL_DT
        self.max_steps = round(self.cfg.episode_s / self.dt)
        cmd, dist = self.cfg.commands, self.cfg.disturbances
        context = RewardContext.build(
            self.cfg.reward_params, nominal_foot_xy(self.backend.model), cmd.zero_threshold
        )
        self.rewards = RewardFunction(self.cfg.rewards, context, self.dt)
        self.curriculum = CommandCurriculum(cmd, self.max_steps)
        self._noise = noise_half_widths(self.cfg.noise)
        self._all = np.arange(n)
        stagger = self.cfg.stagger_start
        rng = self.random.for_ids(self._all)
        self._command_timer = Schedule(n, cmd.resample_s / self.dt, rng, stagger)
        force_period = dist.force_resample_s / self.dt if dist.forces else np.inf
        self._force_timer = Schedule(n, force_period, rng, stagger)
        push_period = dist.push_interval_s / self.dt if dist.pushes else np.inf
        self._push_timer = Schedule(n, push_period, rng, stagger)
        self.backend.use_menagerie_feet(menagerie_envs(rng, n, self.cfg.randomization))

        self.state = EnvState.zeros(n, list(self.rewards.weights))
        self.history = History(n)
        self.diverged_total = 0
        self._obs: Obs | None = None

    # ------------------------------------------------------------------ public API
    def reset(self) -> Obs:
        """Reset every env; return the first observations."""
        self._reset_envs(self._all)
        if self.cfg.stagger_start:
            rng = self.random.for_ids(self._all)
            self.state.episode_step[:] = rng.integers(0, self.max_steps, size=self.num_envs)
        self._obs = self._observe(np.ones(self.num_envs, dtype=bool))
        return self._obs

    def step(self, actions: np.ndarray) -> tuple[Obs, np.ndarray, np.ndarray, dict]:
        """Apply actions (N, 12); return (obs, reward (N,), done (N,), info).

        ``info`` holds ``time_outs`` (N,) bool, ``terminated`` (N,) bool, ``diverged`` (count
        this step), ``episode`` (per-term sums and lengths of the episodes that just ended)
        and ``curriculum`` (planar command range scale). Done envs are already reset.
        """
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        actions = self._check_actions(actions)
        self.state.last_actions[:] = self.state.actions
        self.state.actions[:] = actions
        q_target = go1.Q_NOMINAL + go1.ACTION_SCALE * actions
        # the base turns little within 0.02 s: hold the world-frame force over the 4 substeps
        rot = quat_to_rotmat(self.backend.qpos[:, 3:7])
        diverged = self.backend.step(q_target, to_world(rot, self.state.force_base))
        self.state.episode_step += 1

        snap = self._snapshot(*self._advance_air_time())
        reward, terms = self.rewards(snap)
        for name, value in terms.items():
            self.state.episode_sums[name] += value
        # the curriculum reads the unweighted term, whatever its weight in the reward
        self.state.tracking_sum += tracking_lin_vel(snap, self.rewards.context)
        base_force = self.backend.body_contact_force(self.backend.index.termination_bodies)
        terminated = (
            fallen(base_force, self.cfg.fall_contact_force)
            | overturned(snap.gravity, self.cfg.tilt_limit)
            | diverged
        )
        time_outs = timed_out(self.state.episode_step, self.max_steps) & ~terminated
        done = terminated | time_outs
        reward = np.where(diverged, 0.0, np.nan_to_num(reward))
        self.state.last_joint_vel[:] = snap.joint_vel

        self._run_schedules(~done)
        ids = np.flatnonzero(done)
        info = {
            "time_outs": time_outs,
            "terminated": terminated,
            "diverged": int(diverged.sum()),
            "episode": self._finish_episodes(ids),
        }
        self.diverged_total += info["diverged"]
        self._reset_envs(ids)
        self.curriculum.tick()
        info["curriculum"] = self.curriculum.scale
        self._obs = self._observe(done)
        return self._obs, reward.astype(np.float32), done, info

    def state_dict(self) -> dict:
        """Everything the next step depends on: per-env arrays, schedules, history, last
        observation, curriculum, random streams and the physics state (copies). The last
        observation's ``history`` is the history buffer itself, so it is stored once."""
        if self._obs is None:
            raise RuntimeError("call reset() before state_dict()")
        return {
            "num_envs": self.num_envs,
            **self.state.state_dict(),
            "timers": {name: t.state_dict() for name, t in self._timers().items()},
            "history": self.history.buffer.copy(),
            "observation": {name: v.copy() for name, v in self._obs.items() if name != "history"},
            "curriculum": self.curriculum.state_dict(),
            "random": self.random.state(),
            "backend": self.backend.state_dict(),
        }

    def load_state_dict(self, state: dict) -> Obs:
        """Continue from `state_dict()` of an env with the same config and size; returns the
        observation the next action is chosen from."""
        if state["num_envs"] != self.num_envs:
            raise UsageError(f"the saved env state has {state['num_envs']} envs, this env {self.num_envs}")
        self.state.load_state_dict(state)
        for name, timer in self._timers().items():
            timer.load_state_dict(state["timers"][name])
        self.history.buffer = state["history"].copy()
        # states written before the history was stored once also hold an equal copy under "observation"
        self._obs = {name: v.copy() for name, v in state["observation"].items() if name != "history"}
        self._obs["history"] = self.history.buffer
        self.curriculum.load_state_dict(state["curriculum"])
        self.random.set_state(state["random"])
        self.backend.load_state_dict(state["backend"])
        return self._obs

    def _timers(self) -> dict[str, Schedule]:
        return {"command": self._command_timer, "force": self._force_timer, "push": self._push_timer}

    def set_force(self, force_base: np.ndarray, ids: np.ndarray | None = None) -> None:
        """Pin the external force (base frame, N), (3,) or (len(ids), 3); stops resampling."""
        ids = self._ids(ids)
        self.state.force_base[ids] = _finite("force_base", force_base)
        self.state.force_pinned[ids] = True

    def release_force(self, ids: np.ndarray | None = None) -> None:
        """Let the pinned envs' forces follow the random schedule again."""
        self.state.force_pinned[self._ids(ids)] = False

    def set_command(self, command: np.ndarray, ids: np.ndarray | None = None) -> None:
        """Pin the velocity command (v_x, v_y m/s, ω_z rad/s), (3,) or (len(ids), 3)."""
        ids = self._ids(ids)
        self.state.command[ids] = _finite("command", command)
        self.state.command_pinned[ids] = True

    def release_command(self, ids: np.ndarray | None = None) -> None:
        self.state.command_pinned[self._ids(ids)] = False

    def set_friction(self, mu: float | np.ndarray, ids: np.ndarray | None = None) -> None:
        """Pin the friction coefficient of feet and floor per env; kept across resets."""
        ids = self._ids(ids)
        mu = np.broadcast_to(np.asarray(mu, dtype=float), ids.shape)
        if not np.all(mu > 0.0) or not np.isfinite(mu).all():
            raise UsageError(f"friction must be a positive, finite coefficient, got {mu}")
        self.backend.set_friction(ids, mu)
        self.state.friction_pinned[ids] = True

    def set_push_interval(self, seconds: float | np.ndarray, ids: np.ndarray | None = None) -> None:
        """Push period per env, s (np.inf disables pushes); restarts the countdown."""
        ids = self._ids(ids)
        seconds = np.asarray(seconds, dtype=float)
        if np.isnan(seconds).any() or (seconds <= 0.0).any():
            raise UsageError(f"push interval must be > 0 s (np.inf disables pushes), got {seconds}")
        self._push_timer.set_period(ids, seconds / self.dt)

    def applied_force(self) -> np.ndarray:
        """The external force now applied, (N, 3), N, base frame (the label ξ_t)."""
        return self.state.force_base.copy()

    def foot_contact_forces(self) -> np.ndarray:
        """Floor contact force on each foot, (N, 4, 3), N, world frame."""
        return self.backend.foot_contact_force().copy()

    def total_contact_force(self) -> np.ndarray:
        """Sum of all floor contact forces on the robot (feet and any other body), (N, 3), N, world."""
        bodies = np.arange(1, self.backend.model.nbody)
        return self.backend.body_contact_force(bodies).sum(axis=1)

    @property
    def observation(self) -> Obs:
        if self._obs is None:
            raise RuntimeError("call reset() first")
        return self._obs

    # ------------------------------------------------------------------ internals
    def _ids(self, ids: np.ndarray | None) -> np.ndarray:
        if ids is None:
            return self._all
        ids = np.unique(np.asarray(ids, dtype=np.int64))
        if ids.size and (ids[0] < 0 or ids[-1] >= self.num_envs):
            raise UsageError(f"env ids must lie in [0, {self.num_envs}), got {ids[0]}…{ids[-1]}")
        return ids

    def _check_actions(self, actions: np.ndarray) -> np.ndarray:
        actions = np.asarray(actions)
        expected = (self.num_envs, go1.NUM_JOINTS)
        if actions.shape != expected:
            raise UsageError(f"actions must have shape {expected} (envs, joints), got {actions.shape}")
        if not np.issubdtype(actions.dtype, np.floating):
            raise UsageError(f"actions must be a float array, got dtype {actions.dtype}")
        bad = ~np.isfinite(actions).all(axis=1)
        if bad.any():
            raise UsageError(
                f"actions contain NaN or inf in {bad.sum()} envs (first: env {np.flatnonzero(bad)[0]});"
                " check the policy's outputs"
            )
        # legged_gym's clip_actions: a finite but absurd action (1e300) must not overflow the
        # float32 observation of a_{t−1}; ±100 is far beyond any trained policy's output
        return np.clip(actions.astype(np.float64, copy=False), -ACTION_CLIP, ACTION_CLIP)

    def _base_kinematics(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(rotation (N,3,3), base lin vel, base ang vel, projected gravity), base frame."""
        qpos, qvel = self.backend.qpos, self.backend.qvel
        rot = quat_to_rotmat(qpos[:, 3:7])
        return rot, to_base(rot, qvel[:, :3]), qvel[:, 3:6].copy(), projected_gravity(rot)

    def _advance_air_time(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """legged_gym's air-time bookkeeping for this step: filtered contact, then count and
        clear. Returns (contact, first_contact, touchdown_air_time), each (N, 4)."""
        contact = self.backend.foot_contact_force()[:, :, 2] > self.cfg.reward_params.contact_threshold
        contact_filt = contact | self.state.last_contact
        first_contact = (self.state.air_time > 0.0) & contact_filt
        self.state.air_time += self.dt
        touchdown_air_time = self.state.air_time.copy()
        self.state.air_time *= ~contact_filt
        self.state.last_contact = contact
        return contact, first_contact, touchdown_air_time

    def _snapshot(
        self, contact: np.ndarray, first_contact: np.ndarray, touchdown_air_time: np.ndarray
    ) -> Snapshot:
        """What the reward and termination terms read after this step (no side effects)."""
        b = self.backend
        rot, lin_vel, ang_vel, gravity = self._base_kinematics()
        joint_vel = b.joint_vel()
        foot_rel = b.foot_pos()[:, :, :2] - b.qpos[:, None, :2]
        return Snapshot(
            base_height=b.qpos[:, 2].copy(),
            base_lin_vel=lin_vel,
            base_ang_vel=ang_vel,
            gravity=gravity,
            joint_pos=b.joint_pos(),
            joint_vel=joint_vel,
            joint_acc=(joint_vel - self.state.last_joint_vel) / self.dt,
            torques=b.joint_torque(),
            actions=self.state.actions,
            last_actions=self.state.last_actions,
            command=self.state.command,
            foot_xy=rotate_xy(foot_rel, yaw(rot)),
            foot_vel=b.foot_vel(),
            contact=contact,
            first_contact=first_contact,
            touchdown_air_time=touchdown_air_time,
            collision_force=np.linalg.norm(b.body_contact_force(b.index.collision_bodies), axis=2),
        )

    def _run_schedules(self, alive: np.ndarray) -> None:
        """Resample commands and forces and apply pushes whose time has come."""
        cmd_ids = self._command_timer.due()
        cmd_ids = cmd_ids[alive[cmd_ids] & ~self.state.command_pinned[cmd_ids]]
        if cmd_ids.size:
            rng = self.random.for_ids(cmd_ids)
            new = sample_commands(rng, cmd_ids.size, self.cfg.commands, self.curriculum.scale)
            self.state.command[cmd_ids] = reverse_some(
                rng, self.state.command[cmd_ids], new, self.cfg.commands
            )
        force_ids = self._force_timer.due()
        force_ids = force_ids[alive[force_ids] & ~self.state.force_pinned[force_ids]]
        if force_ids.size:
            self.state.force_base[force_ids] = sample_force(
                self.random.for_ids(force_ids), force_ids.size, self.cfg.disturbances.force_max
            )
        push_ids = self._push_timer.due()
        push_ids = push_ids[alive[push_ids]]
        if push_ids.size:
            self.backend.add_base_velocity(
                push_ids,
                sample_push(self.random.for_ids(push_ids), push_ids.size, self.cfg.disturbances.push_max),
            )

    def _finish_episodes(self, ids: np.ndarray) -> dict:
        """Per-term sums (Δt·w_j·Σ r_j) and lengths (steps) of the episodes ending now."""
        self.curriculum.record(self.state.tracking_sum[ids])
        return {
            "ids": ids,
            "length": self.state.episode_step[ids].copy(),
            "sums": {name: s[ids].copy() for name, s in self.state.episode_sums.items()},
        }

    def _reset_envs(self, ids: np.ndarray) -> None:
        if ids.size == 0:
            return
        n, cfg = ids.size, self.cfg
        qpos = np.tile(self.backend.model.key_qpos[0], (n, 1))
        qpos[:, 2] = cfg.reset_height
        rng = self.random.for_ids(ids)
        qpos[:, 3:7] = yaw_quat(rng.uniform(-np.pi, np.pi, size=n))
        noise = cfg.reset_joint_noise
        qpos[:, self.backend.index.qpos_adr] = go1.Q_NOMINAL + rng.uniform(
            -noise, noise, size=(n, go1.NUM_JOINTS)
        )
        self.backend.reset(ids, qpos, np.zeros((n, self.backend.qvel.shape[1])))

        free = ids[~self.state.friction_pinned[ids]]
        if free.size:
            mu = sample_friction(self.random.for_ids(free), free.size, cfg.disturbances.friction_range)
            self.backend.set_friction(free, mu)
        randomize(self.backend, ids, self.random.for_ids(ids), cfg.randomization)
        free = ids[~self.state.force_pinned[ids]]
        self.state.force_base[free] = (
            sample_force(self.random.for_ids(free), free.size, cfg.disturbances.force_max)
            if cfg.disturbances.forces
            else 0.0
        )
        free = ids[~self.state.command_pinned[ids]]
        self.state.command[free] = sample_commands(
            self.random.for_ids(free), free.size, cfg.commands, self.curriculum.scale
        )
        self._command_timer.restart(ids)
        self._force_timer.restart(ids)

        self.state.reset(ids)

    def _observe(self, reset: np.ndarray) -> Obs:
        _, lin_vel, ang_vel, gravity = self._base_kinematics()
        true_obs = policy_obs(
            ang_vel,
            gravity,
            self.backend.joint_pos(),
            self.backend.joint_vel(),
            self.state.actions,
            self.state.command,
        )
        obs = add_noise(true_obs, self._noise, self.random.for_ids(self._all)).astype(np.float32)
        targets = np.concatenate([lin_vel, self.state.force_base], axis=1).astype(np.float32)
        critic = np.concatenate([true_obs.astype(np.float32), targets], axis=1)
        history = self.history.push(obs, reset)
        return {"policy": obs, "history": history, "critic": critic, "targets": targets}
