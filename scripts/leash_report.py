"""Every leash path with and without the guidance layer, in the training physics and (guided)
in Menagerie's contact settings at dt 0.002 s; one report folder per trial and a summary table.

python scripts/leash_report.py checkpoints/ours docs/results/leash [--seconds 20] [--resume]

OUT/summary.json is written after each trial (`complete` false until the last). With --resume,
the trials it holds are kept where it was measured on the same checkpoint file with the same
--seconds, and only the others are run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from forceloco.deploy.export import runtime_for
from forceloco.deploy.leash_trial import leash_line, leash_trial, summarize, write_leash_report
from forceloco.eval.records import reusable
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
    parser.add_argument("--seconds", type=float, default=20.0, help="each trial, s")
    parser.add_argument("--resume", action="store_true", help="keep the trials already in OUT/summary.json")
    args = parser.parse_args()
    runtime = runtime_for(args.checkpoint)
    settings = {"seconds": args.seconds}
    saved = reusable(args.out / "summary.json", runtime.source, settings) if args.resume else None
    kept = {(r["path"], r["map"], r["physics"]): r for r in (saved or {}).get("trials", [])}
    if kept:
        print(f"{len(kept)} of {len(TRIALS)} trials kept from {args.out / 'summary.json'}")
    rows = []
    for path, mapping, physics in TRIALS:
        if (path, mapping, physics) in kept:
            rows.append(kept[path, mapping, physics])
            continue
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
        report = {"source": runtime.source, "settings": settings, "complete": done, "trials": rows}
        write_json(args.out / "summary.json", report)  # partial results kept
    text = table(rows)
    (args.out / "summary.md").write_text(text + "\n")
    print(text)


def table(rows: list[dict]) -> str:
    """The trials as a Markdown table (summary.md)."""
    lines = ["| path | map | physics | " + " | ".join(COLUMNS) + " |", "|" + "---|" * (3 + len(COLUMNS))]
    for r in rows:
        cells = [r.get(c, float("nan")) for c in COLUMNS]
        fmt = [f"{c:.2f}" if isinstance(c, float) else str(c) for c in cells]
        lines.append(f"| {r['path']} | {r['map']} | {r['physics']} | " + " | ".join(fmt) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
