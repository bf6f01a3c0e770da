"""The guidance layer around eq. (9), on synthetic force sequences with known answers."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from forceloco.deploy.leash_trial import (
    heading_terms,
    read_csv,
    stop_speed,
    summarize,
    write_csv,
    yaw_sign_changes,
)
from forceloco.interaction.guidance import PAPER, Guidance, GuidanceConfig
from forceloco.interaction.leash import leash_command
from forceloco.interaction.tether import HandlePath

LIMITS = (1.5, 1.0, 1.0)
DT = 0.02
INF3 = (math.inf, math.inf, math.inf)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-80, 80), st.floats(-80, 80), st.floats(-3, 3)), min_size=1, max_size=20))
def test_paper_setting_is_eq7_clipped_tick_by_tick(ticks):
    guidance = Guidance(PAPER, LIMITS, DT)
    for fx, fy, yaw_rate in ticks:  # the robot's own turning plays no part in eq. (9)
        f = np.array([fx, fy])
        np.testing.assert_allclose(guidance(f, yaw_rate), leash_command(f, limits=LIMITS))


def _steady_phase(omega: float, tau: float) -> float:
    """Phase by which a first-order low-pass (per tick α = dt/(τ + dt)) lags a vector turning
    at −ω: arg(α / (1 − (1 − α) e^{iω·dt})), ≈ atan(ωτ)."""
    alpha = DT / (tau + DT)
    return float(np.angle(alpha / (1 - (1 - alpha) * np.exp(1j * omega * DT))))


def test_turning_the_filter_removes_its_lag_on_the_robots_own_turn():
    """A world-fixed 30 N pull seen from a robot turning at ω: in the base frame it rotates at −ω.
    Turned with the whole gyro rate, the filter follows it exactly; unturned, it lags by the
    filter's phase, 0.0997 rad at ω = 0.5 rad/s, τ = 0.2 s."""
    omega, tau = 0.5, 0.2
    cfg = GuidanceConfig(
        filter_tau_s=tau, hysteresis_n=0.0, yaw_deadband_deg=0.0, turn_feedforward_s=0.0, rate_limits=INF3
    )
    assert _steady_phase(omega, tau) == pytest.approx(0.0997, abs=1e-3)
    for highpass, lag in ((math.inf, 0.0), (0.0, _steady_phase(omega, tau))):
        guidance = Guidance(replace(cfg, turn_highpass_s=highpass), (10.0, 10.0, 20.0), DT)
        guidance.force = np.array([30.0, 0.0])  # settled on the pull before the turn
        for k in range(1, 160):  # turns 1.6 rad: the pull stays ahead of behind_deg
            seen = -omega * k * DT  # the pull's angle in the base frame, rad
            cmd = guidance(30.0 * np.array([math.cos(seen), math.sin(seen)]), omega)
        filtered = math.atan2(guidance.force[1], guidance.force[0])
        assert filtered - seen == pytest.approx(lag, abs=1e-5), highpass
        assert cmd[2] == pytest.approx(5.0 * filtered)


def test_a_sustained_turn_is_not_turned_into_lag():
    """A handle walking round a robot that turns with it at ω: the pull holds still in the base
    frame. Turning the filter with the whole gyro rate makes it lag that by the filter's phase;
    the high-pass (1.5 s) lets the sustained rate through and the lag dies away."""
    omega, tau, pull = 0.5, 0.2, 0.3
    cfg = GuidanceConfig(filter_tau_s=tau, hysteresis_n=0.0, yaw_deadband_deg=0.0, rate_limits=INF3)
    f = 30.0 * np.array([math.cos(pull), math.sin(pull)])
    for highpass, lag in ((1.5, 0.0), (math.inf, _steady_phase(omega, tau))):
        guidance = Guidance(replace(cfg, turn_highpass_s=highpass), LIMITS, DT)
        for _ in range(750):  # 15 s: 10 high-pass time constants
            guidance(f, omega)
        filtered = math.atan2(guidance.force[1], guidance.force[0])
        assert pull - filtered == pytest.approx(lag, abs=2e-3), highpass


def test_filter_is_first_order_with_its_time_constant():
    cfg = GuidanceConfig(filter_tau_s=0.1, hysteresis_n=0.0, rate_limits=INF3)
    guidance = Guidance(cfg, (10.0, 10.0, 10.0), DT)
    for _ in range(5):  # 5 ticks = 0.1 s = τ of a step to 40 N ahead
        cmd = guidance(np.array([40.0, 0.0]), 0.0)
    alpha = DT / (0.1 + DT)
    expected = 40.0 * (1 - (1 - alpha) ** 5)
    assert guidance.force[0] == pytest.approx(expected)
    assert cmd[0] == pytest.approx(0.05 * expected)
    # alternating ±8 N jitter on f_y around a 30 N pull is cut to well under a third
    guidance.reset()
    ys = [guidance(np.array([30.0, 8.0 * (-1) ** k]), 0.0)[2] for k in range(200)]
    assert np.ptp(ys[100:]) < np.ptp([leash_command(np.array([30.0, 8.0 * s]))[2] for s in (1, -1)]) / 3


