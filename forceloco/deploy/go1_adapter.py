"""Unitree Go1 low-level adapter on PyPI's `unitree-legged-sdk` 3.8 (extra: forceloco[go1]).

A 500 Hz loop receives LowState, checks it, and sends LowCmd position targets with Kp 30 /
Kd 1 through the SDK's PositionLimit and PowerProtect. Phases: passive damping until the
first LowState arrives (tripping after 1 s without one); a soft start from the measured pose
to q_nominal; then the runtime runs every 10th tick (50 Hz) and its targets are held in
between. Any trip (tilt > 45°, a non-finite reading, a state older than 3 ticks, a tick counter
that jumps) latches a damping stop (Kp 0, Kd 3). Every run ends with `stop_s` of damping
packets, whether it ends normally, by an exception, SIGINT or SIGTERM. The runtime clips
commands to the model's trained ranges and joint targets to the Go1's joint ranges and rate.
Dry-run (the default) never sends a packet.
The SDK's joint order (FR_0 … RL_2) is forceloco's canonical order: no remapping.
"""

from __future__ import annotations

import csv
import signal
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from forceloco.deploy.runtime import InputError, Reading, Runtime, reading_gravity
from forceloco.errors import ForcelocoError
from forceloco.robot import go1
from forceloco.signals import stop_signals_handled

LOWLEVEL = 0xFF
ROBOT_IP = "192.168.123.10"
ROBOT_PORT = 8007
LOCAL_PORT = 8090
LOW_DT = 0.002  # s, 500 Hz
POLICY_EVERY = round(go1.CONTROL_DT / LOW_DT)  # low-level ticks per policy tick
SERVO_MODE = 0x0A
POS_STOP = 2.146e9  # the SDK's "no position target" value (PosStopF)
VEL_STOP = 16000.0  # its "no velocity target" value (VelStopF)
INSTALL_HINT = "pip install 'forceloco[go1]'  (unitree-legged-sdk 3.8, cp311 x86_64)"


@dataclass(frozen=True)
class AdapterConfig:
    robot_ip: str = ROBOT_IP
    robot_port: int = ROBOT_PORT
    local_port: int = LOCAL_PORT
    kp: float = go1.KP  # N·m/rad
    kd: float = go1.KD  # N·m·s/rad
    damping_kd: float = 3.0  # N·m·s/rad in the damping stop
    power_level: int = 1  # PowerProtect factor, 1 (strictest) … 10
    soft_start_s: float = 2.0
    tilt_limit_deg: float = 45.0
    stale_ticks: int = 3
    max_tick_jump: int = 100  # LowState ticks between two readings beyond this trip
    stop_s: float = 1.0  # damping sent at the end of every run, s
    connect_timeout_s: float = 1.0  # waiting for the first LowState
    dry_run: bool = True


@dataclass(frozen=True)
class LowReading:
    """One LowState in numpy: canonical joint order, quaternion wxyz, gyro rad/s base frame."""

    joint_pos: np.ndarray
    joint_vel: np.ndarray
    quaternion: np.ndarray
    gyro: np.ndarray
    tick: int

    def reading(self) -> Reading:
        """The runtime's view of this state."""
        return Reading(self.joint_pos, self.joint_vel, self.gyro, quaternion=self.quaternion)


@dataclass(frozen=True)
class MotorTargets:
    q: np.ndarray
    dq: np.ndarray
    kp: np.ndarray
    kd: np.ndarray


