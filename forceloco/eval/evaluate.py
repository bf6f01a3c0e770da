"""`forceloco evaluate`: run protocols for several checkpoints, write CSV/JSON, figures, report."""

from __future__ import annotations

import csv
import dataclasses
import functools
import shlex
from pathlib import Path

from tqdm import tqdm

from forceloco.errors import UsageError
from forceloco.eval import claims, figures, protocols, records, report
from forceloco.eval.controller import Controller
from forceloco.eval.settings import friction_cone
from forceloco.nets.context import VARIANTS
from forceloco.progress import bars
from forceloco.results import write_json
from forceloco.train import checkpoint
from forceloco.train.run_folder import numerics, read_sessions

# what every part ran on before the setting was recorded (records.reusable's `defaults`)
PART_DEFAULTS = dataclasses.asdict(protocols.Settings(friction_cone="pyramidal"))
ORDER = ("force", "tracking", "survival", "transient", "payload", "pulls", "payload-walk")


def parse_checkpoints(specs: list[str]) -> dict[str, Path]:
    """'ours=PATH' items into {method: path}; the method must be a variant name."""
    out = {}
    for spec in specs:
        if "=" not in spec:
            raise UsageError(f"--checkpoint {spec!r}: write METHOD=PATH, e.g. ours=checkpoints/ours")
        method, path = spec.split("=", 1)
        if method not in VARIANTS:
            raise UsageError(f"--checkpoint {spec!r}: method must be one of {', '.join(VARIANTS)}")
        out[method] = Path(path)
    return out


def _budget(given: Path, ckpt: dict, records: list[dict]) -> dict[str, str]:
    """The report's row for the checkpoint `ckpt`, given as `given`: its training budget, and
    the code versions, CPUs and wall time of the part `records` its results came from."""
    cfg = ckpt["config"]
    timed = [r["wall_s"] for r in records if "wall_s" in r]
    missing = len(records) - len(timed)
    untimed = f" ({missing} of {len(records)} parts not timed)" if timed and missing else ""
    sessions = read_sessions(checkpoint.resolve(given).parent)  # beside the file: a shipped or run folder
    return {
        "checkpoint": str(given),
        "code": ", ".join(sorted({r["code"] for r in records})),
        "machine": ", ".join(sorted({r.get("machine", "not recorded") for r in records})),
        "wall": f"{sum(timed) / 60:.1f} min{untimed}" if timed else "not recorded",
        "budget": f"{cfg['preset']} preset, {ckpt['iteration']} iterations, "
        f"{checkpoint.samples(ckpt) / 1e6:.1f} M samples (last run {cfg['num_envs']} envs × "
        f"{cfg['steps_per_env']} steps; paper: 4096 × 24 × 2000 = 196.6 M), "
        f"{numerics([s for s in sessions if int(s['iteration']) < ckpt['iteration']])}",
    }


def _run_folder(path: Path) -> Path | None:
    folder = path if path.is_dir() else path.parent
    return folder if (folder / "metrics.csv").is_file() else None


def evaluate(
    checkpoints: dict[str, Path],
    protocol_names: list[str],
    settings: protocols.Settings,
    out: Path,
    resume: bool = False,
) -> dict[str, dict]:
    """Run each protocol for each method into `out/<protocol>/<method>.json` (with `resume`,
    keeping those made from the same checkpoint file and settings), then write every output."""
    if not checkpoints:
        raise UsageError("give at least one --checkpoint METHOD=PATH")
    files = {m: checkpoint.resolve(p) for m, p in checkpoints.items()}  # a run folder: its latest, once
    retry = "evaluate it as --checkpoint {found}={path}"
    ckpts = {m: checkpoint.load(f, variant=m, retry=retry) for m, f in files.items()}
    controllers = {m: Controller.from_checkpoint(c, source=str(files[m])) for m, c in ckpts.items()}
    cone = friction_cone(settings.friction_cone, {m: c.friction_cone for m, c in controllers.items()})
    settings = dataclasses.replace(settings, friction_cone=cone)
    sources = {m: checkpoint.source(f) for m, f in files.items()}
    out.mkdir(parents=True, exist_ok=True)
    names = [n for n in ORDER if n in protocol_names]
    jobs = [(name, method) for name in names for method in controllers]
    parts: dict[str, list[dict]] = {name: [] for name in names}
    made: dict[str, list[dict]] = {method: [] for method in controllers}  # each method's records
    for name, method in tqdm(jobs, desc="protocols × methods", disable=not bars(settings.progress)):
        protocol = protocols.PROTOCOLS[name]
        path = out / name.replace("-", "_") / f"{method}.json"
        used = protocol.settings(settings)
        record = records.measured(
            path,
            sources[method],
            used,
            functools.partial(protocol.part, method, controllers[method], settings),
            resume=resume,
            defaults=PART_DEFAULTS,
            lacks=protocol.lacks,
        )
        parts[name].append(record["part"])
        made[method].append(record)
    results = {name: protocols.PROTOCOLS[name].join(parts[name]) for name in names}
    budget = {m: _budget(checkpoints[m], ckpts[m], made[m]) for m in checkpoints}
    samples = {m: checkpoint.samples(c) for m, c in ckpts.items()}
    command = command_line(checkpoints, names, settings, out)
    write_outputs(results, files, samples, settings, out, budget, command)
    return results


