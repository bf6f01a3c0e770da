"""scripts/reproduce.sh end to end on the smoke preset: four variants trained, shipped and
evaluated together, then rerun after the interruptions it must survive; and scripts/seeds.sh,
another seed of one of them, beside the four."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from subprocess import PIPE

from forceloco.train import checkpoint

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = ("ours", "dr", "ia", "oracle")


def reproduce(tmp: Path, while_running=None, script: str = "reproduce.sh", **settings: str):
    """Run a fresh copy of a campaign script in `tmp` on the smoke preset, with `settings` added
    to its environment; `while_running(script)` is called as it runs."""
    path = tmp / "scripts" / script
    path.parent.mkdir(exist_ok=True)
    scripts = (
        "recipe_runs.sh",
        "ship_checkpoint.py",
        "acceptance.sh",
        "acceptance_table.py",
        "checkpoint_spread.py",
        "deployment_results.sh",
        "leash_report.py",
        "seed_table.py",
    )
    for name in (script, *scripts):
        shutil.copy(ROOT / "scripts" / name, tmp / "scripts" / name)
    env = {
        **os.environ,
        "BIN": str(Path(sys.executable).parent),
        "PRESET": "smoke",
        "LOGS": str(tmp / "logs"),
        "CKPTS": str(tmp / "checkpoints"),
        "OUT": str(tmp / "comparison"),
        "ROBOTS": "1",
        "SURVIVAL_ROBOTS": "2",
        "EVAL_SECONDS": "0.5",
        "CHECK_ROBOTS": "1",
        "CHECK_SECONDS": "0.5",
        "SWEEP_SECONDS": "2.5",
        "SPREAD_ROBOTS": "1",
        "FORCE_ROBOTS": "1",
        "FORCE_SECONDS": "2.5",
        "SURVIVAL_SECONDS": "2.5",
        "RESULTS": str(tmp / "results"),
        "TRIAL_SECONDS": "2.5",
        "OMP_NUM_THREADS": "1",
        **settings,
    }
    with subprocess.Popen(["bash", str(path)], env=env, stdout=PIPE, stderr=PIPE, text=True) as proc:
        if while_running is not None:
            while_running(path)
        out, err = proc.communicate()
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def stamps(folder: Path) -> dict[str, int]:
    """Each JSON file under `folder` and when it was last written (ns)."""
    return {str(p): p.stat().st_mtime_ns for p in folder.rglob("*.json")}


def replace_while_training(tmp: Path, seen: dict):
    """Once Ours has trained, overwrite the running script (a checkout changing it mid-run);
    when Ours ships, note whether Oracle, the last to train, had finished by then."""

    def wait_for(path: Path) -> None:
        deadline = time.monotonic() + 600
        while not path.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)

    def edit(script: Path) -> None:
        wait_for(tmp / "logs" / "ours_smoke_s7" / "model_3.pt")
        script.write_text("#!/usr/bin/env bash\nexit 3\n")
        wait_for(tmp / "checkpoints" / "ours" / "model.pt")
        oracle = tmp / "logs" / "oracle_smoke_s7" / "model_3.pt"
        seen["oracle trained before ours shipped"] = oracle.is_file()

    return edit


def another_seed(tmp_path: Path) -> None:
    """scripts/seeds.sh beside the campaign's four: DR again with seed 8, shipped, evaluated
    with the others' parts kept, tabulated with the seeds; a rerun does nothing again."""
    seeds = {"script": "seeds.sh", "SEED": "8", "VARIANTS": "dr", "RUNS": str(tmp_path / "runs")}
    seeds["SEEDS_OUT"] = str(tmp_path / "seeds")
    made = reproduce(tmp_path, **seeds)
    assert made.returncode == 0, made.stderr[-3000:]
    final = tmp_path / "runs" / "dr_smoke_s8" / "final"
    shipped = checkpoint.load(final / "model.pt")
    assert (shipped["variant"], shipped["iteration"], shipped["config"]["seed"]) == ("dr", 3, 8)
    assert "--variant dr --preset smoke --seed 8" in (final / "TRAINING.md").read_text()
    # the other three's parts were copied from the comparison, not measured again
    comparison = tmp_path / "comparison"
    for part in comparison.glob("*/ours.json"):
        assert (final / "comparison" / part.parent.name / "ours.json").read_bytes() == part.read_bytes()
    assert f"wrote {final}/comparison/tracking/dr.json" in made.stderr
    assert f"{final}/comparison/tracking/ours.json: kept" in made.stderr
    part = json.loads((final / "comparison" / "tracking" / "dr.json").read_text())
    assert part["source"]["sha256"] == checkpoint.source(final)["sha256"]
    assert len(json.loads((final / "comparison" / "summary.json").read_text())["claims"]) == 20
    table = json.loads((tmp_path / "seeds" / "seeds.json").read_text())
    assert table["variants"]["dr"]["seeds"] == [7, 8] and table["variants"]["ours"]["seeds"] == [7]
    assert [(p["ours_seed"], p["seed"]) for p in table["claims"]["vs_dr"]] == [(7, 7), (7, 8)]
    # rerun: the shipped seed is neither trained nor measured again
    at = stamps(final)
    again = reproduce(tmp_path, **seeds)
    assert again.returncode == 0, again.stderr[-3000:]
    assert f"dr: {final} is the final checkpoint (3 iterations), skipped" in again.stdout
    assert {p for p, t in stamps(final).items() if at.get(p) != t} <= {
        str(final / "comparison" / name) for name in ("summary.json", "metrics.json")
    }


