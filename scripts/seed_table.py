"""The comparison's headline figures over every trained seed: E_vel, E_ori (Fig. 8's tracking
sweep) and Table IV survival of each checkpoint found in the given comparison folders, each
variant's seed mean and range (survival pooled over its seeds' robots, with a 95 % Wilson
interval), and each of Ours' claims tested on every pairing of an Ours seed with a baseline
seed, as the single-seed report tests it (sign test over the force conditions, McNemar over
the robots; docs/evaluation.md). A claim that holds on one pairing and not on another is a
claim the seeds do not settle.

The folders are `forceloco evaluate` outputs (their `tracking/` and `survival/` records, which
name each checkpoint file and its SHA-256); a checkpoint's variant and seed come from the
`config.json` beside it. Records of one checkpoint in several folders count once; all records
of a protocol must share their settings (robots, seconds, friction cone, evaluation seed).

python scripts/seed_table.py docs/results/comparison runs/ia_cpu_s8/final/comparison_ours_s8 \
    [--out docs/results/seeds]
"""

from __future__ import annotations

import argparse
import itertools
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from forceloco.eval import claims, metrics
from forceloco.results import read_json, write_json

PROTOCOLS = ("tracking", "survival")
CASES = ("x", "y", "z", "mean")
BASELINES = ("dr", "ia", "oracle")
VARIANTS = ("ours", *BASELINES)


@dataclass(frozen=True)
class Trained:
    """One checkpoint's records: its variant and training seed (from its config.json), the
    file it was measured from, and each protocol's summary and rows for its method."""

    variant: str
    seed: int
    checkpoint: str
    sha256: str
    tracking: dict  # {"summary": {"e_vel", "e_ori", "falls"}, "rows": [...]}
    survival: dict  # {"x", "y", "z", "mean", "survived": {case: packed robots}, ...}


def _fail(message: str) -> None:
    raise SystemExit(f"seed_table: {message}")


def collect(folders: list[Path], root: Path = Path(".")) -> tuple[list[Trained], dict[str, dict]]:
    """Every checkpoint with both protocols' records in `folders`, sorted by variant and seed,
    and each protocol's settings; checkpoint paths in the records are relative to `root`."""
    found: dict[str, dict] = {}  # sha256 -> {"checkpoint", protocol: part}
    settings: dict[str, tuple[Path, dict]] = {}
    for folder in folders:
        if not any((folder / p).is_dir() for p in PROTOCOLS):
            _fail(f"{folder} holds no tracking/ or survival/ records: pass `forceloco evaluate` outputs")
    for folder, protocol in itertools.product(folders, PROTOCOLS):
        for path in sorted((folder / protocol).glob("*.json")):
            record = read_json(path)
            if not isinstance(record, dict) or "part" not in record:
                _fail(f"{path} is not a measured record (cut off or made by other code): evaluate again")
            first = settings.setdefault(protocol, (path, record["settings"]))
            if record["settings"] != first[1]:
                _fail(f"{path} and {first[0]} were measured with other settings: evaluate both alike")
            method, part = path.stem, record["part"]
            entry = found.setdefault(
                record["source"]["sha256"], {"checkpoint": record["source"]["checkpoint"]}
            )
            entry.setdefault(protocol, {"summary": part["summary"][method], "rows": part.get("rows", [])})
            entry.setdefault("method", method)
    trained = []
    for sha, entry in found.items():
        lacking = [p for p in PROTOCOLS if p not in entry]
        if lacking:
            _fail(f"{entry['checkpoint']} has no {' or '.join(lacking)} record in these folders")
        config_path = root / Path(entry["checkpoint"]).parent / "config.json"
        config = read_json(config_path)
        if not isinstance(config, dict):
            _fail(f"{config_path} is missing: a checkpoint's variant and seed are read from it")
        if config["variant"] != entry["method"]:
            _fail(
                f"{entry['checkpoint']} is a {config['variant']} checkpoint, evaluated as {entry['method']}"
            )
        trained.append(
            Trained(
                config["variant"],
                int(config["seed"]),
                entry["checkpoint"],
                sha,
                entry["tracking"],
                entry["survival"]["summary"],
            )
        )
    trained.sort(key=lambda t: (VARIANTS.index(t.variant), t.seed))
    for a, b in itertools.pairwise(trained):
        if (a.variant, a.seed) == (b.variant, b.seed):
            _fail(f"{a.checkpoint} and {b.checkpoint} are both {a.variant} seed {a.seed}: pass one per seed")
    if not any(t.variant == "ours" for t in trained):
        _fail("no Ours checkpoint among the records: the claims compare Ours with the others")
    return trained, {p: s for p, (_, s) in settings.items()}


