"""The paper's comparative claims (§IV-D, Figs. 6–9, Table IV), each checked against this run.

Each claim compares Ours with one other method on one measured figure and gets a verdict:
"holds" (Ours ahead), "reversed" (the other method ahead), "no significant difference"
at 5 % (survival: paired McNemar test over the robots; E_vel, E_ori: sign test over the
force conditions; drift and the payload body: sign test over the robots) or "within the
spread" (final training rewards; "not comparable" when the command curricula ended
apart); against Oracle, Ours holds when it is not clearly behind
(docs/evaluation.md). A claim whose methods or protocol were not evaluated is left out, so
the list grows as variants are added.
"""

from __future__ import annotations

import operator
from pathlib import Path

import numpy as np

from forceloco.eval import metrics, paper
from forceloco.train.logger import read_csv

ALPHA = 0.05  # significance level of the survival and tracking comparisons
FINAL_ITERATIONS = 100  # the training reward is averaged over a run's last 100 logged iterations
HOLDS, REVERSED, ORACLE_AHEAD = "holds", "reversed", "Oracle ahead"
NO_DIFFERENCE, WITHIN_SPREAD = "no significant difference", "within the spread"
NOT_COMPARABLE = "not comparable"  # training rewards earned on different command ranges


def final_reward(run: Path) -> dict[str, float]:
    """Reward per step over the last FINAL_ITERATIONS rows of a run's metrics.csv (mean and
    standard deviation across iterations) and the command curriculum's final scale."""
    rows = read_csv(run / "metrics.csv")
    window = np.asarray(rows["reward/step"][-FINAL_ITERATIONS:])
    return {
        "mean": float(window.mean()),
        "std": float(window.std()),
        "curriculum": rows["curriculum/scale"][-1],
    }


def _claim(claim: str, paper_text: str, this_run: str, verdict: str) -> dict[str, str]:
    return {"claim": claim, "paper": paper_text, "this_run": this_run, "verdict": verdict}


def _sign_verdict(wins: int, losses: int, ahead: bool) -> tuple[str, float]:
    """The verdict of paired comparisons, Ours better in `wins` and worse in `losses` (exact
    sign test), given whether the headline figure puts Ours `ahead`: a significant count that
    agrees with it holds (or is reversed, Ours behind), anything else is no clear difference."""
    p = metrics.sign_test_p(wins, losses)
    if p < ALPHA and ahead and wins > losses:
        return HOLDS, p
    if p < ALPHA and not ahead and losses > wins:
        return REVERSED, p
    return NO_DIFFERENCE, p


def _robot_by_robot(mine: list[float], theirs: list[float], better) -> tuple[int, int]:
    """Robots where Ours is `better(a, b)` than the other method's robot r, and the other way."""
    pairs = list(zip(mine, theirs, strict=True))
    return sum(better(a, b) for a, b in pairs), sum(better(b, a) for a, b in pairs)


def survived(rates: dict, case: str, robots: int) -> np.ndarray:
    """One method's per-robot survival (R,) in `case`, or the three cases' robots for 'mean'."""
    cases = ("x", "y", "z") if case == "mean" else (case,)
    return np.concatenate([metrics.unpack_outcomes(rates["survived"][c], robots) for c in cases])


def condition_scores(rows: list[dict], method: str, metric: str) -> dict[str, float]:
    """One method's score per condition, from a joined result's rows."""
    return {r["condition"]: r["value"] for r in rows if r["method"] == method and r["metric"] == metric}


def tracking_test(mine: dict[str, float], theirs: dict[str, float], ahead: bool) -> tuple:
    """Ours' per-condition scores against another method's (lower is better), given whether
    the pooled score puts Ours `ahead`: (conditions lower, higher, compared, verdict, p)."""
    pairs = [(mine[c], theirs[c]) for c in mine if c in theirs]
    wins, losses = sum(a < b for a, b in pairs), sum(a > b for a, b in pairs)
    verdict, p = _sign_verdict(wins, losses, ahead)
    return wins, losses, len(pairs), verdict, p