def test_reproduce_trains_ships_evaluates_and_resumes(tmp_path):
    # the script is overwritten while it trains: the running campaign goes on to the end
    seen: dict = {}
    old_leash = tmp_path / "results" / "leash_guidance" / "summary.json"
    old_leash.parent.mkdir(parents=True)
    old_leash.write_text("[]")  # the layout before results named their source: made again
    first = reproduce(tmp_path, while_running=replace_while_training(tmp_path, seen))
    assert first.returncode == 0, first.stderr[-3000:]
    assert seen == {"oracle trained before ours shipped": True}  # checkpoints/ never mixes recipes
    summary = json.loads((tmp_path / "comparison" / "summary.json").read_text())
    assert set(summary["variants"]) == set(VARIANTS)
    assert summary["robots"]["survival"] == 2
    assert set(summary["reductions"]) == {"vs_dr", "vs_ia"}
    budget = (tmp_path / "comparison" / "report.md").read_text().split("## The paper's comparisons")[0]
    assert budget.count(" throughout |") == 4  # each variant's precision, from its shipped sessions.csv
    # every claim against every baseline: rewards 3, tracking 2 + 2, survival 4 + 4 + 1 (Oracle:
    # the mean), transient 2, payload body 2 (DR only)
    checked = summary["claims"]
    assert len(checked) == 20 and sum("Oracle" in c["claim"] for c in checked) == 2
    assert {c["verdict"] for c in checked} <= {
        "holds",
        "reversed",
        "no significant difference",
        "within the spread",
        "not comparable",
        "Oracle ahead",
    }
    # the shipped Ours against the targets: check, the Menagerie sweep, survival, the spread
    # of its run's two saved checkpoints (iterations 2 and 3)
    accepted = tmp_path / "checkpoints" / "ours" / "acceptance"
    assert json.loads((accepted / "check.json").read_text())["variant"] == "ours"
    assert len(json.loads((accepted / "sweep.json").read_text())["rows"]) == 38
    assert json.loads((accepted / "survival" / "summary.json").read_text())["robots"]["survival"] == 2
    spread = json.loads((accepted / "spread" / "spread.json").read_text())
    assert [row["iteration"] for row in spread["rows"]] == [2, 3]
    targets = json.loads((accepted / "targets.json").read_text())["targets"]
    (targets,) = targets.values()  # the one folder, the shipped Ours
    assert "survival mean" in targets["rows"][-1]["figure"]
    assert (targets["bars"], targets["not_judged"]) == (0, 8)  # smoke counts: shown, not judged
    # and through the deployment path: the sim-to-sim scenarios and all 18 leash trials, each
    # naming the shipped file
    ours = checkpoint.source(tmp_path / "checkpoints" / "ours")["sha256"]
    results = tmp_path / "results"
    made = {p.name: json.loads(p.read_text()) for p in (results / "sim2sim").glob("*.json")}
    made["leash"] = json.loads((results / "leash_guidance" / "summary.json").read_text())
    assert set(made) == {"walk_1mps.json", "payload_5kg.json", "leash_turn180.json", "leash"}
    assert {m["source"]["sha256"] for m in made.values()} == {ours}
    assert made["leash"]["complete"] and len(made["leash"]["trials"]) == 18
    for variant in VARIANTS:
        shipped = checkpoint.load(tmp_path / "checkpoints" / variant / "model.pt")
        assert (shipped["variant"], shipped["iteration"]) == (variant, 3)
        card = (tmp_path / "checkpoints" / variant / "TRAINING.md").read_text()
        assert f"--variant {variant} --preset smoke --seed 7" in card
        assert "trained in these sessions" in card and "  - from iteration 0 (" in card

    another_seed(tmp_path)

    # Interrupted after training dr but before shipping it: ship it again without training.
    # And the leash report before its last trial (Menagerie, no trial folder): only that one runs.
    metrics = tmp_path / "logs" / "dr_smoke_s7" / "metrics.csv"
    rows = metrics.read_text()
    (tmp_path / "checkpoints" / "dr" / "model.pt").unlink()
    leash = results / "leash_guidance" / "summary.json"
    leash.write_text(json.dumps({**made["leash"], "complete": False, "trials": made["leash"]["trials"][:-1]}))
    made_at, accepted_at = stamps(results), stamps(accepted)
    second = reproduce(tmp_path)
    assert second.returncode == 0, second.stderr[-3000:]
    for variant in ("ours", "ia", "oracle"):
        assert f"{variant}: {tmp_path}/checkpoints/{variant} is the final checkpoint" in second.stdout
    assert metrics.read_text() == rows
    assert "17 of 18 trials kept" in second.stdout
    resumed = json.loads(leash.read_text())
    assert resumed["complete"] and resumed["trials"][:-1] == made["leash"]["trials"][:-1]
    assert len(resumed["trials"]) == 18
    assert {p for p, t in stamps(results).items() if made_at[p] != t} == {str(leash)}  # the rest kept
    # Ours was not shipped again: its acceptance measurements are kept (the tables made again)
    measurements = {p for p in accepted_at if Path(p).parent.name in ("survival", "rows", "acceptance")}
    measurements -= {str(accepted / "survival" / n) for n in ("summary.json", "metrics.json")}
    measurements -= {str(accepted / "targets.json")}
    assert len(measurements) == 5  # check, sweep, survival's part, the spread's two rows
    assert {p for p in measurements if stamps(accepted)[p] != accepted_at[p]} == set()
    assert f"{accepted}/check.json: kept" in second.stderr and f"{accepted}/sweep.json: kept" in second.stderr
    assert checkpoint.load(tmp_path / "checkpoints" / "dr" / "model.pt")["iteration"] == 3

    # A shipped checkpoint of an earlier recipe is not the final one: its run is shipped again.
    shipped_cfg = tmp_path / "checkpoints" / "oracle" / "config.json"
    run_cfg = (tmp_path / "logs" / "oracle_smoke_s7" / "config.json").read_text()
    old = json.loads(shipped_cfg.read_text())
    shipped_cfg.write_text(json.dumps({**old, "num_envs": old["num_envs"] * 2}))
    earlier = reproduce(tmp_path)
    assert earlier.returncode == 0, earlier.stderr[-3000:]
    assert "oracle: " in earlier.stdout and "earlier recipe (--num-envs): training it again" in earlier.stdout
    assert json.loads(shipped_cfg.read_text()) == json.loads(run_cfg)

    # A run folder of another recipe is refused, naming the fields that differ.
    (tmp_path / "checkpoints" / "ia" / "model.pt").unlink()
    cfg_path = tmp_path / "logs" / "ia_smoke_s7" / "config.json"
    cfg = json.loads(cfg_path.read_text())
    cfg_path.write_text(json.dumps({**cfg, "num_envs": cfg["num_envs"] * 2}))
    third = reproduce(tmp_path)
    assert third.returncode != 0
    assert "trained with another recipe (not as its preset has them now: --num-envs)" in third.stderr