class LowLevelController:
    """The adapter's logic without I/O: one call per 500 Hz tick, reading → motor targets."""

    def __init__(self, runtime: Runtime, command: Callable[[float], np.ndarray], config: AdapterConfig):
        self.runtime, self.command, self.cfg = runtime, command, config
        self.phase = "waiting"
        self.trip_reason: str | None = None
        self.ticks = 0
        self._q_start: np.ndarray | None = None
        self._q_des = go1.Q_NOMINAL.copy()
        self._last_tick: int | None = None
        self._same_tick = 0

    def check(self, r: LowReading) -> str | None:
        """Why this reading must stop the robot, or None."""
        for name in ("joint_pos", "joint_vel", "quaternion", "gyro"):
            if not np.isfinite(getattr(r, name)).all():
                return f"non-finite {name}"
        if self._last_tick is not None and not 0 <= r.tick - self._last_tick <= self.cfg.max_tick_jump:
            return f"LowState tick jumped from {self._last_tick} to {r.tick}"
        self._same_tick = self._same_tick + 1 if r.tick == self._last_tick else 0
        self._last_tick = r.tick
        if self._same_tick > self.cfg.stale_ticks:
            return f"state older than {self.cfg.stale_ticks} ticks (no new LowState)"
        try:
            g = reading_gravity(r.reading())
        except InputError as err:
            return f"invalid IMU reading: {err}"
        tilt = np.degrees(np.arccos(np.clip(-g[2], -1.0, 1.0)))
        if tilt > self.cfg.tilt_limit_deg:
            return f"tilt {tilt:.0f}° > {self.cfg.tilt_limit_deg:.0f}°"
        return None

    def trip(self, reason: str) -> None:
        """Latch the damping stop (the first reason is kept)."""
        if self.phase != "damping":
            self.phase, self.trip_reason = "damping", reason

    def finish(self) -> None:
        """End of a run: damping from now on (a trip's reason, if any, is kept)."""
        self.phase = "damping"

    def damping(self) -> MotorTargets:
        n = go1.NUM_JOINTS
        return MotorTargets(
            np.full(n, POS_STOP), np.full(n, VEL_STOP), np.zeros(n), np.full(n, self.cfg.damping_kd)
        )

    def __call__(self, r: LowReading) -> MotorTargets:
        targets = self._targets(r)
        self.ticks += 1
        return targets

    def _targets(self, r: LowReading) -> MotorTargets:
        if self.phase == "waiting":
            # no LowState yet (the SDK's empty state has tick 0 and a zero quaternion): stay passive
            if r.tick == 0 and not np.any(r.quaternion):
                if (self.ticks + 1) * LOW_DT > self.cfg.connect_timeout_s:
                    self.trip(f"no LowState received within {self.cfg.connect_timeout_s:g} s")
                return self.damping()
            self.phase = "soft_start"
            self._start_tick = self.ticks
        if self.phase != "damping":  # a trip is latched: no more checks
            reason = self.check(r)
            if reason is not None:
                self.trip(reason)
        if self.phase == "damping":
            return self.damping()
        if self.phase == "soft_start":
            if self._q_start is None:
                self._q_start = r.joint_pos.copy()
            ramp = round(self.cfg.soft_start_s / LOW_DT)
            w = min(1.0, (self.ticks - self._start_tick + 1) / ramp)
            self._q_des = (1 - w) * self._q_start + w * go1.Q_NOMINAL
            if w >= 1.0:
                self.phase = "policy"
                self._policy_start = self.ticks + 1
                self.runtime.reset()
        elif (self.ticks - self._policy_start) % POLICY_EVERY == 0:
            t = (self.ticks - self._policy_start) * LOW_DT
            try:
                self._q_des = self.runtime.step(r.reading(), self.command(t)).q_des
            except InputError as err:
                self.trip(f"runtime refused the tick: {err}")
                return self.damping()
        n = go1.NUM_JOINTS
        return MotorTargets(self._q_des.copy(), np.zeros(n), np.full(n, self.cfg.kp), np.full(n, self.cfg.kd))


class CommandLog:
    """`on_command` recorder of the adapter: one row per tick (tick, phase, the 12 q targets)."""

    def __init__(self) -> None:
        self.rows: list[list] = []

    def __call__(self, tick: int, phase: str, targets: MotorTargets) -> None:
        self.rows.append([tick, phase, *np.round(targets.q, 5)])

    def write(self, path: Path) -> Path:
        with Path(path).open("w", newline="") as f:
            csv.writer(f).writerows(
                [["tick", "phase", *[f"q_{i}" for i in range(go1.NUM_JOINTS)]], *self.rows]
            )
        return Path(path)


class SDKMissingError(ForcelocoError, ImportError):
    """unitree-legged-sdk is not installed."""


def _sdk() -> Any:
    try:
        from unitree_legged_sdk import robot_interface
    except ImportError as err:
        raise SDKMissingError(f"the Go1 adapter needs the Unitree SDK: {INSTALL_HINT}") from err
    return robot_interface


def low_reading(state: Any) -> LowReading:
    """Copy an SDK LowState into numpy."""
    motors = state.motorState
    return LowReading(
        joint_pos=np.array([motors[i].q for i in range(go1.NUM_JOINTS)]),
        joint_vel=np.array([motors[i].dq for i in range(go1.NUM_JOINTS)]),
        quaternion=np.array(state.imu.quaternion, dtype=float),
        gyro=np.array(state.imu.gyroscope, dtype=float),
        tick=int(state.tick),
    )