def test_hysteresis_engages_above_and_releases_below_the_band():
    cfg = GuidanceConfig(filter_tau_s=0.0, hysteresis_n=2.0, rate_limits=INF3)
    guidance = Guidance(cfg, LIMITS, DT)
    assert not guidance(np.array([11.0, 0.0]), 0.0).any()  # 11 N: inside the band, not engaged yet
    assert guidance(np.array([12.5, 0.0]), 0.0)[0] == pytest.approx(0.05 * 12.5)
    assert guidance(np.array([9.0, 0.0]), 0.0)[0] == pytest.approx(0.05 * 9.0)  # still engaged
    assert not guidance(np.array([7.9, 0.0]), 0.0).any()  # below F_d − h: released
    assert not guidance(np.array([11.0, 0.0]), 0.0).any()


def test_a_pull_from_behind_turns_round_in_place_with_a_latched_direction():
    cfg = GuidanceConfig(filter_tau_s=0.0, hysteresis_n=0.0, rate_limits=INF3)
    guidance = Guidance(cfg, LIMITS, DT)
    angle = math.radians(150)  # from behind, left side
    cmd = guidance(30 * np.array([math.cos(angle), math.sin(angle)]), 0.0)
    np.testing.assert_allclose(cmd, [0.0, 0.0, 1.0])  # no backing up, full left turn
    # the pull crosses straight behind to the right side: the direction stays latched
    for deg in (175, -179, -170, -140, -100):
        a = math.radians(deg)
        np.testing.assert_allclose(guidance(30 * np.array([math.cos(a), math.sin(a)]), 0.0), [0.0, 0.0, 1.0])
    a = math.radians(-45)  # back in front: eq. (9) again
    front = 30 * np.array([math.cos(a), math.sin(a)])
    np.testing.assert_allclose(guidance(front, 0.0), leash_command(front, limits=LIMITS))
    # eq. (9) alone backs up and flips the yaw command at ±π
    flips = [
        leash_command(30 * np.array([math.cos(math.radians(d)), math.sin(math.radians(d))]))
        for d in (179, -179)
    ]
    assert flips[0][0] < 0 and flips[0][2] * flips[1][2] < 0


def test_a_weak_pull_off_the_heading_turns_the_robot_to_face_it():
    """Inside the dead zone a persistent 7 N pull from the left turns the robot in place once
    its slow filter (τ 1 s) passes 5 N, i.e. after τ·ln(7/2) = 1.25 s; a pull ahead does not."""
    cfg = GuidanceConfig(filter_tau_s=0.0, hysteresis_n=0.0, rate_limits=INF3)
    left = np.array([0.0, 7.0])
    guidance = Guidance(cfg, LIMITS, DT)
    cmds = np.array([guidance(left, 0.0) for _ in range(100)])
    alpha = DT / (cfg.face_tau_s + DT)
    start = next(k for k in range(100) if 7.0 * (1 - (1 - alpha) ** (k + 1)) > cfg.face_n)
    assert start * DT == pytest.approx(math.log(7 / 2), abs=0.05)
    assert not cmds[:start].any()
    np.testing.assert_allclose(cmds[start:], np.tile([0.0, 0.0, 1.0], (100 - start, 1)))  # K3·π/2, clipped
    # the turn goes on until the pull is within 5°, then stops; 10° off never starts it
    for deg, turning in ((15.0, True), (4.0, False), (10.0, False)):
        a = math.radians(deg)
        for _ in range(200):
            cmd = guidance(7.0 * np.array([math.cos(a), math.sin(a)]), 0.0)
        assert (cmd[2] > 0) == turning and not cmd[:2].any(), deg
    guidance.reset()
    assert not any(guidance(np.array([4.0, 3.0]), 0.0).any() for _ in range(300))  # 5 N: not above
    paper = Guidance(PAPER, LIMITS, DT)
    assert not any(paper(left, 0.0).any() for _ in range(300))


def test_the_yaw_deadband_shrinks_the_angle_before_k3():
    cfg = GuidanceConfig(
        filter_tau_s=0.0, hysteresis_n=0.0, yaw_deadband_deg=2.0, turn_feedforward_s=0.0, rate_limits=INF3
    )
    guidance = Guidance(cfg, (10.0, 10.0, 10.0), DT)
    for deg, yaw_rate in (
        (1.5, 0.0),
        (-1.9, 0.0),
        (12.0, 5.0 * math.radians(10.0)),
        (-7.0, -5.0 * math.radians(5.0)),
    ):
        a = math.radians(deg)
        cmd = guidance(20.0 * np.array([math.cos(a), math.sin(a)]), 0.0)
        assert cmd[2] == pytest.approx(yaw_rate), deg
        assert cmd[0] == pytest.approx(0.05 * 20.0 * math.cos(a))  # translation as eq. (9)


