"""Each Table II term on a hand-built state gives the hand-computed value."""

import numpy as np
import pytest

from forceloco.env import rewards
from forceloco.env.config import RewardParams, RewardWeights
from forceloco.env.snapshot import Snapshot
from forceloco.robot import go1

P = RewardParams()
NOMINAL_XY = np.array([[0.2, -0.1], [0.2, 0.1], [-0.2, -0.1], [-0.2, 0.1]])


def snapshot(**changes) -> Snapshot:
    """One env standing exactly at nominal with a forward command; override fields by name."""
    fields = dict(
        base_height=np.array([0.26]),
        base_lin_vel=np.zeros((1, 3)),
        base_ang_vel=np.zeros((1, 3)),
        gravity=np.array([[0.0, 0.0, -1.0]]),
        joint_pos=go1.Q_NOMINAL[None].copy(),
        joint_vel=np.zeros((1, 12)),
        joint_acc=np.zeros((1, 12)),
        torques=np.zeros((1, 12)),
        actions=np.zeros((1, 12)),
        last_actions=np.zeros((1, 12)),
        command=np.array([[1.0, 0.0, 0.0]]),
        foot_xy=NOMINAL_XY[None].copy(),
        foot_vel=np.zeros((1, 4, 3)),
        contact=np.ones((1, 4), dtype=bool),
        first_contact=np.zeros((1, 4), dtype=bool),
        touchdown_air_time=np.zeros((1, 4)),
        collision_force=np.zeros((1, 9)),
    )
    fields.update({k: np.asarray(v, dtype=fields[k].dtype)[None] for k, v in changes.items()})
    return Snapshot(**fields)


CONTEXT = rewards.RewardContext.build(P, NOMINAL_XY, 0.1)


def term(name, s):
    return float(rewards.TERMS[name](s, CONTEXT)[0])


def test_every_weight_has_a_term_and_table_ii_weights():
    assert set(rewards.TERMS) == set(RewardWeights.__dataclass_fields__)
    w = RewardWeights()
    assert (w.tracking_lin_vel, w.base_height, w.foot_position, w.torques, w.joint_acc) == (
        1.0,
        -50.0,
        -10.0,
        -2.5e-4,
        -2.5e-7,
    )


def test_tracking_terms():
    s = snapshot(base_lin_vel=[0.7, 0.4, 9.0], base_ang_vel=[0, 0, 0.5], command=[1.0, 0.0, 1.0])
    assert term("tracking_lin_vel", s) == pytest.approx(np.exp(-4 * (0.3**2 + 0.4**2)))
    assert term("tracking_ang_vel", s) == pytest.approx(np.exp(-4 * 0.25))


def test_posture_and_velocity_terms():
    s = snapshot(
        base_height=0.20,
        gravity=[0.1, -0.2, -0.97],
        base_lin_vel=[0, 0, 0.3],
        base_ang_vel=[0.5, -1.0, 3.0],
    )
    assert term("alive", s) == 1.0
    assert term("base_height", s) == pytest.approx(0.06**2)
    assert term("orientation", s) == pytest.approx(0.05)
    assert term("lin_vel_z", s) == pytest.approx(0.09)
    assert term("ang_vel_xy", s) == pytest.approx(1.25)


def test_foot_position():
    feet = NOMINAL_XY.copy()
    feet[0] += [0.03, 0.04]  # 0.05 m off
    feet[3] += [-0.1, 0.0]
    assert term("foot_position", snapshot(foot_xy=feet)) == pytest.approx(0.05**2 + 0.1**2)


def test_effort_terms():
    actions = np.full(12, 0.5)
    last = np.zeros(12)
    last[0] = 1.5
    torques = np.zeros(12)
    torques[[2, 5]] = [10.0, -20.0]
    acc = np.zeros(12)
    acc[4] = 300.0
    s = snapshot(actions=actions, last_actions=last, torques=torques, joint_acc=acc)
    assert term("action_rate", s) == pytest.approx(11 * 0.25 + 1.0)
    assert term("torques", s) == pytest.approx(500.0)
    assert term("joint_acc", s) == pytest.approx(90000.0)


def test_stand_still_only_for_zero_command():
    q = go1.Q_NOMINAL.copy()
    q[[0, 7]] += [0.1, -0.3]
    assert term("stand_still", snapshot(joint_pos=q, command=[0.05, 0.05, 0.8])) == pytest.approx(0.4)
    assert term("stand_still", snapshot(joint_pos=q, command=[0.2, 0.0, 0.0])) == 0.0


def test_feet_air_time_counts_touchdowns_when_moving():
    first = np.array([True, False, True, False])
    air = np.array([0.8, 0.3, 0.2, 0.0])
    moving = snapshot(first_contact=first, touchdown_air_time=air)
    assert term("feet_air_time", moving) == pytest.approx((0.8 - 0.5) + (0.2 - 0.5))
    standing = snapshot(first_contact=first, touchdown_air_time=air, command=[0.0, 0.0, 1.0])
    assert term("feet_air_time", standing) == 0.0


def test_foot_slip_counts_only_feet_in_contact():
    vel = np.zeros((4, 3))
    vel[0] = [0.3, 0.4, 0.0]
    vel[1] = [1.0, 0.0, 0.0]
    s = snapshot(foot_vel=vel, contact=[True, False, True, True])
    assert term("foot_slip", s) == pytest.approx(0.5)


def test_joint_limit_violation_of_soft_limits():
    lower, upper = go1.soft_joint_limits(0.9)
    q = go1.Q_NOMINAL.copy()
    q[0] = upper[0] + 0.05  # hip over its soft upper limit
    q[2] = lower[2] - 0.02  # calf under its soft lower limit
    assert term("joint_limit", snapshot(joint_pos=q)) == pytest.approx(0.07)
    # soft limits are 90 % of the range about the middle: hip ±0.863 → ±0.7767
    assert upper[0] == pytest.approx(0.863 * 0.9)


def test_collision_counts_bodies_over_threshold():
    force = np.zeros(9)
    force[[0, 4, 8]] = [0.05, 0.2, 30.0]
    assert term("collision", snapshot(collision_force=force)) == 2.0


def test_total_is_clipped_weighted_sum():
    fn = rewards.RewardFunction(RewardWeights(), CONTEXT, 0.02)
    s = snapshot(command=[0.0, 0.0, 0.0])  # standing still at nominal: stand_still 0, tracking 1
    total, scaled = fn(s)
    expected = 0.02 * (1.0 * 1.0 + 0.5 * 1.0 + 0.5 * 1.0)
    assert float(total[0]) == pytest.approx(expected)
    assert set(scaled) == set(rewards.TERMS)
    bad = snapshot(base_height=0.0, command=[0.0, 0.0, 0.0])  # −50·0.26² dominates: clipped at 0
    assert float(fn(bad)[0][0]) == 0.0


def test_zero_weight_disables_term():
    fn = rewards.RewardFunction(RewardWeights(collision=0.0), CONTEXT, 0.02)
    assert "collision" not in fn(snapshot())[1]
