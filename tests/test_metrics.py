"""Metric functions (§IV-C) on hand-computed examples."""

import numpy as np
import pytest

from forceloco.eval import metrics


def test_d_vel_hand_computed():
    cmd = np.array([[[1.0, 0.0, 0.5], [0.0, 0.0, 0.0]]])  # T=1, N=2
    v = np.array([[[0.5, 0.0, 0.0], [0.0, 0.3, 0.0]]])
    wz = np.array([[0.0, 0.4]])
    # robot 0: 0.25 + 0.25; robot 1: 0.09 + 0.16 → sqrt(0.75 / 6)
    assert metrics.d_vel(cmd, v, wz)[0] == pytest.approx(np.sqrt(0.75 / 6))


def test_d_ori_and_d_force_hand_computed():
    g = np.array([[[0.3, 0.4, -0.866], [0.0, 0.0, -1.0]]])
    assert metrics.d_ori(g)[0] == pytest.approx(np.sqrt(0.25 / 2))
    est = np.array([[[1.0, 2.0, 2.0], [0.0, 0.0, 0.0]]])
    force = np.zeros((1, 2, 3))
    assert metrics.d_force(est, force)[0] == pytest.approx(np.sqrt(9.0 / 6))


def test_iqr_removes_an_injected_outlier():
    values = np.array([1.0, 1.1, 0.9, 1.05, 0.95, 1.0, 25.0])
    kept = metrics.iqr_filter(values)
    assert 25.0 not in kept and kept.size == 6


def test_pooled_score_and_reduction():
    a = np.array([1.0, 1.0, 1.0, 1.0])
    b = np.array([2.0, 2.0, 2.0, 2.0, 100.0])  # the 100 is filtered
    assert metrics.pooled_score([a, b]) == pytest.approx(np.sqrt((4 * 1 + 4 * 4) / 8))
    assert metrics.relative_reduction(0.8, 1.0) == pytest.approx(0.2)
    assert metrics.survival_rate(np.array([True, False, False, False])) == 0.75


def test_wilson_interval_hand_computed():
    low, high = metrics.wilson_interval(8, 10)  # p = 0.8, n = 10, z = 1.96
    assert low == pytest.approx(0.4902, abs=1e-4) and high == pytest.approx(0.9433, abs=1e-4)
    assert metrics.wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert metrics.wilson_interval(0, 10)[0] == pytest.approx(0.0)
    with pytest.raises(ValueError):
        metrics.wilson_interval(0, 0)
