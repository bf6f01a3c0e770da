"""Go1 low-level adapter: phases and trips without I/O, and the SDK over loopback only."""

import socket

import numpy as np
import pytest

from forceloco.deploy.contract import deploy_layout
from forceloco.deploy.go1_adapter import (
    POLICY_EVERY,
    POS_STOP,
    AdapterConfig,
    LowLevelController,
    LowReading,
)
from forceloco.deploy.runtime import Runtime
from forceloco.env.config import CommandConfig
from forceloco.interaction.leash import trained_limits
from forceloco.robot import go1

LEVEL = np.array([1.0, 0.0, 0.0, 0.0])

LIMITS = trained_limits(CommandConfig())  # the shipped training ranges


class ConstantBackend:
    """Returns action 1 everywhere (q_des = q_nominal + 0.2) and counts its calls."""

    def __init__(self):
        self.calls = 0
        self.action = 1.0

    def __call__(self, obs, history):
        self.calls += 1
        zeros = np.zeros((1, 3), np.float32)
        return [np.full((1, 12), self.action, np.float32), zeros, zeros]


def make(**cfg):
    backend = ConstantBackend()
    rt = Runtime(backend, deploy_layout("ours", True, "", "", LIMITS))
    config = AdapterConfig(soft_start_s=0.02, connect_timeout_s=0.01, **cfg)  # 10-tick ramp, 5-tick wait
    return LowLevelController(rt, lambda t: np.zeros(3), config), backend


def state(tick: int, q=None, quat=LEVEL, gyro=None) -> LowReading:
    q = np.zeros(12) if q is None else q
    gyro = np.zeros(3) if gyro is None else gyro
    return LowReading(joint_pos=q, joint_vel=np.zeros(12), quaternion=quat, gyro=gyro, tick=tick)


def test_waits_passively_then_soft_starts_then_runs_the_policy_at_50_hz():
    ctl, backend = make()
    empty = LowReading(np.zeros(12), np.zeros(12), np.zeros(4), np.zeros(3), tick=0)
    out = ctl(empty)
    assert ctl.phase == "waiting" and np.all(out.kp == 0) and np.all(out.q == POS_STOP)
    start = np.full(12, 0.3)
    targets = [ctl(state(k + 1, start)) for k in range(10)]
    np.testing.assert_allclose(targets[4].q, 0.5 * start + 0.5 * go1.Q_NOMINAL)  # halfway at tick 5
    np.testing.assert_allclose(targets[-1].q, go1.Q_NOMINAL)
    assert ctl.phase == "policy" and np.all(targets[-1].kp == 30.0) and np.all(targets[-1].kd == 1.0)
    policy = [ctl(state(100 + k, go1.Q_NOMINAL)) for k in range(3 * POLICY_EVERY)]
    assert backend.calls == 3  # every 10th low-level tick
    np.testing.assert_allclose(policy[1].q, go1.Q_NOMINAL + 0.2)  # held between policy ticks


def test_no_state_at_all_trips_after_the_connect_timeout():
    ctl, _ = make()
    empty = LowReading(np.zeros(12), np.zeros(12), np.zeros(4), np.zeros(3), tick=0)
    for _ in range(6):
        ctl(empty)
    assert ctl.phase == "damping" and "no LowState" in ctl.trip_reason


@pytest.mark.parametrize(
    ("bad", "reason"),
    [
        ({"quat": np.array([np.cos(0.45), np.sin(0.45), 0.0, 0.0])}, "tilt 52°"),  # 51.6° roll
        ({"gyro": np.array([np.nan, 0.0, 0.0])}, "non-finite gyro"),
        ({"q": np.full(12, np.inf)}, "non-finite joint_pos"),
    ],
)
def test_trips_latch_a_damping_stop(bad, reason):
    ctl, _ = make()
    for k in range(15):
        ctl(state(k + 1, go1.Q_NOMINAL))
    out = ctl(
        state(
            50,
            bad.get("q", go1.Q_NOMINAL),
            bad.get("quat", LEVEL),
            bad.get("gyro", np.zeros(3)),
        )
    )
    assert ctl.phase == "damping" and ctl.trip_reason.startswith(reason)
    assert np.all(out.kp == 0.0) and np.all(out.kd == 3.0)
    assert ctl.phase == "damping" and np.all(ctl(state(51, go1.Q_NOMINAL)).kp == 0.0)  # latched