def _follow(cfg: GuidanceConfig, handle_rate: float, seconds: float) -> np.ndarray:
    """Heading error, rad, of a robot that turns exactly at its yaw command while a 20 N pull
    turns round it in the world at `handle_rate` rad/s; per tick."""
    guidance, heading, errors = Guidance(cfg, (10.0, 10.0, 10.0), DT), 0.0, []
    yaw_rate = 0.0
    for k in range(round(seconds / DT)):
        error = math.remainder(handle_rate * k * DT - heading, math.tau)  # the pull's angle from ahead
        yaw_rate = guidance(20.0 * np.array([math.cos(error), math.sin(error)]), yaw_rate)[2]
        heading += yaw_rate * DT
        errors.append(error)
    return np.array(errors)


def test_the_turn_feedforward_takes_the_lag_out_of_a_sustained_turn():
    """K3·(angle − deadband) alone must trail a pull turning at Ω by Ω/K3 + deadband to turn
    at Ω (0.58 rad/s: 6.65° + 3°); adding the pull's world turn rate leaves at most the
    deadband, and a pull that stops turning is met without a lasting overshoot."""
    omega = 0.58
    base = GuidanceConfig(filter_tau_s=0.0, hysteresis_n=0.0, yaw_deadband_deg=3.0, rate_limits=INF3)
    lag = _follow(replace(base, turn_feedforward_s=0.0), omega, 20.0)[-1]
    assert math.degrees(lag) == pytest.approx(math.degrees(omega / 5.0) + 3.0, abs=1e-3)
    errors = _follow(base, omega, 40.0)  # the default, 3 s: 13 time constants
    assert abs(math.degrees(errors[-1])) == pytest.approx(3.0, abs=1e-3)  # the deadband, from above
    assert np.max(np.abs(errors)) < lag  # the start-up error stays below the old steady lag


def test_a_pull_that_holds_still_in_the_world_adds_no_feedforward():
    """The robot turns at ω towards a world-fixed pull: its angle from ahead changes at −ω,
    so the pull's world turn rate, gyro rate plus that change, is 0 tick by tick."""
    omega = 0.8
    cfg = GuidanceConfig(filter_tau_s=0.0, hysteresis_n=0.0, yaw_deadband_deg=0.0, rate_limits=INF3)
    guidance = Guidance(cfg, (10.0, 10.0, 10.0), DT)
    for k in range(100):
        seen = 1.2 - omega * k * DT
        cmd = guidance(30.0 * np.array([math.cos(seen), math.sin(seen)]), omega)
        assert cmd[2] == pytest.approx(5.0 * seen, abs=1e-9)


def test_the_feedforward_restarts_at_zero_after_the_pull_goes_slack():
    """A pull turning round the robot builds up the feed-forward; once the pull drops into
    the dead zone the robot stops turning, and a new pull from ahead starts from 0."""
    cfg = GuidanceConfig(filter_tau_s=0.0, hysteresis_n=0.0, yaw_deadband_deg=0.0, rate_limits=INF3)
    guidance = Guidance(cfg, (10.0, 10.0, 10.0), DT)
    for _ in range(200):  # pull held at 0.2 rad while the robot turns at 0.5 rad/s: Ω = 0.5
        cmd = guidance(20.0 * np.array([math.cos(0.2), math.sin(0.2)]), 0.5)
    alpha = DT / (cfg.turn_feedforward_s + DT)  # the first tick only sets the angle
    assert cmd[2] - 5.0 * 0.2 == pytest.approx(0.5 * (1.0 - (1.0 - alpha) ** 199), rel=1e-9)
    assert guidance(np.array([5.0, 0.0]), 0.5)[2] == 0.0  # slack, straight ahead: no command
    assert guidance(np.array([20.0, 0.0]), 0.0)[2] == 0.0  # guided again, from ahead: nothing


def test_rate_limits_bound_the_change_per_tick():
    cfg = GuidanceConfig(filter_tau_s=0.0, hysteresis_n=0.0, rate_limits=(2.0, 2.0, 4.0))
    guidance = Guidance(cfg, LIMITS, DT)
    cmds = np.array([guidance(np.array([60.0, 0.0]), 0.0) for _ in range(40)])
    steps = np.abs(np.diff(np.vstack([np.zeros(3), cmds]), axis=0))
    assert steps[:, 0].max() == pytest.approx(2.0 * DT)
    assert cmds[-1, 0] == pytest.approx(1.5)  # reaches the clipped 0.05·60 = 3 → 1.5 m/s


