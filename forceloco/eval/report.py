"""report.md: the paper's tables reproduced, with a "paper vs this run" column."""

from __future__ import annotations

from pathlib import Path

from forceloco.eval import claims, paper, rollout


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.2f} %"


def _n(x: float | None, unit: str = "N", digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f} {unit}"


def _table(title: str, header: list[str], rows: list[list[str]], note: str = "") -> list[str]:
    lines = [f"## {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return [*lines, "", *([note, ""] if note else [])]


def _force(r: dict) -> list[str]:
    lo, hi = paper.FORCE_TEMPORAL_MEAN_RANGE_N
    rows = [
        [
            m,
            f"{s['temporal_mean_min_n']:.2f}–{s['temporal_mean_max_n']:.2f} N",
            _n(s["e_force_n"]),
            f"{lo}–{hi} N",
        ]
        for m, s in r["summary"].items()
    ]
    header = ["method", "temporal-mean d_force over 63 conditions", "pooled E_force", "paper (Ours)"]
    return _table("Q1 force estimation sweep (Fig. 3)", header, rows)


def _tracking(r: dict) -> list[str]:
    summ = r["summary"]
    rows = [[m, f"{s['e_vel']:.4f}", f"{s['e_ori']:.4f}", str(s["falls"])] for m, s in summ.items()]
    lines = _table("Q2 tracking sweep (Fig. 8)", ["method", "E_vel", "E_ori", "falls"], rows)
    red = []
    for key, value in summ.get("ours", {}).items():
        if key.startswith("reduction_"):
            _, metric, _, base = key.split("_")
            red.append([f"{metric} vs {base}", _pct(value), _pct(paper.TRACKING_REDUCTIONS[(metric, base)])])
    if red:
        lines += _table("Q2 relative reductions of Ours", ["score", "this run", "paper"], red)
    return lines


def _survival(r: dict) -> list[str]:
    rows = []
    for m, s in r["summary"].items():
        p = paper.SURVIVAL.get(m)
        ref = " / ".join(_pct(p[a]) for a in "xyz") if p else "–"
        ci = s.get("ci95", {})

        def cell(axis: str, s=s, ci=ci) -> str:
            if axis not in ci:
                return _pct(s[axis])
            return f"{_pct(s[axis])} [{_pct(ci[axis][0])}, {_pct(ci[axis][1])}]"

        down = s.get("down")
        down_cell = " / ".join(_pct(down[a]) for a in "xyz") if down else "–"
        signs = s.get("by_sign")
        sign_cell = (
            " · ".join(f"{_pct(signs[a]['+'])} / {_pct(signs[a]['-'])}" for a in "xyz") if signs else "–"
        )
        rows.append([m, cell("x"), cell("y"), cell("z"), _pct(s["mean"]), sign_cell, down_cell, ref])
    note = (
        f"Paper means: Ours {_pct(paper.SURVIVAL_MEAN['ours'])}, DR {_pct(paper.SURVIVAL_MEAN['dr'])}. "
        "Brackets: 95 % Wilson intervals. + / − sign: the survival of the robots whose force "
        "pointed along the base axis and against it (+x pushes forward, −x pulls back; about half "
        "the robots each). Down: survived, but kept the base below "
        f"{rollout.DOWN_HEIGHT_M} m for over {rollout.DOWN_S:g} s (lying on its legs; counted as survived)."
    )
    header = [
        "method",
        "80 N x",
        "60 N y",
        "80 N z",
        "mean",
        "+ / − sign, x · y · z",
        "down x / y / z",
        "paper x / y / z",
    ]
    return _table("Survival (Table IV)", header, rows, note)


def _transient(r: dict) -> list[str]:
    rows = []
    for m, s in r["summary"].items():
        rise = " / ".join(_n(s.get(f"rise_time_{a}_s"), "s") for a in "xyz")
        rows.append(
            [m, _n(s["max_planar_speed_mps"], "m/s", 3), rise, _n(s.get("steady_rmse_n")), str(s["falls"])]
        )
    header = ["method", "max planar speed", "90 % rise x / y / z", "steady RMSE", "falls"]
    note = f"Paper: ≈ {paper.RESPONSE_TIME_S:.0f} s response on hardware."
    return _table("Transient response (Fig. 9)", header, rows, note)


def _payload(r: dict) -> list[str]:
    rows = []
    for m, s in r["summary"].items():
        est, ref = s.get("estimate_steady_n"), s.get("contact_estimate_steady_n")
        rise = f"{_n(s.get('rise_time_on_s'), 's')} / {_n(s.get('rise_time_off_s'), 's')}"
        rows.append(
            [
                m,
                _n(est[2] if est else None),
                _n(ref[2] if ref else None),
                rise,
                f"{paper.PAYLOAD_STEADY_Z_N} N",
            ]
        )
    header = ["method", "steady z estimate", "contact-force reference", "rise on / off", "paper (hardware)"]
    return _table("5 kg payload (Fig. 4), reference −49 N", header, rows)


def _pulls(r: dict) -> list[str]:
    rows = []
    for m, s in r["summary"].items():
        ref = f"{_n(s.get('contact_estimate_x_n'))} / {_n(s.get('contact_estimate_y_n'))}"
        hw = f"{paper.PULL_STEADY_N['x']} / {paper.PULL_STEADY_N['y']} N"
        rows.append([m, _n(s.get("estimate_x_n")), _n(s.get("estimate_y_n")), ref, hw])
    header = ["method", "x estimate", "y estimate", "contact-force reference x / y", "paper (hardware)"]
    return _table("Horizontal pulls (Fig. 5), references −41 N (x), −45 N (y)", header, rows)


def _payload_walk(r: dict) -> list[str]:
    rows = []
    for m, s in r["summary"].items():
        p = paper.PAYLOAD_WALK.get(m)
        ref = f"{100 * p['height_at_3s_m']:.1f} cm, {p['pitch_at_7p5s_deg']}°" if p else "–"
        rows.append(
            [m, f"{100 * s['height_at_3s_m']:.1f} cm", f"{s['pitch_at_7p5s_deg']:.1f}°", str(s["falls"]), ref]
        )
    header = ["method", "height at 3 s", "pitch at 7.5 s", "falls", "paper (hardware)"]
    note = "Pitch sign here: positive is nose down (rotation about base +y)."
    return _table("8.5 kg payload body (Fig. 6)", header, rows, note)


SECTIONS = {
    "force": _force,
    "tracking": _tracking,
    "survival": _survival,
    "transient": _transient,
    "payload": _payload,
    "pulls": _pulls,
    "payload-walk": _payload_walk,
}


def _claims(checked: list[dict]) -> list[str]:
    rows = [[c["claim"], c["paper"], c["this_run"], c["verdict"]] for c in checked]
    held = sum(c["verdict"] == claims.HOLDS for c in checked)
    note = (
        f"{held} of {len(checked)} claims hold here. Holds: Ours ahead (for Oracle: not clearly behind)"
        "; reversed: the other method ahead. Survival is compared robot by robot with the exact "
        f"McNemar test at {claims.ALPHA:g} (robot r meets the same force sign and random draws "
        "under every method; pp: percentage points); drift and the payload body robot by robot "
        "with the sign test (each robot's figure against the other method's robot r); E_vel and "
        "E_ori with the sign test over the force conditions (Ours' score against the other's, "
        f"condition by condition); a count must also agree with the headline figure. Training "
        f"rewards (mean ± standard deviation over the last {claims.FINAL_ITERATIONS} iterations) "
        "differ when the gap exceeds the larger spread, and are not comparable when the two runs' "
        "command curricula ended at different scales."
    )
    header = ["the paper's claim", "paper", "this run", "verdict"]
    return _table("The paper's comparisons, checked", header, rows, note)


def render(
    results: dict[str, dict], budget: dict[str, dict], settings: dict, command: str, checked: list[dict]
) -> str:
    """The report: settings, the command that remakes it, each checkpoint's budget and the code
    versions, CPUs and evaluation time its results came from, the paper's comparative claims as `checked` here
    (claims.check), then a section per protocol and the figures."""
    lines = [
        "# forceloco evaluation report",
        "",
        f"Robots per condition: {settings['robots']} (paper: {paper.SWEEP_ROBOTS}); survival robots per "
        f"case: {settings['survival_robots']} (paper: {paper.SURVIVAL_ROBOTS}); "
        f"rollouts {settings['seconds']:.0f} s; "
        f"seed {settings['seed']}"
        + ("" if settings.get("friction") is None else f"; friction {settings['friction']:g} (§IV-B: 0.7)")
        + ". Simulated in MuJoCo (the paper used Isaac Gym).",
        "",
        f"Made with `{command}` (`--resume` keeps the parts already made).",
        "",
        "| method | checkpoint | code | machine | evaluation time | training budget |",
        "|---|---|---|---|---|---|",
        *(
            f"| {m} | {b['checkpoint']} | {b['code']} | {b['machine']} | {b['wall']} | {b['budget']} |"
            for m, b in budget.items()
        ),
        "",
        *(_claims(checked) if checked else []),
    ]
    for name, section in SECTIONS.items():
        if name in results:
            lines += section(results[name])
    lines += ["## Figures", ""]
    lines += [f"![{p.stem}]({p.name})" for p in sorted(Path(settings["out"]).glob("*.png"))]
    return "\n".join(lines) + "\n"