def test_small_tilt_does_not_trip_but_a_stale_state_does():
    ctl, _ = make()
    tilted = np.array([np.cos(0.35), np.sin(0.35), 0.0, 0.0])  # 40° roll
    for k in range(15):
        ctl(state(k + 1, go1.Q_NOMINAL, tilted))
    assert ctl.phase == "policy"
    for _ in range(4):
        ctl(state(99, go1.Q_NOMINAL))  # the same LowState tick over and over
    assert ctl.phase == "policy"  # 3 repeats are allowed
    ctl(state(99, go1.Q_NOMINAL))
    assert ctl.phase == "damping" and "older than 3 ticks" in ctl.trip_reason


def _loopback_adapter(dry_run: bool):
    pytest.importorskip("unitree_legged_sdk")
    from forceloco.deploy.go1_adapter import Go1Adapter

    robot = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    robot.bind(("127.0.0.1", 0))
    robot.settimeout(0.2)
    rt = Runtime(ConstantBackend(), deploy_layout("ours", True, "", "", LIMITS))
    config = AdapterConfig(
        robot_ip="127.0.0.1",
        robot_port=robot.getsockname()[1],
        local_port=0,
        dry_run=dry_run,
        connect_timeout_s=0.01,
        stop_s=0.02,  # a 10-tick damping stop ends every run
    )
    return Go1Adapter(rt, lambda t: np.zeros(3), config), robot


def _received(robot: socket.socket) -> list[bytes]:
    packets = []
    try:
        while True:
            packets.append(robot.recv(4096))
    except TimeoutError:
        return packets


def test_sdk_over_loopback_sends_damping_when_no_robot_answers():
    adapter, robot = _loopback_adapter(dry_run=False)
    reason = adapter.run(0.04)  # 20 ticks at 500 Hz, then the 10-tick damping stop
    packets = _received(robot)
    assert "no LowState" in reason and adapter.controller.phase == "damping"
    assert len(packets) == adapter.sent == 30 and len({len(p) for p in packets}) == 1
    assert all(adapter.cmd.motorCmd[i].Kp == 0.0 for i in range(12))


def test_sdk_dry_run_sends_nothing():
    adapter, robot = _loopback_adapter(dry_run=True)
    adapter.run(0.02)
    assert adapter.sent == 0 and _received(robot) == []


def test_a_non_finite_policy_output_trips_instead_of_commanding():
    ctl, backend = make()
    for k in range(12):
        ctl(state(k + 1, go1.Q_NOMINAL))
    backend.action = np.nan
    calls = backend.calls
    while backend.calls == calls:  # up to the next policy tick
        out = ctl(state(20 + ctl.ticks, go1.Q_NOMINAL))
    assert ctl.phase == "damping" and "non-finite action" in ctl.trip_reason and np.all(out.kp == 0)


def _scripted_adapter(monkeypatch, backend=None, **cfg):
    """A loopback adapter (real SDK objects) whose LowState is a level robot at q_nominal with a
    tick counter that advances every read; records (phase, kp) of every tick."""
    pytest.importorskip("unitree_legged_sdk")
    import forceloco.deploy.go1_adapter as go1_adapter

    counter = iter(range(1, 10**9))
    monkeypatch.setattr(go1_adapter, "low_reading", lambda s: state(next(counter), go1.Q_NOMINAL))
    adapter, _robot = _loopback_adapter(dry_run=False)
    adapter.cfg = adapter.controller.cfg = AdapterConfig(
        **{**adapter.cfg.__dict__, "soft_start_s": 0.02, **cfg}
    )
    if backend is not None:
        adapter.controller.runtime.backend = backend
    log = []
    adapter.on_command = lambda tick, phase, targets: log.append((phase, float(targets.kp.max())))
    return adapter, log


STOP_TICKS = 10  # stop_s 0.02 s at 500 Hz


def _ends_with_damping(log):
    assert [p for p, _ in log[-STOP_TICKS:]] == ["damping"] * STOP_TICKS
    assert all(kp == 0.0 for _, kp in log[-STOP_TICKS:])
    assert any(p == "policy" for p, _ in log)  # it did walk before


def test_a_normal_end_sends_the_damping_stop(monkeypatch):
    adapter, log = _scripted_adapter(monkeypatch)
    assert adapter.run(0.1) is None
    _ends_with_damping(log)


