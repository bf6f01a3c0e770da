"""Every leash path with and without the guidance layer, in the training physics and (guided)
in Menagerie's contact settings at dt 0.002 s; one report folder per trial and a summary table.

python scripts/leash_report.py checkpoints/ours docs/results/leash [--seconds 20]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from forceloco.deploy.export import runtime_for
from forceloco.deploy.leash_trial import leash_line, leash_trial, summarize, write_leash_report
from forceloco.interaction.guidance import PAPER, GuidanceConfig
from forceloco.interaction.tether import PATHS
from forceloco.results import write_json

TRIALS = [(path, "guided", "training") for path in PATHS]
TRIALS += [(path, "paper", "training") for path in PATHS]
TRIALS += [(path, "guided", "menagerie") for path in PATHS]
COLUMNS = ("heading_rmse_deg", "yaw_sign_changes_per_s", "stop_speed_max_mps", "force_rmse_n", "fell")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--seconds", type=float, default=20.0)
    args = parser.parse_args()
    runtime = runtime_for(args.checkpoint)
    rows = []
    for path, mapping, physics in TRIALS:
        guidance = PAPER if mapping == "paper" else GuidanceConfig()
        contacts, dt = ("training", 0.005) if physics == "training" else ("menagerie", 0.002)
        result = leash_trial(runtime, path, args.seconds, contacts, dt, guidance=guidance)
        folder = args.out / f"{path}_{mapping}_{physics}"
        if physics == "training":
            title = f"leash {path}, {mapping} map, {physics} physics"
            summary = write_leash_report(result, folder, title, runtime.source)
        else:
            summary = summarize(result)
        rows.append({"path": path, "map": mapping, "physics": physics, **summary})
        print(leash_line(f"{path} {mapping} {physics}", summary), flush=True)
        done = len(rows) == len(TRIALS)
        report = {"source": runtime.source, "seconds": args.seconds, "complete": done, "trials": rows}
        write_json(args.out / "summary.json", report)  # partial results kept
    lines = ["| path | map | physics | " + " | ".join(COLUMNS) + " |", "|" + "---|" * (3 + len(COLUMNS))]
    for r in rows:
        cells = [r.get(c, float("nan")) for c in COLUMNS]
        fmt = [f"{c:.2f}" if isinstance(c, float) else str(c) for c in cells]
        lines.append(f"| {r['path']} | {r['map']} | {r['physics']} | " + " | ".join(fmt) + " |")
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
