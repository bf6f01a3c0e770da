"""The recipe's targets (docs/training.md, "Weight averaging") met or missed by one or more
shipped folders, from the files `scripts/acceptance.sh` wrote in each folder's acceptance/: a
Markdown table with a column per folder (a met bar in bold) and the count of bars met.

A bar is judged only on its protocol's counts or more (`PROTOCOL`: `forceloco check`'s
defaults, Table IV's 1024 robots per case, 10 s per sweep case); a figure measured on fewer
robots or seconds, or with the true estimates given to the actor, is shown as not judged.

python scripts/acceptance_table.py checkpoints/ours runs/ours_p5_s7/final [--json T.json] [--md T.md]
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from forceloco.deploy import force_sweep
from forceloco.deploy.force_sweep import WALKING_BIAS_MAX, WORST_RMSE_MAX  # the sweep's own bars
from forceloco.eval import paper
from forceloco.eval.settings import CheckSettings, Settings
from forceloco.results import read_json, write_json

E_VEL_MAX = 0.06  # `forceloco check`: pooled tracking score over the full command ranges
CHECK_FALLS_MAX = 0  # `forceloco check`: falls of its walking robots
FORCE_RMSE_MAX = 3.0  # N, `forceloco check`: every ±30 N standing case
SURVIVAL_MEAN_MIN = 0.946  # Table IV (1024 robots per case): the paper's Ours, mean of x / y / z
SURVIVAL_CASE_MIN = 0.90  # Table IV: each of x / y / z
CHECK = CheckSettings()
EVALUATION = Settings()  # its rollouts: the paper's 30 s
PROTOCOL = {  # the least each measurement's settings must be for its bars to be judged
    "check": {"robots": CHECK.robots, "seconds": CHECK.seconds},
    "force": {"force_robots": CHECK.force_robots, "force_seconds": CHECK.force_seconds},
    "survival": {"survival_robots": paper.SURVIVAL_ROBOTS, "seconds": EVALUATION.seconds},
    "sweep": {"seconds": force_sweep.SECONDS},
}
FILES = {  # what each figure is read from, under <folder>/acceptance/
    "check": "check.json",
    "sweep": "sweep.json",
    "survival": "survival/summary.json",
    "spread": "spread/spread.json",
}


@dataclass(frozen=True)
class Target:
    """One row: its label, its bar in words, the figure in words and whether it meets the bar
    (None: reported, no bar), both read from the loaded acceptance files."""

    label: str
    bar: str
    figure: Callable[[dict], str]
    met: Callable[[dict], bool | None]
    protocol: str | None = None  # the PROTOCOL entry its figure must be measured with


def _minus(text: str) -> str:
    """`text` with the typographic minus of the documents' tables."""
    return text.replace("-", "−")


def _worst(rmse: dict[str, float]) -> tuple[str, float]:
    case = max(rmse, key=rmse.get)
    return _minus(case), rmse[case]


def _survival(files: dict) -> dict[str, float]:
    (rates,) = files["survival"]["variants"].values()
    return rates["survival"]


def _fall_figure(check: dict) -> str:
    walking = check["walking"]
    after = sorted(f["since_command_change_s"] for f in walking["fall_details"])
    when = f" ({', '.join(f'{s:.2f}' for s in after)} s after a command change)" if after else ""
    return f"{walking['falls']}{when}"


def _span(low: float, high: float, fmt: str) -> str:
    """The range low–high, or one figure where both ends print the same."""
    low, high = format(low, fmt), format(high, fmt)
    return low if low == high else f"{low}–{high}"


def _spread_figure(spread: dict | None) -> str:
    if spread is None:
        return "not measured"
    s = spread["spread"]
    mean = s["survival_mean"]
    parts = [f"survival mean {_span(100 * mean['min'], 100 * mean['max'], '.1f')} %"]
    parts.append(f"E_vel {_span(s['E_vel']['min'], s['E_vel']['max'], '.3f')}")
    if "force_rmse_worst" in s:
        rmse = s["force_rmse_worst"]
        parts.append(f"worst ±30 N RMSE {_span(rmse['min'], rmse['max'], '.2f')} N")
    return ", ".join(parts)


