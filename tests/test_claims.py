"""The paper's comparative claims, checked on hand-made results with known verdicts."""

import csv

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from forceloco.errors import UsageError
from forceloco.eval import claims, metrics, protocols, report


def test_mcnemar_is_the_sign_test_over_the_robots_where_one_method_survives():
    # 10 robots survive only with the first method, 2 only with the second, 3 with both, 5 with
    # neither: 2 · (C(12,0) + C(12,1) + C(12,2)) / 2^12 = 2 · 79 / 4096
    a = np.array([True] * 10 + [False] * 2 + [True] * 3 + [False] * 5)
    b = np.array([False] * 10 + [True] * 2 + [True] * 3 + [False] * 5)
    assert metrics.discordant(a, b) == (10, 2)
    assert metrics.sign_test_p(*metrics.discordant(a, b)) == pytest.approx(158 / 4096)
    assert metrics.discordant(a, a) == (0, 0)  # no discordant pair: p = 1, no evidence
    with pytest.raises(UsageError, match="one shape"):
        metrics.discordant(a, b[:-1])


def test_the_sign_test_stays_exact_for_thousands_of_robots():
    assert metrics.sign_test_p(1600, 1472) == pytest.approx(0.022, abs=0.001)  # z = 2.30
    assert 0.0 <= metrics.sign_test_p(3072, 0) < 1e-300