def command_line(
    checkpoints: dict[str, Path], names: list[str], settings: protocols.Settings, out: Path
) -> str:
    """The `forceloco evaluate` command that makes these results (defaults left out)."""
    words = ["forceloco evaluate"]
    words += [f"--checkpoint {shlex.quote(f'{m}={p}')}" for m, p in checkpoints.items()]
    words.append("--protocol " + ("all" if set(names) == set(ORDER) else " ".join(names)))
    for field in dataclasses.fields(settings):
        value = getattr(settings, field.name)
        if field.name != "progress" and value != field.default:
            words.append(f"--{field.name.replace('_', '-')} {value}")
    return " ".join([*words, f"--out {shlex.quote(str(out))}", "--resume"])


def write_outputs(
    results: dict,
    files: dict[str, Path],
    samples: dict[str, int],
    settings: protocols.Settings,
    out: Path,
    budget: dict[str, dict],
    command: str,
) -> None:
    """metrics.csv and .json, the figures, summary.json and report.md from joined results;
    `files`: each method's checkpoint file; `samples`: its training samples; `budget`: its
    report row."""
    rows = [row for name in ORDER if name in results for row in results[name]["rows"]]
    with (out / "metrics.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["protocol", "method", "condition", "metric", "value", "std"])
        writer.writeheader()
        writer.writerows(rows)
    write_json(out / "metrics.json", {n: r["summary"] for n, r in results.items()}, indent=1)
    makers = {
        "force": lambda r: figures.force_sweep_figure(r, out / "fig3_force_sweep.png"),
        "payload": lambda r: figures.timeline_figure(
            r, out / "fig4_payload.png", "5 kg payload, 2–6 s", protocols.PAYLOAD_FORCE
        ),
        "pulls": lambda r: figures.timeline_figure(r, out / "fig5_pulls.png", "pulls: −41 N x, then −45 N y"),
        "payload-walk": lambda r: figures.payload_walk_figure(r, out / "fig6_payload_walk.png"),
        "tracking": lambda r: figures.tracking_figure(r, out / "fig8_tracking_sweep.png"),
        "transient": lambda r: figures.timeline_figure(
            r, out / "fig9_transient.png", f"force {protocols.TRANSIENT_FORCE.tolist()} N from t = 1 s"
        ),
        "survival": lambda r: figures.survival_figure(r, out / "table4_survival.png"),
    }
    for name, result in results.items():
        makers[name](result)
    runs = {m: f for m, p in files.items() if (f := _run_folder(p)) is not None}
    if runs:
        figures.training_curves(runs, out / "fig7_training.png", "training curves")
    rewards = {m: claims.final_reward(run) for m, run in runs.items()}
    checked = claims.check(results, settings.survival_robots, rewards)
    summary = {**comparison_summary(results, samples, settings), "claims": checked}
    write_json(out / "summary.json", summary, indent=1)
    text = report.render(results, budget, {**dataclasses.asdict(settings), "out": str(out)}, command, checked)
    (out / "report.md").write_text(text)


def comparison_summary(results: dict, samples: dict[str, int], settings: protocols.Settings) -> dict:
    """The headline figures per variant (survival as fractions 0–1, pooled E_vel and E_ori of
    the Q2 sweep, training samples) and Ours' relative reductions against DR and IA; the robot
    counts per sweep condition and per survival case (None where survival was not run)."""
    variants: dict[str, dict] = {}
    for method, trained in samples.items():
        entry: dict = {"samples": trained}
        if "survival" in results:
            rates = results["survival"]["summary"][method]
            entry["survival"] = {k: rates[k] for k in ("x", "y", "z", "mean")}
            entry["survival_ci95"] = rates.get("ci95")
            entry["survived_but_down"] = rates.get("down")  # fractions per case (rollout.DOWN_S)
            entry["survival_by_sign"] = rates.get("by_sign")  # {case: {"+": f, "-": f}}
        if "tracking" in results:
            tracking = results["tracking"]["summary"][method]
            entry.update(E_vel=tracking["e_vel"], E_ori=tracking["e_ori"])
        variants[method] = entry
    reductions = {}
    ours = results.get("tracking", {}).get("summary", {}).get("ours", {})  # the protocol's own
    for base in ("dr", "ia"):
        if f"reduction_vel_vs_{base}" in ours:
            reductions[f"vs_{base}"] = {f"E_{m}": ours[f"reduction_{m}_vs_{base}"] for m in ("vel", "ori")}
    return {
        "robots": {
            "sweep": settings.robots,
            "survival": settings.survival_robots if "survival" in results else None,
        },
        "variants": variants,
        "reductions": reductions,
    }