class Go1Adapter:
    """The SDK side: UDP to the robot, safety layers, pacing. `run(seconds)` blocks."""

    def __init__(
        self,
        runtime: Runtime,
        command: Callable[[float], np.ndarray],
        config: AdapterConfig | None = None,
        on_command: Callable[[int, str, MotorTargets], None] | None = None,
    ):
        self.cfg = config if config is not None else AdapterConfig()
        self.sdk = sdk = _sdk()
        self.controller = LowLevelController(runtime, command, self.cfg)
        self.udp = sdk.UDP(LOWLEVEL, self.cfg.local_port, self.cfg.robot_ip, self.cfg.robot_port)
        self.safe = sdk.Safety(sdk.LeggedType.Go1)
        self.cmd, self.state = sdk.LowCmd(), sdk.LowState()
        self.udp.InitCmdData(self.cmd)
        self.on_command = on_command
        self.sent = 0

    def tick(self) -> MotorTargets:
        """One 500 Hz tick: receive, decide, protect, send (unless dry-run)."""
        self.udp.Recv()
        self.udp.GetRecv(self.state)
        targets = self.controller(low_reading(self.state))
        for i in range(go1.NUM_JOINTS):
            m = self.cmd.motorCmd[i]
            m.mode, m.q, m.dq, m.tau = SERVO_MODE, float(targets.q[i]), float(targets.dq[i]), 0.0
            m.Kp, m.Kd = float(targets.kp[i]), float(targets.kd[i])
        if self.controller.phase in ("soft_start", "policy"):
            self.safe.PositionLimit(self.cmd)
            self.safe.PowerProtect(self.cmd, self.state, self.cfg.power_level)
        self.udp.SetSend(self.cmd)
        if not self.cfg.dry_run:
            self.udp.Send()
            self.sent += 1
        if self.on_command is not None:
            self.on_command(self.controller.ticks, self.controller.phase, targets)
        return targets

    def _loop(self, ticks: int) -> None:
        """`ticks` ticks at 500 Hz. After a stall the loop resynchronizes instead of bursting
        through the missed ticks (which would read one LowState many times)."""
        next_time = time.perf_counter()
        for _ in range(ticks):
            self.tick()
            next_time += LOW_DT
            now = time.perf_counter()
            if now > next_time + LOW_DT:  # behind by more than a tick: drop the missed ones
                next_time = now
            time.sleep(max(0.0, next_time - now))

    def run(self, seconds: float) -> str | None:
        """Tick at 500 Hz for `seconds`, then send `stop_s` of damping; the damping stop is
        sent whatever ends the run (SIGINT and SIGTERM raise KeyboardInterrupt once it is
        sent). Returns the trip reason, if any."""
        # SIGINT's handler is set here, not assumed: a process started as a background job
        # (`nohup forceloco deploy … &`) inherits SIGINT ignored, and Python keeps it so
        with stop_signals_handled(_raise_interrupt):
            try:
                self._loop(round(seconds / LOW_DT))
            finally:
                # a second Ctrl-C must not cut the damping stop short
                with stop_signals_handled(signal.SIG_IGN):
                    self.controller.finish()
                    self._loop(round(self.cfg.stop_s / LOW_DT))
        return self.controller.trip_reason


def drive(
    runtime: Runtime,
    command: Sequence[float] | None,
    seconds: float,
    cfg: AdapterConfig,
    log: Path | None = None,
) -> str | None:
    """`forceloco deploy` without --sim: hold a fixed command (v_x, v_y, ω_z; None: stand) on
    the Go1 for `seconds` s, print a summary, write the command log (also for a run cut
    short); the trip reason, or None after a normal end."""
    fixed = np.zeros(3) if command is None else np.asarray(command, dtype=float)
    commands = CommandLog()
    adapter = Go1Adapter(runtime, lambda t: fixed, cfg, on_command=commands)
    try:
        reason = adapter.run(seconds)
    finally:  # the damping stop was sent either way
        if log is not None:
            print(f"wrote {commands.write(log)}")
    print(
        f"{'dry-run' if cfg.dry_run else 'live'}: {adapter.controller.ticks} ticks, {adapter.sent} packets "
        f"sent, final phase {adapter.controller.phase}" + (f" (tripped: {reason})" if reason else "")
    )
    return reason


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(signal.Signals(signum).name)
