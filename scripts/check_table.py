"""A run's checks over its training, as one Markdown table: a column per iteration from the
`forceloco check --json` files (`check_<iter>.json`) in a folder, with Table IV survival where a
`survival_<iter>.json` (the `summary.json` of `forceloco evaluate --protocol survival`) sits
beside them. Every figure in the table is read from those files.

python scripts/check_table.py runs/ours_cpu_s8/checks [--from 1200] [--md T.md]
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

CASES = ("x", "y", "z")


def iteration_files(folder: Path, prefix: str) -> dict[int, Path]:
    """{iteration: path} of the files `<prefix>_<iteration>.json` in `folder`."""
    found = {}
    for path in folder.glob(f"{prefix}_*.json"):
        if match := re.fullmatch(rf"{prefix}_(\d+)\.json", path.name):
            found[int(match[1])] = path
    return found


def column(check: dict, survival: dict | None) -> dict[str, str]:
    """One iteration's cells: E_vel, falls, worst ±30 N force RMSE (N) and, if measured,
    survival per case and its mean (%) with the robots per case."""
    walking = check["walking"]
    rmse = check["force"]["force_rmse_n"]  # None for a variant without a force estimate (DR, IA)
    worst = max(rmse.values()) if rmse else None
    cells = {
        "E_vel": f"{walking['e_vel']:.3f}",
        "falls": str(walking["falls"]),
        "worst ±30 N RMSE": "–" if worst is None else f"{worst:.2f} N",
        "survival x / y / z (mean)": "",
    }
    if survival is not None:
        (only,) = survival["variants"].values()
        rates = only["survival"]
        cases = " / ".join(f"{100 * rates[c]:.1f}" for c in CASES)
        cells["survival x / y / z (mean)"] = (
            f"{cases} % ({100 * rates['mean']:.1f} %, {survival['robots']['survival']} per case)"
        )
    return cells


def table(folder: Path, first: int = 0) -> str:
    """The Markdown table of the checks in `folder` from iteration `first` on."""
    checks = {
        i: json.loads(path.read_text())
        for i, path in sorted(iteration_files(folder, "check").items())
        if i >= first
    }
    if not checks:
        raise SystemExit(f"no check_<iteration>.json from iteration {first} on in {folder}")
    survivals = iteration_files(folder, "survival")
    columns = {
        i: column(check, json.loads(survivals[i].read_text()) if i in survivals else None)
        for i, check in checks.items()
    }
    rows = list(next(iter(columns.values())))
    if not any(c["survival x / y / z (mean)"] for c in columns.values()):
        rows.remove("survival x / y / z (mean)")
    # a check file written before the JSON held its settings does not say its robot count
    robots = {check.get("settings", {}).get("robots") for check in checks.values()}
    labels = {"falls": f"falls in {robots.pop()}" if len(robots) == 1 and None not in robots else "falls"}
    lines = ["| iteration | " + " | ".join(str(i) for i in columns) + " |"]
    lines.append("|---" * (len(columns) + 1) + "|")
    for row in rows:
        lines.append(f"| {labels.get(row, row)} | " + " | ".join(c[row] for c in columns.values()) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="folder of check_<iter>.json (and survival_<iter>.json)")
    parser.add_argument("--from", dest="first", type=int, default=0, help="first iteration to list")
    parser.add_argument("--md", type=Path, help="also write the table to this file")
    args = parser.parse_args()
    text = table(args.folder, args.first)
    print(text, end="")
    if args.md:
        args.md.write_text(text)


if __name__ == "__main__":
    main()