def test_chatter_and_stop_metrics():
    assert yaw_sign_changes(np.array([0.5, -0.5, 0.05, -0.05, 0.5, 0.0, -0.3])) == 3
    t = np.arange(0, 10, DT)
    velocity = np.zeros((t.size, 3))
    velocity[(t >= 6.0) & (t < 7.5), 0] = 0.5  # still moving 1.5 s into the stop at 6 s
    velocity[(t >= 7.6) & (t < 7.7), 1] = 0.2
    assert stop_speed({"t": t, "velocity": velocity}, 6.0, 3.0) == pytest.approx(0.2)


def test_heading_terms_split_the_error_into_lag_and_spread(tmp_path):
    """A heading 10° ± 4° behind the pull and an estimate 30° off it, only while taut; the
    terms survive a trip through leash.csv."""
    n = 100
    t = np.arange(n) * DT
    yaw = np.zeros(n)
    reference = np.radians(10.0 + 4.0 * (-1.0) ** np.arange(n))  # mean 10°, std 4°
    true = np.tile([10.0, 0.0, 0.0], (n, 1))
    true[:20] = [3.0, 0.0, 0.0]  # slack (3 N < THRESHOLD): left out, whatever its heading
    reference[:20] = np.radians(90.0)
    est = np.tile([np.cos(np.radians(30.0)), np.sin(np.radians(30.0)), 0.0], (n, 1)) * 10.0
    result = {"t": t, "yaw_unwrapped": yaw, "heading_ref_true": reference, "force_true": true}
    result |= {"force_est": est}
    terms = heading_terms(result, np.ones(n, dtype=bool))
    assert terms["heading_error_mean_deg"] == pytest.approx(10.0)
    assert terms["heading_error_std_deg"] == pytest.approx(4.0)
    assert terms["direction_error_mean_deg"] == pytest.approx(30.0)
    assert terms["direction_error_std_deg"] == pytest.approx(0.0, abs=1e-9)
    back = read_csv(write_csv(result, tmp_path / "leash.csv"))
    assert back["force_est"].shape == (n, 3)
    assert heading_terms(back, np.ones(n, dtype=bool)) == pytest.approx(terms, abs=1e-4)
    slack = heading_terms(result, np.arange(n) < 20)
    assert all(np.isnan(v) for v in slack.values())


def test_a_fall_before_the_settling_time_is_summarized_not_refused():
    t = np.arange(0, 0.8, DT)
    zeros = np.zeros((t.size, 3))
    result = {"t": t, "command": zeros, "velocity": zeros, "yaw_rate": np.zeros(t.size)}
    ahead = np.tile([1.0, 0.0, 0.0], (t.size, 1))
    result |= {"force_est": ahead, "force_true": zeros, "fell": np.array(True)}
    summary = summarize(result)
    assert summary["fell"] and summary["force_bias_x_n"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="give --seconds above"):
        summarize({**result, "fell": np.array(False)})  # too short a run, not a fall


def test_new_handle_paths():
    origin = np.zeros(2)
    stopgo = HandlePath("stopgo", stops=((3.0, 2.0),))
    assert stopgo.handle(3.0, origin)[0] == stopgo.handle(5.0, origin)[0]  # stopped 3–5 s
    assert stopgo.handle(6.0, origin)[0] == pytest.approx(stopgo.handle(3.0, origin)[0] + 0.7)
    fig8 = HandlePath("figure8", loop_radius=1.0)
    s = np.linspace(0.0, 4 * np.pi, 400)
    pts = fig8.planar(s)
    assert pts[:, 1].max() == pytest.approx(2.0, abs=1e-3) and pts[:, 1].min() == pytest.approx(
        -2.0, abs=1e-3
    )
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() < 0.05  # continuous
    behind = HandlePath("behind", radius=1.0, lead=1.0)
    end = behind.planar(np.array([np.pi]))[0]
    np.testing.assert_allclose(end, [-2.0, 0.0], atol=1e-12)  # straight behind the start point


def test_heading_split_script_adds_up_to_the_committed_heading_rmse():
    """scripts/leash_heading_split.py on a committed trial: mean² + std² of its heading error is
    the RMSE² that the trial's summary.json holds."""
    import json
    import re
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).parents[1]
    trial = root / "docs" / "results" / "leash_guidance" / "circle_guided_training"
    out = subprocess.run(
        [sys.executable, str(root / "scripts" / "leash_heading_split.py"), str(trial / "leash.csv")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    mean, std = map(float, re.search(r"\| (-?[\d.]+)° ± ([\d.]+)° \|", out).groups())
    rmse = json.loads((trial / "summary.json").read_text())["heading_rmse_deg"]
    assert math.hypot(mean, std) == pytest.approx(rmse, abs=0.1)