def _menagerie(files: dict) -> dict:
    return files["sweep"]["summary"]["menagerie"]


def _worst_sweep_case(sweep: dict) -> str:
    row = max(sweep["rows"], key=lambda r: r["menagerie"]["force_rmse_n"])
    return f"{row['motion']}, {row['case']}"


TARGETS = (
    Target(
        "`forceloco check` E_vel",
        f"≤ {E_VEL_MAX:g}",
        lambda f: f"{f['check']['walking']['e_vel']:.3f}",
        lambda f: f["check"]["walking"]["e_vel"] <= E_VEL_MAX,
        "check",
    ),
    Target(
        "falls in `forceloco check`",
        f"{CHECK_FALLS_MAX}",
        lambda f: _fall_figure(f["check"]),
        lambda f: f["check"]["walking"]["falls"] <= CHECK_FALLS_MAX,
        "check",
    ),
    Target(
        "worst force RMSE at ±30 N",
        f"≤ {FORCE_RMSE_MAX:g} N",
        lambda f: "{1:.2f} N ({0})".format(*_worst(f["check"]["force"]["force_rmse_n"])),
        lambda f: _worst(f["check"]["force"]["force_rmse_n"])[1] <= FORCE_RMSE_MAX,
        "force",
    ),
    Target(
        "Table IV survival, 80 N x / 60 N y / 80 N z",
        f"each ≥ {100 * SURVIVAL_CASE_MIN:g} %",
        lambda f: " / ".join(f"{100 * _survival(f)[k]:.1f}" for k in "xyz") + " %",
        lambda f: min(_survival(f)[k] for k in "xyz") >= SURVIVAL_CASE_MIN,
        "survival",
    ),
    Target(
        "Table IV survival, mean",
        f"≥ {100 * SURVIVAL_MEAN_MIN:g} %",
        lambda f: f"{100 * _survival(f)['mean']:.1f} %",
        lambda f: _survival(f)["mean"] >= SURVIVAL_MEAN_MIN,
        "survival",
    ),
    Target(
        "Menagerie sweep: worst force RMSE",
        f"≤ {WORST_RMSE_MAX:g} N",
        lambda f: f"{_menagerie(f)['worst_force_rmse_n']:.2f} N ({_worst_sweep_case(f['sweep'])})",
        lambda f: f["sweep"]["pass"]["worst_force_rmse"],
        "sweep",
    ),
    Target(
        "Menagerie sweep: no-load walking bias x / y / z",
        f"≤ {WALKING_BIAS_MAX:g} N",
        lambda f: _minus(" / ".join(f"{b:+.2f}" for b in _menagerie(f)["walking_bias_n"])) + " N",
        lambda f: f["sweep"]["pass"]["walking_bias"],
        "sweep",
    ),
    Target(
        "Menagerie sweep: falls",
        "0",
        lambda f: f"{_menagerie(f)['falls']} in {len(f['sweep']['rows'])} cases",
        lambda f: f["sweep"]["pass"]["no_falls"],
        "sweep",
    ),
    Target(
        "spread over the run's last five checkpoints",
        "reported",
        lambda f: _spread_figure(f["spread"]),
        lambda f: None,
    ),
)


def load(folder: Path) -> dict:
    """The acceptance files of a shipped folder, and under "settings" what each was measured
    with (`measured_with`); the spread may be absent (None), the others must exist (SystemExit
    naming the missing file and the script that writes it)."""
    files = {}
    for key, name in FILES.items():
        path = folder / "acceptance" / name
        if not path.is_file():
            if key == "spread":
                files[key] = None
                continue
            raise SystemExit(f"{path} is missing: run `bash scripts/acceptance.sh RUN {folder}` first")
        files[key] = json.loads(path.read_text())
    (variant,) = files["survival"]["variants"]
    part = read_json(folder / "acceptance" / "survival" / "survival" / f"{variant}.json") or {}
    files["settings"] = measured_with(files, part.get("settings", {}))
    return files