def test_an_exception_still_sends_the_damping_stop(monkeypatch):
    class Broken(ConstantBackend):
        def __call__(self, obs, history):
            if self.calls >= 2:
                raise RuntimeError("inference crashed")
            return super().__call__(obs, history)

    adapter, log = _scripted_adapter(monkeypatch, backend=Broken())
    with pytest.raises(RuntimeError, match="inference crashed"):
        adapter.run(0.5)
    _ends_with_damping(log)


@pytest.mark.parametrize("inherited", [None, "SIG_IGN"])
@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_sigint_and_sigterm_send_the_damping_stop(monkeypatch, signum, inherited):
    """Also when the process started with the signal ignored (`inherited` SIG_IGN), as a
    background job of a shell without job control (`nohup cmd &`, scripts) starts: Python then
    leaves SIGINT ignored."""
    import os
    import signal

    sig = getattr(signal, signum)
    before = signal.signal(sig, signal.SIG_IGN) if inherited else signal.getsignal(sig)
    adapter, log = _scripted_adapter(monkeypatch)
    record = adapter.on_command

    def signalled_mid_run(tick, phase, targets):  # the signal arrives mid-run at the 50th tick,
        record(tick, phase, targets)  # on a slow box as on a fast one
        if tick == 50:
            os.kill(os.getpid(), sig)

    adapter.on_command = signalled_mid_run
    try:
        with pytest.raises(KeyboardInterrupt):
            adapter.run(5.0)
        assert signal.getsignal(sig) == (signal.SIG_IGN if inherited else before)  # restored
    finally:
        signal.signal(sig, before)
    _ends_with_damping(log)
    assert len(log) < 5.0 / 0.002  # it stopped early


def test_a_tick_counter_that_jumps_trips():
    ctl, _ = make()
    for k in range(12):
        ctl(state(k + 1, go1.Q_NOMINAL))
    ctl(state(5, go1.Q_NOMINAL))  # backwards
    assert ctl.phase == "damping" and "tick jumped from 12 to 5" in ctl.trip_reason
    ctl, _ = make()
    for k in range(12):
        ctl(state(k + 1, go1.Q_NOMINAL))
    ctl(state(10_000, go1.Q_NOMINAL))  # far forward
    assert "tick jumped" in ctl.trip_reason


def test_a_stall_of_the_loop_does_not_trip_the_stale_check(monkeypatch):
    """A 50 ms stall used to be followed by a burst of catch-up ticks reading one LowState."""
    import time

    pytest.importorskip("unitree_legged_sdk")
    import forceloco.deploy.go1_adapter as go1_adapter

    start = time.perf_counter()
    # the robot streams at 500 Hz whatever our loop does: the tick follows wall time
    monkeypatch.setattr(
        go1_adapter,
        "low_reading",
        lambda s: state(1 + int((time.perf_counter() - start) / 0.002), go1.Q_NOMINAL),
    )
    adapter, _ = _loopback_adapter(dry_run=True)
    adapter.cfg = adapter.controller.cfg = AdapterConfig(**{**adapter.cfg.__dict__, "soft_start_s": 0.02})
    tick = adapter.tick
    calls = {"n": 0}

    def stalling_tick():
        calls["n"] += 1
        if calls["n"] == 40:
            time.sleep(0.05)
        return tick()

    adapter.tick = stalling_tick
    assert adapter.run(0.3) is None, adapter.controller.trip_reason


def test_runtime_limits_commands_and_joint_targets():
    backend = ConstantBackend()
    rt = Runtime(backend, deploy_layout("ours", True, "", "", LIMITS))
    reading = state(1, go1.Q_NOMINAL).reading()
    out = rt.step(reading, np.array([50.0, 0.0, 0.0]))
    assert rt.observe(reading, np.array([50.0, 0.0, 0.0]))[-3] == 50.0  # observe alone does not clip
    assert rt.history.buffer[0, 42] == pytest.approx(LIMITS[0])  # the policy saw the clipped command
    backend.action = 1e4  # q_des far outside the joint ranges
    out = rt.step(reading, np.zeros(3))
    assert np.all(out.q_des <= go1.JOINT_UPPER) and np.all(out.q_des >= go1.JOINT_LOWER)
    from forceloco.deploy.runtime import MAX_TARGET_STEP, InputError

    assert np.abs(out.q_des - (go1.Q_NOMINAL + 0.2)).max() <= MAX_TARGET_STEP + 1e-12
    with pytest.raises(InputError, match="gravity must be a unit vector"):
        rt.step(
            type(reading)(reading.joint_pos, reading.joint_vel, reading.gyro, gravity=np.zeros(3)),
            np.zeros(3),
        )