@given(st.lists(st.booleans(), min_size=1, max_size=300))
def test_packed_outcomes_unpack_to_the_same_robots(flags):
    text = metrics.pack_outcomes(np.array(flags))
    assert len(text) == 2 * -(-len(flags) // 8)  # one byte per 8 robots, as hex
    assert metrics.unpack_outcomes(text, len(flags)).tolist() == flags
    with pytest.raises(UsageError, match="cannot hold"):
        metrics.unpack_outcomes(text, len(flags) + 8)


def test_sign_test_p_matches_a_hand_computed_test():
    # 19 of 21: 2 · (C(21,19) + C(21,20) + C(21,21)) / 2^21 = 2 · 232 / 2097152
    assert metrics.sign_test_p(19, 2) == pytest.approx(464 / 2**21)
    assert metrics.sign_test_p(3, 3) == 1.0 and metrics.sign_test_p(0, 0) == 1.0
    assert metrics.sign_test_p(5, 0) == pytest.approx(2 / 32)


@given(st.integers(0, 60), st.integers(0, 60))
def test_sign_test_p_is_symmetric_and_falls_as_one_side_wins_more(wins, losses):
    p = metrics.sign_test_p(wins, losses)
    assert 0.0 < p <= 1.0 and p == metrics.sign_test_p(losses, wins)
    if wins >= losses:
        assert metrics.sign_test_p(wins + 1, losses) <= p


def _rates(x: int, y: int, z: int, n: int = 1000) -> dict:
    """A survival summary where the first x (y, z) of n robots survive: with the same n, every
    robot one method saves the other loses, or the other way round, never both."""
    cases = zip("xyz", (x, y, z), strict=True)
    survived = {case: metrics.pack_outcomes(np.arange(n) < k) for case, k in cases}
    return {"x": x / n, "y": y / n, "z": z / n, "mean": (x + y + z) / (3 * n), "survived": survived}


TRACKING = {"ours": {"e_vel": 0.08, "e_ori": 0.05}, "dr": {"e_vel": 0.10, "e_ori": 0.04}}
protocols._reductions(TRACKING)  # Ours' reductions into its entry, as the tracking sweep joins them


def _tracking_rows(method: str, d_vel: list[float], d_ori: list[float]) -> list[dict]:
    """A tracking part's rows: one temporal-mean score per force condition and metric."""
    return [
        {"protocol": "tracking", "method": method, "condition": f"x{f:+d}N", "metric": metric, "value": v}
        for metric, values in (("d_vel", d_vel), ("d_ori", d_ori))
        for f, v in zip(range(-50, 55, 5), values, strict=True)
    ]


# E_vel: Ours lower in 18 of 21 conditions (p = 0.0015); E_ori: DR lower in all 21
TRACKING_ROWS = _tracking_rows("ours", [0.08] * 18 + [0.12] * 3, [0.05] * 21) + _tracking_rows(
    "dr", [0.10] * 21, [0.04] * 21
)


def _drift(peak: float, robots: list[float]) -> dict:
    """A transient summary: the robot-mean trace's peak planar speed and each robot's, m/s."""
    return {"max_planar_speed_mps": peak, "per_robot": {"peak_planar_speed_mps": robots}}


def _payload_body(height: float, pitch: float, robots: int) -> dict:
    """A payload-walk summary where every robot has the robot-mean figures (m, degrees)."""
    per_robot = {"height_at_3s_m": [height] * robots, "pitch_at_7p5s_deg": [pitch] * robots}
    return {"height_at_3s_m": height, "pitch_at_7p5s_deg": pitch, "per_robot": per_robot}


RESULTS = {
    "tracking": {"rows": TRACKING_ROWS, "summary": TRACKING},
    "survival": {
        "summary": {
            "ours": _rates(900, 950, 800),
            "dr": _rates(600, 990, 795),  # x: ours ahead; y: DR ahead; z: within noise
            "oracle": _rates(990, 1000, 900),
        }
    },
    "transient": {"summary": {"ours": _drift(0.2, [0.2] * 20), "dr": _drift(0.3, [0.3] * 20)}},
    "payload-walk": {
        "summary": {
            "ours": _payload_body(0.25, 4.0, 20),
            "dr": _payload_body(0.24, -2.0, 20),
        }
    },
}


def _verdicts(checked: list[dict]) -> dict[str, str]:
    return {c["claim"]: c["verdict"] for c in checked}


def test_each_claim_gets_the_verdict_its_figures_give():
    rewards = {
        "ours": {"mean": 0.025, "std": 0.001, "curriculum": 1.0},
        "dr": {"mean": 0.020, "std": 0.001, "curriculum": 1.0},  # ours ahead by 5 spreads
        "oracle": {"mean": 0.0255, "std": 0.001, "curriculum": 1.0},  # within the spread
    }
    v = _verdicts(claims.check(RESULTS, 1000, rewards))
    assert v["Ours ends training with a higher reward than DR (Fig. 7)"] == "holds"
    assert v["Ours' final training reward approaches Oracle's (Fig. 7)"] == "holds"
    assert v["Ours has a lower pooled tracking score E_vel than DR (Fig. 8)"] == "holds"
    assert v["Ours has a lower pooled orientation score E_ori than DR (Fig. 8)"] == "reversed"
    assert v["Ours survives more often than DR, the x case (Table IV)"] == "holds"
    assert v["Ours survives more often than DR, the y case (Table IV)"] == "reversed"
    assert v["Ours survives more often than DR, the z case (Table IV)"] == "no significant difference"
    assert v["Ours survives more often than DR, mean over the three cases (Table IV)"] == "holds"
    # 2650 vs 2890 of 3000 is far outside the noise: Oracle is ahead, the claim fails
    assert v["Ours' survival is close to Oracle's, mean over the three cases (Table IV)"] == "Oracle ahead"
    assert v["Ours drifts less than DR when pushed while standing (Fig. 9)"] == "holds"
    assert v["Ours carries the 8.5 kg payload higher than DR, height at 3 s (Fig. 6)"] == "holds"
    flatter = "Ours carries the 8.5 kg payload flatter than DR, absolute pitch at 7.5 s (Fig. 6)"
    assert v[flatter] == "reversed"
    assert not any("IA" in claim for claim in v)  # IA was not evaluated: none of its claims


def test_a_negative_reduction_reads_as_higher():
    checked = {c["claim"]: c for c in claims.check(RESULTS, 1000, {})}
    ori = checked["Ours has a lower pooled orientation score E_ori than DR (Fig. 8)"]["this_run"]
    # (0.04 − 0.05) / 0.04 = −25 %: Ours' score is 25 % higher, never "−25.0 % lower"
    assert ori.startswith("25.0 % higher (0.0500 vs 0.0400); lower in 0 of 21 force conditions")


def test_a_pooled_reduction_that_few_conditions_share_is_no_significant_difference():
    # Ours' E_vel is 20 % lower pooled, but lower in only 13 of 21 conditions (p = 0.38)
    rows = _tracking_rows("ours", [0.06] * 13 + [0.11] * 8, [0.04] * 21)
    tracking = {"rows": rows + _tracking_rows("dr", [0.10] * 21, [0.04] * 21), "summary": TRACKING}
    checked = {c["claim"]: c for c in claims.check({"tracking": tracking}, 1000, {})}
    vel = checked["Ours has a lower pooled tracking score E_vel than DR (Fig. 8)"]
    assert vel["verdict"] == "no significant difference"
    assert vel["this_run"] == "20.0 % lower (0.0800 vs 0.1000); lower in 13 of 21 force conditions (p = 0.38)"
    # E_ori ties in every condition: no evidence either way, whatever the pooled figures say
    assert checked["Ours has a lower pooled orientation score E_ori than DR (Fig. 8)"]["verdict"] == (
        "no significant difference"
    )


def test_drift_and_payload_are_tested_robot_by_robot():
    # the robot-mean peaks put Ours ahead, but only 11 of 20 robots drift less: p = 0.82
    transient = {"summary": {"ours": _drift(0.2, [0.1] * 11 + [0.4] * 9), "dr": _drift(0.3, [0.3] * 20)}}
    # 15 of 20 robots carry the body higher (p = 0.041), 5 lower; 3 ties left out of the count
    heights = [0.25] * 15 + [0.20] * 5 + [0.24] * 3
    body = {"ours": {**_payload_body(0.24, -1.0, 23)}, "dr": _payload_body(0.23, 0.5, 23)}
    body["ours"]["per_robot"] = {"height_at_3s_m": heights, "pitch_at_7p5s_deg": [-1.0] * 23}
    body["dr"]["per_robot"]["height_at_3s_m"] = [0.24] * 23
    checked = {
        c["claim"]: c
        for c in claims.check({"transient": transient, "payload-walk": {"summary": body}}, 1, {})
    }
    drift = checked["Ours drifts less than DR when pushed while standing (Fig. 9)"]
    assert drift["verdict"] == "no significant difference"
    assert drift["this_run"] == "max planar speed 0.200 vs 0.300 m/s; lower in 11 of 20 robots (p = 0.82)"
    height = checked["Ours carries the 8.5 kg payload higher than DR, height at 3 s (Fig. 6)"]
    assert height["verdict"] == "holds" and height["this_run"].endswith(
        "higher in 15 of 20 robots (p = 0.041)"
    )
    assert height["paper"] == "25.9 vs 24.0 cm (hardware)"
    pitch = checked["Ours carries the 8.5 kg payload flatter than DR, absolute pitch at 7.5 s (Fig. 6)"]
    # |−1.0| > |0.5| in every robot: DR's body rides flatter
    assert (
        pitch["verdict"] == "reversed"
        and pitch["this_run"] == "-1.0 vs 0.5°; flatter in 0 of 23 robots (p = 2.4e-07)"
    )


def test_survival_cells_give_counts_gap_and_the_papers_gap():
    rows = {c["claim"]: c for c in claims.check(RESULTS, 1000, {})}
    x = rows["Ours survives more often than DR, the x case (Table IV)"]
    assert x["this_run"].startswith("+30.0 pp (900 vs 600 of 1000; 300 vs 0 survive with one only; p = ")
    assert x["paper"] == "+5.3 pp"  # Table IV: 100.00 % vs 94.73 %
    mean = rows["Ours survives more often than DR, mean over the three cases (Table IV)"]
    assert "2650 vs 2385 of 3000" in mean["this_run"] and mean["paper"] == "+26.3 pp"


def test_training_reward_gap_within_the_spread_behind_or_not_comparable():
    rewards = {"ours": {"mean": 0.025, "std": 0.001, "curriculum": 1.0}}
    rewards["ia"] = {"mean": 0.0255, "std": 0.0004, "curriculum": 1.0}
    rewards["dr"] = {"mean": 0.010, "std": 0.0004, "curriculum": 0.7}  # far behind, on easier commands
    rewards["oracle"] = {"mean": 0.030, "std": 0.001, "curriculum": 1.0}
    v = _verdicts(claims.check({}, 1000, rewards))
    assert v == {
        "Ours ends training with a higher reward than DR (Fig. 7)": "not comparable",
        "Ours ends training with a higher reward than IA (Fig. 7)": "within the spread",
        "Ours' final training reward approaches Oracle's (Fig. 7)": "Oracle ahead",
    }


def test_final_reward_averages_the_last_iterations(tmp_path):
    with (tmp_path / "metrics.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["iteration", "reward/step", "curriculum/scale"])
        w.writerows([i, 1.0 if i < 50 else float(i % 2), 0.5 + i / 1000] for i in range(150))
    got = claims.final_reward(tmp_path)
    assert got == {"mean": pytest.approx(0.5), "std": pytest.approx(0.5), "curriculum": pytest.approx(0.649)}


def test_report_lists_the_claims_and_counts_those_that_hold(tmp_path):
    checked = claims.check(RESULTS, 1000, {})
    settings = {"robots": 2, "survival_robots": 1000, "seconds": 30.0, "seed": 0, "out": str(tmp_path)}
    text = report.render({}, {}, settings, "forceloco evaluate", checked)
    assert "## The paper's comparisons, checked" in text
    assert f"{sum(c['verdict'] == 'holds' for c in checked)} of {len(checked)} claims hold here" in text
    assert "| Ours survives more often than DR, the y case (Table IV) | +56.0 pp |" in text
    assert "comparisons, checked" not in report.render({}, {}, settings, "forceloco evaluate", [])