def measured_with(files: dict, survival: dict) -> dict[str, dict]:
    """Per PROTOCOL entry, the settings its figures were measured with: a check from before
    check.json recorded them counts at `forceloco check`'s defaults, a survival part that
    holds none at the summary's robot count and the evaluation's default length; and whether
    the actor was given the true estimates (then nothing of the check is judged)."""
    check = {**asdict(CHECK), **files["check"].get("settings", {})}
    sweep = files["sweep"]
    return {
        "check": {k: check[k] for k in PROTOCOL["check"]} | {"true_estimates": check["true_estimates"]},
        "force": {k: check[k] for k in PROTOCOL["force"]} | {"true_estimates": check["true_estimates"]},
        "survival": {
            "survival_robots": files["survival"]["robots"]["survival"],
            "seconds": survival.get("seconds", EVALUATION.seconds),
        },
        "sweep": {"seconds": sweep.get("settings", {}).get("seconds", sweep.get("seconds"))},
    }


def short_of(protocol: str, settings: dict) -> str | None:
    """Why figures measured with `settings` are not judged against `protocol`'s bars, or None."""
    if settings.get("true_estimates"):
        return "the actor was given the true estimates"
    short = [
        f"{k} not recorded" if settings[k] is None else f"{k} {settings[k]:g} < {least:g}"
        for k, least in PROTOCOL[protocol].items()
        if settings[k] is None or settings[k] < least
    ]
    return ", ".join(short) or None


def assess(files: dict) -> dict:
    """{"rows": [{"target", "bar", "figure", "met"}], "met": bars met, "bars": bars judged,
    "not_judged": bars not judged (measured short of their protocol), "settings", "source"}."""
    rows = []
    for t in TARGETS:
        row = {"target": t.label, "bar": t.bar, "figure": t.figure(files), "met": t.met(files)}
        why = short_of(t.protocol, files["settings"][t.protocol]) if t.protocol else None
        if why:
            row |= {"figure": f"{row['figure']} (not judged: {why})", "met": None}
        rows.append(row)
    barred = [r["met"] for r in rows if r["met"] is not None]
    return {
        "rows": rows,
        "met": sum(barred),
        "bars": len(barred),
        "not_judged": sum(t.protocol is not None for t in TARGETS) - len(barred),
        "settings": files["settings"],
        "source": files["check"].get("source"),
    }


def table(assessed: dict[str, dict]) -> str:
    """A Markdown table: a row per target, a column per folder, met figures in bold."""
    names = list(assessed)
    lines = ["| target | " + " | ".join(names) + " | bar |", "|---" * (len(names) + 2) + "|"]
    for i, target in enumerate(TARGETS):
        cells = []
        for name in names:
            row = assessed[name]["rows"][i]
            cells.append(f"**{row['figure']}**" if row["met"] else row["figure"])
        lines.append(f"| {target.label} | " + " | ".join(cells) + f" | {target.bar} |")
    met = [
        f"{a['met']} of {a['bars']}" + (f" ({a['not_judged']} not judged)" if a["not_judged"] else "")
        for a in assessed.values()
    ]
    lines.append("| bars met | " + " | ".join(met) + " | |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("folders", type=Path, nargs="+", help="shipped folders with an acceptance/")
    parser.add_argument("--json", type=Path, help="write the assessment as JSON")
    parser.add_argument("--md", type=Path, help="write the table as Markdown")
    args = parser.parse_args()
    assessed = {str(folder): assess(load(folder)) for folder in args.folders}
    text = table(assessed)
    if args.json:
        write_json(args.json, {"targets": assessed})
    if args.md:
        args.md.parent.mkdir(parents=True, exist_ok=True)
        args.md.write_text(text)
    print(text, end="")


if __name__ == "__main__":
    main()