def _variant_row(runs: list[Trained], robots: int) -> dict:
    """A variant over its seeds: E_vel and E_ori mean and range, survival pooled over robots."""
    row: dict = {"seeds": [t.seed for t in runs]}
    for metric in ("e_vel", "e_ori"):
        values = [t.tracking["summary"][metric] for t in runs]
        row[metric] = {"mean": float(np.mean(values)), "min": min(values), "max": max(values)}
    row["survival"] = {}
    for case in CASES:
        alive = np.concatenate([claims.survived(t.survival, case, robots) for t in runs])
        k, n = int(alive.sum()), alive.size
        rates = [t.survival[case] for t in runs]
        row["survival"][case] = {
            "rate": k / n,
            "robots": n,
            "ci95": list(metrics.wilson_interval(k, n)),
            "min": min(rates),
            "max": max(rates),
        }
    return row


def _pairings(ours: list[Trained], other: list[Trained], robots: int) -> list[dict]:
    """Ours' claims against one baseline on every pairing of their seeds."""
    out = []
    for mine, theirs in itertools.product(ours, other):
        pairing = {"ours_seed": mine.seed, "seed": theirs.seed}
        if other[0].variant != "oracle":
            for metric in ("vel", "ori"):
                e_mine, e_theirs = (t.tracking["summary"][f"e_{metric}"] for t in (mine, theirs))
                reduction = metrics.relative_reduction(e_mine, e_theirs)
                scores = (
                    claims.condition_scores(t.tracking["rows"], t.variant, f"d_{metric}")
                    for t in (mine, theirs)
                )
                wins, losses, conditions, verdict, p = claims.tracking_test(*scores, reduction > 0)
                pairing[f"E_{metric}"] = {
                    "reduction": reduction,
                    "lower_in": wins,
                    "higher_in": losses,
                    "conditions": conditions,
                    "p": p,
                    "verdict": verdict,
                }
        for case in CASES if other[0].variant != "oracle" else ("mean",):
            a, b = (claims.survived(t.survival, case, robots) for t in (mine, theirs))
            wins, losses, verdict, p = claims.survival_test(a, b, theirs.variant)
            pairing[f"survival_{case}"] = {
                "gap_pp": 100 * (int(a.sum()) - int(b.sum())) / a.size,
                "only_ours": wins,
                "only_other": losses,
                "p": p,
                "verdict": verdict,
            }
        out.append(pairing)
    return out


def table(trained: list[Trained], settings: dict[str, dict]) -> dict:
    """Per checkpoint, per variant over its seeds, and Ours' claims over every seed pairing."""
    robots = settings["survival"]["survival_robots"]
    by_variant = {v: [t for t in trained if t.variant == v] for v in VARIANTS}
    return {
        "settings": settings,
        "checkpoints": [
            {
                "variant": t.variant,
                "seed": t.seed,
                "checkpoint": t.checkpoint,
                "sha256": t.sha256,
                "E_vel": t.tracking["summary"]["e_vel"],
                "E_ori": t.tracking["summary"]["e_ori"],
                "survival": {case: t.survival[case] for case in CASES},
            }
            for t in trained
        ],
        "variants": {v: _variant_row(runs, robots) for v, runs in by_variant.items() if runs},
        "claims": {
            f"vs_{v}": _pairings(by_variant["ours"], by_variant[v], robots)
            for v in BASELINES
            if by_variant[v]
        },
    }


def _verdicts(pairings: list[dict], key: str) -> str:
    """How the pairings came out on one claim, e.g. "holds 3, no significant difference 1 of 4"."""
    counts: dict[str, int] = {}
    for pairing in pairings:
        verdict = pairing[key]["verdict"]
        counts[verdict] = counts.get(verdict, 0) + 1
    return ", ".join(f"{v} {n}" for v, n in counts.items()) + f" of {len(pairings)}"


