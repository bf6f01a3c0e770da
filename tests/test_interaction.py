"""Leash map (eq. 9), Lemma 1 and Remark 1, heading reference, tether and handle paths."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from forceloco.env.config import CommandConfig
from forceloco.interaction import (
    bidirectional_smooth,
    command_error_bounds,
    heading_reference,
    leash_command,
    trained_limits,
)
from forceloco.interaction.tether import PATHS, HandlePath, Tether, distance_to_path


def test_leash_map_hand_values():
    f = np.array([[5.0, 5.0], [20.0, 0.0], [0.0, 20.0], [-20.0, 0.0], [-20.0, -0.0], [12.0, -16.0]])
    cmd = leash_command(f)
    np.testing.assert_allclose(cmd[0], 0.0)  # ‖f‖ = 7.1 N ≤ 10 N: dead zone
    np.testing.assert_allclose(cmd[1], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(cmd[2], [0.0, 1.0, 5.0 * np.pi / 2])
    np.testing.assert_allclose(cmd[3], [-1.0, 0.0, 5.0 * np.pi])  # atan2 in (−π, π]: +π
    np.testing.assert_allclose(cmd[4], [-1.0, 0.0, 5.0 * np.pi])  # also for f_y = −0.0
    np.testing.assert_allclose(cmd[5], [0.6, -0.8, 5.0 * np.arctan2(-16.0, 12.0)])


def test_leash_map_dead_zone_is_radial_and_inclusive():
    on_circle = 10.0 * np.array([np.cos(0.3), np.sin(0.3)])
    np.testing.assert_allclose(leash_command(on_circle), 0.0)
    assert np.all(leash_command(on_circle * 1.001) != 0.0)


def test_leash_map_any_leading_shape_and_clipping():
    f = np.random.default_rng(0).normal(0.0, 30.0, size=(4, 5, 2))
    cmd = leash_command(f)
    assert cmd.shape == (4, 5, 3)
    np.testing.assert_allclose(cmd[2, 3], leash_command(f[2, 3]))
    limits = trained_limits(CommandConfig())
    clipped = leash_command(f, limits=limits)
    assert np.all(np.abs(clipped) <= np.array(limits) + 1e-12)
    inside = np.all(np.abs(cmd) <= limits, axis=-1)
    np.testing.assert_allclose(clipped[inside], cmd[inside])
    assert np.abs(cmd).max() > max(limits)  # None leaves them unclipped


def test_leash_map_rejects_wrong_shape():
    with pytest.raises(ValueError, match="size 2"):
        leash_command(np.zeros(3))


def test_remark_1_numbers():
    b = command_error_bounds(2.0, 22.0)
    assert b.planar == pytest.approx(0.1)
    assert b.yaw_rate == pytest.approx(0.5)


def test_lemma_1_needs_its_assumption():
    with pytest.raises(ValueError, match="F_d"):
        command_error_bounds(2.0, 12.0)
    with pytest.raises(ValueError, match="positive"):
        command_error_bounds(0.0, 30.0)


@settings(max_examples=300, deadline=None)
@given(
    eps=st.floats(0.1, 10.0),
    margin=st.floats(1e-3, 80.0),
    extra=st.floats(0.0, 100.0),
    fy=st.floats(-150.0, 150.0),
    e_norm=st.floats(0.0, 1.0),
    e_angle=st.floats(-np.pi, np.pi),
    k1=st.floats(-0.2, 0.2),
    k2=st.floats(-0.2, 0.2),
    k3=st.floats(-10.0, 10.0),
)
def test_lemma_1_bounds_hold(eps, margin, extra, fy, e_norm, e_angle, k1, k2, k3):
    """‖e‖ ≤ ε_f and f_x ≥ F_* > F_d + ε_f ⇒ the command differences stay within Lemma 1's bounds."""
    dead_zone = 10.0
    f_star = dead_zone + eps + margin
    f = np.array([f_star + extra, fy])
    e = eps * e_norm * np.array([np.cos(e_angle), np.sin(e_angle)])
    gains = (k1, k2, k3)
    bounds = command_error_bounds(eps, f_star, dead_zone=dead_zone, gains=gains)
    delta = leash_command(f + e, gains=gains) - leash_command(f, gains=gains)
    assert np.linalg.norm(delta[:2]) <= bounds.planar * (1 + 1e-9) + 1e-12
    assert abs(delta[2]) <= bounds.yaw_rate * (1 + 1e-9) + 1e-12