def survival_test(mine: np.ndarray, theirs: np.ndarray, other: str) -> tuple[int, int, str, float]:
    """Ours' per-robot survival against `other`'s on the same robots (exact McNemar: the sign
    test over the robots that survive with one only): (only Ours, only the other, verdict, p).
    Against Oracle, Ours holds unless clearly behind."""
    wins, losses = metrics.discordant(mine, theirs)
    verdict, p = _sign_verdict(wins, losses, wins > losses)
    if other == "oracle":
        verdict = HOLDS if verdict != REVERSED else ORACLE_AHEAD
    return wins, losses, verdict, p


def _tracking(result: dict) -> list[dict]:
    """E_vel, E_ori: the pooled reduction, tested by the sign test over the force conditions
    (each condition's temporal-mean score of Ours against the other method's)."""
    summary, rows, out = result["summary"], result.get("rows", []), []
    for base in ("dr", "ia"):
        if base not in summary:
            continue
        for metric, score in (("vel", "tracking"), ("ori", "orientation")):
            ours, other = summary["ours"][f"e_{metric}"], summary[base][f"e_{metric}"]
            reduction = summary["ours"][f"reduction_{metric}_vs_{base}"]  # the protocol's own
            mine, theirs = (condition_scores(rows, method, f"d_{metric}") for method in ("ours", base))
            wins, _, conditions, verdict, p = tracking_test(mine, theirs, reduction > 0)
            out.append(
                _claim(
                    f"Ours has a lower pooled {score} score E_{metric} than {base.upper()} (Fig. 8)",
                    paper_figure(metric, base),
                    f"{100 * abs(reduction):.1f} % {'lower' if reduction >= 0 else 'higher'} "
                    f"({ours:.4f} vs {other:.4f}); lower in {wins} of "
                    f"{conditions} force conditions (p = {p:.2g})",
                    verdict,
                )
            )
    return out


def paper_rate(method: str, case: str) -> float:
    """Table IV's survival of `method` in case x, y, z or their mean."""
    rates = paper.SURVIVAL[method]
    return float(np.mean(list(rates.values()))) if case == "mean" else rates[case]


def paper_figure(measure: str, other: str) -> str:
    """The paper's figure for Ours against `other`: Fig. 8's reduction of E_vel or E_ori
    (`measure` "vel" or "ori"), or Table IV's survival gap in case x, y, z or their mean."""
    if measure in ("vel", "ori"):
        return f"{100 * paper.TRACKING_REDUCTIONS[(measure, other)]:.1f} % lower"
    return f"{100 * (paper_rate('ours', measure) - paper_rate(other, measure)):+.1f} pp"


def _survival(summary: dict, robots: int) -> list[dict]:
    """Survival robot by robot: robot r meets the same force sign and random draws under every
    method, so the counts are compared with the paired (McNemar) test."""
    out = []
    for other in ("dr", "ia", "oracle"):
        if other not in summary:
            continue
        for case in ("mean",) if other == "oracle" else ("x", "y", "z", "mean"):
            mine, theirs = (survived(summary[m], case, robots) for m in ("ours", other))
            k_ours, k_other, n = int(mine.sum()), int(theirs.sum()), mine.size
            wins, losses, verdict, p = survival_test(mine, theirs, other)
            where = "mean over the three cases" if case == "mean" else f"the {case} case"
            if other == "oracle":
                claim = f"Ours' survival is close to Oracle's, {where} (Table IV)"
            else:
                claim = f"Ours survives more often than {other.upper()}, {where} (Table IV)"
            only = f"{wins} vs {losses} survive with one only"
            gap = 100 * (k_ours - k_other) / n
            this_run = f"{gap:+.1f} pp ({k_ours} vs {k_other} of {n}; {only}; p = {p:.2g})"
            out.append(_claim(claim, paper_figure(case, other), this_run, verdict))
    return out


def _transient(summary: dict) -> list[dict]:
    """Drift: the peak planar speed of the robot-mean trace, tested robot by robot (each
    robot's own peak against the other method's robot r)."""
    out = []
    ours = summary["ours"]
    for base in ("dr", "ia"):
        if base in summary:
            other = summary[base]
            mine, theirs = ours["max_planar_speed_mps"], other["max_planar_speed_mps"]
            wins, losses = _robot_by_robot(
                ours["per_robot"]["peak_planar_speed_mps"],
                other["per_robot"]["peak_planar_speed_mps"],
                operator.lt,
            )
            verdict, p = _sign_verdict(wins, losses, mine < theirs)
            out.append(
                _claim(
                    f"Ours drifts less than {base.upper()} when pushed while standing (Fig. 9)",
                    "smaller oscillations (no figure)",
                    f"max planar speed {mine:.3f} vs {theirs:.3f} m/s; lower in {wins} of "
                    f"{wins + losses} robots (p = {p:.2g})",
                    verdict,
                )
            )
    return out