def _range(figure: dict, scale: float = 1.0, digits: int = 4) -> str:
    mean, low, high = (scale * figure[k] for k in ("mean", "min", "max"))
    return f"{mean:.{digits}f}" if low == high else f"{mean:.{digits}f} ({low:.{digits}f}–{high:.{digits}f})"


def markdown(result: dict) -> str:
    """The three tables of `table`'s result, with the settings they were measured with."""
    tracking, survival = result["settings"]["tracking"], result["settings"]["survival"]
    lines = [
        "# The comparison over training seeds",
        "",
        f"Tracking sweep: {tracking['robots']} robots per condition, {tracking['seconds']:g} s; Table IV: "
        f"{survival['survival_robots']} robots per case, {survival['seconds']:g} s; "
        f"{tracking['friction_cone']} cone, evaluation seed {tracking['seed']}. "
        f"Written by `python scripts/seed_table.py {' '.join(result.get('folders', []))}` from the records "
        "of `forceloco evaluate`.",
        "",
        "## Each checkpoint",
        "",
        "| variant | seed | checkpoint | E_vel | E_ori | survival x / y / z (mean) |",
        "|---|---|---|---|---|---|",
    ]
    for c in result["checkpoints"]:
        s = c["survival"]
        rates = " / ".join(f"{100 * s[k]:.1f}" for k in "xyz")
        lines.append(
            f"| {c['variant']} | {c['seed']} | `{c['checkpoint']}` | {c['E_vel']:.4f} | {c['E_ori']:.4f} "
            f"| {rates} % ({100 * s['mean']:.1f} %) |"
        )
    lines += [
        "",
        "## Each variant over its seeds",
        "",
        "Mean (range over seeds); survival pooled over all seeds' robots, with its 95 % Wilson interval.",
        "",
        "| variant | seeds | E_vel | E_ori | survival x | y | z | mean |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for variant, row in result["variants"].items():
        cells = []
        for case in CASES:
            s = row["survival"][case]
            low, high = s["ci95"]
            cells.append(f"{100 * s['rate']:.1f} % ({100 * low:.1f}–{100 * high:.1f})")
        seeds = ", ".join(map(str, row["seeds"]))
        lines.append(
            f"| {variant} | {seeds} | {_range(row['e_vel'])} | {_range(row['e_ori'])} | {' | '.join(cells)} |"
        )
    lines += [
        "",
        "## Ours' claims on every pairing of seeds",
        "",
        "Each pairing of an Ours seed with a baseline seed is tested as the single-seed report "
        "tests it (E_vel, E_ori: sign test over the force conditions; survival: McNemar over "
        "the robots; 5 %). Against Oracle, Ours holds unless clearly behind.",
        "",
        "| claim | paper | pairings (Ours seed–other seed: figure, p) | verdicts |",
        "|---|---|---|---|",
    ]
    for name, pairings in result["claims"].items():
        other = name.removeprefix("vs_").upper()
        keys = [k for k in pairings[0] if k not in ("ours_seed", "seed")]
        for key in keys:
            figures = []
            for pairing in pairings:
                entry, seeds = pairing[key], f"{pairing['ours_seed']}–{pairing['seed']}"
                if key.startswith("E_"):
                    change = 100 * entry["reduction"]
                    lower = f"{entry['lower_in']}/{entry['conditions']} conditions lower"
                    figure = f"{abs(change):.1f} % {'lower' if change >= 0 else 'higher'}, {lower}"
                else:
                    figure = f"{entry['gap_pp']:+.1f} pp"
                figures.append(f"{seeds}: {figure}, p = {entry['p']:.2g}")
            claim, reference = (
                f"{key.replace('survival_', 'survival ')} vs {other}",
                claims.paper_figure(key.removeprefix("E_").removeprefix("survival_"), other.lower()),
            )
            lines.append(f"| {claim} | {reference} | {'; '.join(figures)} | {_verdicts(pairings, key)} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="+", type=Path, help="`forceloco evaluate` output folders")
    parser.add_argument(
        "--out", type=Path, default=Path("docs/results/seeds"), help="writes seeds.json, seeds.md"
    )
    args = parser.parse_args()
    for folder in args.folders:
        if not folder.is_dir():
            _fail(f"{folder} is not a folder: pass `forceloco evaluate` output folders")
    result = {"folders": [str(f) for f in args.folders], **table(*collect(args.folders))}
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "seeds.json", result, indent=1)
    text = markdown(result)
    (args.out / "seeds.md").write_text(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
