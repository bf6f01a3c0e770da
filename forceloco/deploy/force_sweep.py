"""The sim-to-sim force sweep: one exported model, walking and standing under a constant force
of ±10, ±30 and ±50 N along each base axis (and with no force), in the training physics and in
Menagerie's contact settings at dt 0.002 s. Its bars (docs/deployment.md#sim-to-sim): in
Menagerie, the worst force RMSE ≤ 4 N, the no-load walking bias ≤ 1.5 N per axis, no falls."""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from forceloco.deploy.runtime import Runtime
from forceloco.deploy.sim_to_sim import PHYSICS, sim_to_sim
from forceloco.progress import bars

MAGNITUDES = (10.0, 30.0, 50.0)  # N
MOTIONS = {"standing": (0.0, 0.0, 0.0), "walking": (1.0, 0.0, 0.0)}  # command v_x, v_y, ω_z
WORST_RMSE_MAX = 4.0  # N, Menagerie physics, every case
WALKING_BIAS_MAX = 1.5  # N per base axis, Menagerie physics, walking with no force
SECONDS = 10.0  # each case, s (the default; the acceptance's bars are judged on this or longer)


def cases() -> list[tuple[str, str, np.ndarray]]:
    """(motion, label, force (3,) N base frame) of every case, no-load first per motion."""
    out = []
    for motion in MOTIONS:
        out.append((motion, "no force", np.zeros(3)))
        for a, axis in enumerate("xyz"):
            for sign in (1.0, -1.0):
                for magnitude in MAGNITUDES:
                    force = np.zeros(3)
                    force[a] = sign * magnitude
                    out.append((motion, f"{'+' if sign > 0 else '−'}{magnitude:g} N {axis}", force))
    return out


def sweep(runtime: Runtime, seconds: float = SECONDS, progress: bool = True) -> dict:
    """Every case in both physics: per-case summaries, and per physics the worst force RMSE,
    the no-load walking bias per axis, the falls, and whether Menagerie meets the bars."""
    rows = []
    for motion, label, force in tqdm(cases(), disable=not bars(progress), unit="case", leave=False):
        figures = sim_to_sim(runtime, seconds, np.asarray(MOTIONS[motion]), force_base=force)
        rows.append({"motion": motion, "case": label, "force_n": force.tolist(), **figures})
    summary = {}
    for physics in PHYSICS:
        no_load = next(r[physics] for r in rows if r["motion"] == "walking" and not any(r["force_n"]))
        summary[physics] = {
            "worst_force_rmse_n": max(r[physics]["force_rmse_n"] for r in rows),
            "walking_bias_n": [no_load[f"force_bias_{axis}_n"] for axis in "xyz"],
            "falls": sum(bool(r[physics]["fell"]) for r in rows),
        }
    menagerie = summary["menagerie"]
    passed = {
        "worst_force_rmse": menagerie["worst_force_rmse_n"] <= WORST_RMSE_MAX,
        "walking_bias": max(abs(b) for b in menagerie["walking_bias_n"]) <= WALKING_BIAS_MAX,
        "no_falls": menagerie["falls"] == 0,
    }
    return {
        "commands": MOTIONS,
        "rows": rows,
        "summary": summary,
        "bars": {"worst_force_rmse_n": WORST_RMSE_MAX, "walking_bias_n": WALKING_BIAS_MAX},
        "pass": passed,
    }


def table(result: dict) -> str:
    """The sweep as a Markdown table (force RMSE and falls in both physics) and its verdict."""
    lines = [
        "| motion | force (base frame) | RMSE training (N) | RMSE Menagerie (N) | E_vel training | "
        "E_vel Menagerie | fell |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        t, m = r["training"], r["menagerie"]
        fell = ", ".join(p for p in PHYSICS if r[p]["fell"]) or "no"
        lines.append(
            f"| {r['motion']} | {r['case']} | {t['force_rmse_n']:.2f} | {m['force_rmse_n']:.2f} | "
            f"{t['e_vel']:.3f} | {m['e_vel']:.3f} | {fell} |"
        )
    s = result["summary"]["menagerie"]
    bias = ", ".join(f"{b:+.2f}" for b in s["walking_bias_n"])
    lines += [
        "",
        f"Menagerie: worst force RMSE {s['worst_force_rmse_n']:.2f} N (bar ≤ {WORST_RMSE_MAX:g}), "
        f"no-load walking bias x, y, z {bias} N (bar ≤ {WALKING_BIAS_MAX:g}), falls {s['falls']}; "
        f"pass: {', '.join(f'{k} {v}' for k, v in result['pass'].items())}",
    ]
    return "\n".join(lines)