def _payload_walk(summary: dict) -> list[dict]:
    """The 8.5 kg body: height at 3 s and absolute pitch at 7.5 s of the robot-mean traces,
    tested robot by robot."""
    if "dr" not in summary:
        return []
    ours, dr = summary["ours"], summary["dr"]
    ref_ours, ref_dr = paper.PAYLOAD_WALK["ours"], paper.PAYLOAD_WALK["dr"]
    rows = (  # figure, its claim's word and name, Ours better when, shown as
        ("height_at_3s_m", "higher", "height at 3 s", operator.gt, lambda v: f"{100 * v:.1f}", " cm"),
        (
            "pitch_at_7p5s_deg",
            "flatter",
            "absolute pitch at 7.5 s",
            lambda a, b: abs(a) < abs(b),
            "{:.1f}".format,
            "°",
        ),
    )
    out = []
    for key, word, figure, better, shown, unit in rows:
        wins, losses = _robot_by_robot(ours["per_robot"][key], dr["per_robot"][key], better)
        verdict, p = _sign_verdict(wins, losses, better(ours[key], dr[key]))
        out.append(
            _claim(
                f"Ours carries the 8.5 kg payload {word} than DR, {figure} (Fig. 6)",
                f"{shown(ref_ours[key])} vs {shown(ref_dr[key])}{unit} (hardware)",
                f"{shown(ours[key])} vs {shown(dr[key])}{unit}; {word} in {wins} of {wins + losses} robots "
                f"(p = {p:.2g})",
                verdict,
            )
        )
    return out


def _training(rewards: dict[str, dict[str, float]]) -> list[dict]:
    """Final training rewards: a gap within the larger spread of the two windows is no clear
    difference (successive iterations are correlated, so no test). Runs whose command
    curricula ended at different scales earned their rewards on different commands (a
    narrower range is easier): not comparable."""
    ours = rewards["ours"]
    out = []
    for other in ("dr", "ia", "oracle"):
        if other not in rewards:
            continue
        theirs = rewards[other]
        gap = ours["mean"] - theirs["mean"]
        close = abs(gap) <= max(ours["std"], theirs["std"])
        if other == "oracle":
            claim, ref = "Ours' final training reward approaches Oracle's (Fig. 7)", "close (no figure)"
            verdict = HOLDS if close or gap > 0 else ORACLE_AHEAD
        else:
            claim, ref = f"Ours ends training with a higher reward than {other.upper()} (Fig. 7)", "higher"
            verdict = WITHIN_SPREAD if close else HOLDS if gap > 0 else REVERSED
        if ours["curriculum"] != theirs["curriculum"]:
            verdict = NOT_COMPARABLE
        this_run = (
            f"reward per step {ours['mean']:.4f} ± {ours['std']:.4f} vs {theirs['mean']:.4f} ± "
            f"{theirs['std']:.4f} (command curriculum {ours['curriculum']:g} vs {theirs['curriculum']:g})"
        )
        out.append(_claim(claim, ref, this_run, verdict))
    return out


def check(results: dict, survival_robots: int, rewards: dict[str, dict[str, float]]) -> list[dict]:
    """Every claim this run can check: `results` are the joined protocol results, `rewards`
    each method's final_reward (from its run's metrics.csv, where it has one)."""
    out = _training(rewards) if "ours" in rewards else []
    sections = {
        "tracking": _tracking,
        "survival": lambda result: _survival(result["summary"], survival_robots),
        "transient": lambda result: _transient(result["summary"]),
        "payload-walk": lambda result: _payload_walk(result["summary"]),
    }
    for name, section in sections.items():
        if "ours" in results.get(name, {}).get("summary", {}):
            out += section(results[name])
    return out