def test_bidirectional_smoothing_hand_values():
    # forward: [0, .5, .25]; backward from the end: [.1875, .375, .25]
    np.testing.assert_allclose(bidirectional_smooth(np.array([0.0, 1.0, 0.0])), [0.1875, 0.375, 0.25])
    np.testing.assert_allclose(bidirectional_smooth(np.full(7, 2.5)), 2.5)
    with pytest.raises(ValueError):
        bidirectional_smooth(np.zeros(3), alpha=0.0)


def test_heading_reference_uses_force_only_above_threshold_and_unwraps():
    t = np.linspace(0.0, 10.0, 501)
    yaw = np.zeros_like(t)
    # a pull that turns steadily through ±π: the reference must grow without 2π jumps
    angle = 0.8 * t
    strong = 20.0 * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    ref = heading_reference(yaw, strong)
    assert np.max(np.abs(np.diff(ref))) < 0.1
    np.testing.assert_allclose(ref[10:-10], angle[10:-10], atol=0.05)
    weak = 5.0 * np.stack([np.cos(angle), np.sin(angle)], axis=1)  # below 6 N: measured yaw
    np.testing.assert_allclose(heading_reference(yaw + 0.3, weak), 0.3)
    # wrapped measured yaw comes back unwrapped
    wrapped = np.angle(np.exp(1j * 0.9 * t))
    np.testing.assert_allclose(heading_reference(wrapped, weak)[5:-5], 0.9 * t[5:-5], atol=0.02)


def test_tether_pulls_only_under_tension():
    tether = Tether(rest_length=0.5, stiffness=40.0)
    np.testing.assert_allclose(tether.force(np.array([0.4, 0.0, 0.0]), np.zeros(3)), 0.0)
    f = tether.force(np.array([0.0, 0.6, 0.8]), np.zeros(3))  # length 1.0, stretch 0.5 → 20 N
    np.testing.assert_allclose(f, [0.0, 12.0, 16.0])


@pytest.mark.parametrize("name", PATHS)
def test_handle_paths_are_continuous_at_walking_speed(name):
    path = HandlePath(name)
    line = path.polyline(20.0, np.zeros(2), spacing=0.01)
    steps = np.linalg.norm(np.diff(line, axis=0), axis=1)
    assert steps.max() < 0.0101  # arc-length parametrized, no jumps
    assert path.handle(0.0, np.zeros(2))[0] == pytest.approx(path.lead)
    np.testing.assert_allclose(path.handle(20.0, np.zeros(2))[:2], line[-1], atol=0.011)


def test_turn180_ends_heading_back_and_circle_keeps_its_radius():
    turn = HandlePath("turn180", radius=0.8, straight_m=3.0)
    end = turn.planar(np.array(3.0 + np.pi * 0.8 + 2.0))
    np.testing.assert_allclose(end, [1.0, 1.6], atol=1e-9)
    circle = HandlePath("circle", loop_radius=0.8).planar(np.linspace(0.0, 10.0, 50))
    np.testing.assert_allclose(np.linalg.norm(circle - [0.0, 0.8], axis=1), 0.8)
    with pytest.raises(ValueError, match="unknown leash path"):
        HandlePath("zigzag")


def test_loops_ask_a_turn_rate_well_inside_the_trained_yaw_range():
    # a follower ends up near a loop's centre and turns at the handle's angular rate
    for name in ("circle", "figure8"):
        path = HandlePath(name)
        rate = path.speed / path.loop_radius
        assert rate <= 0.6 * CommandConfig().ang_vel_z
        s = np.linspace(0.0, 2 * np.pi * path.loop_radius, 400)
        heading = np.unwrap(np.arctan2(*np.diff(path.planar(s), axis=0).T[::-1]))
        assert abs(heading[-1] - heading[0]) == pytest.approx(2 * np.pi, abs=0.05)  # one loop


def test_distance_to_path():
    line = np.stack([np.linspace(0, 1, 101), np.zeros(101)], axis=1)
    np.testing.assert_allclose(distance_to_path(np.array([[0.5, 0.3], [2.0, 0.0]]), line), [0.3, 1.0])
