"""Split leash trials' heading error into its mean (a steady lag or lead) and its spread,
beside the estimated pull direction's error and the yaw-rate noise, from their leash.csv
files (what `forceloco leash` and scripts/leash_report.py write).

python scripts/leash_heading_split.py docs/results/leash_guidance/circle_guided_training/leash.csv [...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from forceloco.deploy.leash_trial import SETTLE_S, THRESHOLD, heading_terms, read_csv

HEADER = (
    "| trial | heading error mean ± std | pull | direction error mean ± std | yaw rate std | ω_z cmd std |"
)


def split(path: Path) -> dict[str, float]:
    """heading_terms over the trial's ticks from SETTLE_S on, with the mean planar pull (N) and
    the std of the measured yaw rate and of the yaw-rate command (rad/s) over its taut ticks."""
    result = read_csv(path)
    after = result["t"] >= SETTLE_S
    pull = np.hypot(*result["force_true"][:, :2].T)
    taut = after & (pull > THRESHOLD)
    return {
        **heading_terms(result, after),
        "pull_mean_n": float(pull[taut].mean()),
        "yaw_rate_std_radps": float(result["yaw_rate"][taut].std()),
        "yaw_command_std_radps": float(result["command"][taut, 2].std()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("csv", type=Path, nargs="+", help="leash.csv files")
    args = parser.parse_args()
    for path in args.csv:
        if not path.is_file():
            parser.error(f"no file {path}: give a trial's leash.csv")
    print(HEADER)
    print("|---|---|---|---|---|---|")
    for path in args.csv:
        s = split(path)
        print(
            f"| {path.parent.name or path} "
            f"| {s['heading_error_mean_deg']:.1f}° ± {s['heading_error_std_deg']:.1f}° "
            f"| {s['pull_mean_n']:.1f} N "
            f"| {s['direction_error_mean_deg']:.1f}° ± {s['direction_error_std_deg']:.1f}° "
            f"| {s['yaw_rate_std_radps']:.2f} rad/s | {s['yaw_command_std_radps']:.2f} rad/s |"
        )


if __name__ == "__main__":
    main()
