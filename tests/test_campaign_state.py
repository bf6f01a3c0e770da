"""scripts/campaign_state.sh: an unfinished run's newest checkpoint carried to a fresh clone."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = '{"variant": "dr", "iterations": 200}'


def campaign_state(action: str, logs: Path, state: Path, ckpts: Path | None = None, *runs: str) -> str:
    env = {**os.environ, "LOGS": str(logs), "STATE": str(state), "CKPTS": str(ckpts or logs / "none")}
    env["RUNS"] = str(logs.parent / "runs")  # where seeds.sh ships a seed: <run>/final/
    done = subprocess.run(
        ["bash", str(ROOT / "scripts" / "campaign_state.sh"), action, *runs],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout


def test_save_keeps_the_newest_checkpoint_and_restore_puts_it_back_byte_for_byte(tmp_path):
    run = tmp_path / "logs" / "dr_cpu_s7"
    run.mkdir(parents=True)
    for iteration in (25, 50, 100):  # 100 after 50: numeric, not lexical order
        (run / f"model_{iteration}.pt").write_bytes(os.urandom(1000) + bytes([iteration]))
    (run / "config.json").write_text(CONFIG)
    (run / "metrics.csv").write_text("iteration\n1\n")
    (run / "sessions.csv").write_text("started_utc,iteration\n2026-12-18T09:10:00Z,0\n")
    (tmp_path / "logs" / "no_checkpoints_yet").mkdir()
    state = tmp_path / "state"

    assert "saved iteration 100" in campaign_state("save", tmp_path / "logs", state)
    assert sorted(p.name for p in (state / "dr_cpu_s7").iterdir()) == [
        "config.json",
        "metrics.csv",
        "model_100.pt.gz",
        "sessions.csv",
    ]
    assert not (state / "no_checkpoints_yet").exists()
    assert "already holds iteration 100" in campaign_state("save", tmp_path / "logs", state)

    fresh = tmp_path / "fresh_clone_logs"
    assert "restored iteration 100" in campaign_state("restore", fresh, state)
    restored = fresh / "dr_cpu_s7"
    assert (restored / "model_100.pt").read_bytes() == (run / "model_100.pt").read_bytes()
    assert (restored / "config.json").read_text() == CONFIG
    assert (restored / "sessions.csv").read_text() == (run / "sessions.csv").read_text()
    assert "already at iteration 100" in campaign_state("restore", fresh, state)

    (run / "model_125.pt").write_bytes(b"newer")  # the run went on: the next save replaces it
    assert "saved iteration 125" in campaign_state("save", tmp_path / "logs", state)
    assert [p.name for p in (state / "dr_cpu_s7").glob("model_*")] == ["model_125.pt.gz"]


def test_a_finished_run_shipped_is_not_saved_and_its_old_state_goes_a_pilot_is_kept(tmp_path):
    logs, state, ckpts = tmp_path / "logs", tmp_path / "state", tmp_path / "checkpoints"
    run = logs / "dr_cpu_s7"
    run.mkdir(parents=True)
    (run / "config.json").write_text(CONFIG)
    (run / "metrics.csv").write_text("iteration\n1\n")
    (run / "model_175.pt").write_bytes(b"unfinished")
    assert "saved iteration 175" in campaign_state("save", logs, state, ckpts)

    (run / "model_200.pt").write_bytes(b"final")  # finished, not yet shipped: still carried
    assert "saved iteration 200" in campaign_state("save", logs, state, ckpts)
    (ckpts / "dr").mkdir(parents=True)
    (ckpts / "dr" / "model.pt").write_bytes(b"slim")
    (ckpts / "dr" / "config.json").write_text('{"variant": "dr", "iterations": 200, "seed": 1}')
    # another run is shipped (a finished pilot beside it): still carried
    assert "already holds iteration 200" in campaign_state("save", logs, state, ckpts)
    (ckpts / "dr" / "config.json").write_text(CONFIG)  # reproduce.sh shipped this run
    out = campaign_state("save", logs, state, ckpts)
    assert f"finished and shipped to {ckpts / 'dr'}, not saved" in out
    assert f"removed {state / 'dr_cpu_s7'}" in out
    assert not (state / "dr_cpu_s7").exists()

    # another seed, finished and shipped by seeds.sh to runs/<run>/final: not saved either
    seed = logs / "dr_cpu_s8"
    seed.mkdir()
    config = '{"variant": "dr", "iterations": 200, "seed": 8}'
    (seed / "config.json").write_text(config)
    (seed / "metrics.csv").write_text("iteration\n1\n")
    (seed / "model_200.pt").write_bytes(b"final")
    assert "dr_cpu_s8: saved iteration 200" in campaign_state("save", logs, state, ckpts)
    final = tmp_path / "runs" / "dr_cpu_s8" / "final"
    final.mkdir(parents=True)
    (final / "config.json").write_text(config)
    no_model_yet = campaign_state("save", logs, state, ckpts)
    assert "dr_cpu_s8: " in no_model_yet and "already holds iteration 200" in no_model_yet
    (final / "model.pt").write_bytes(b"slim")
    out = campaign_state("save", logs, state, ckpts)
    assert f"dr_cpu_s8: finished and shipped to {final}, not saved" in out
    assert not (state / "dr_cpu_s8").exists()


def test_without_an_action_it_says_how_to_call_it():
    done = subprocess.run(
        ["bash", str(ROOT / "scripts" / "campaign_state.sh")], capture_output=True, text=True
    )
    assert done.returncode == 2 and "usage" in done.stderr


def test_save_with_run_names_saves_only_those(tmp_path):
    logs, state = tmp_path / "logs", tmp_path / "state"
    for name in ("ours_p5_s7", "time_to_walk"):
        (logs / name).mkdir(parents=True)
        (logs / name / "model_25.pt").write_bytes(b"weights")
        (logs / name / "config.json").write_text(CONFIG)
        (logs / name / "metrics.csv").write_text("iteration\n1\n")
    assert "saved iteration 25" in campaign_state("save", logs, state, None, "ours_p5_s7")
    assert [p.name for p in state.iterdir()] == ["ours_p5_s7"]
    missing = subprocess.run(
        ["bash", str(ROOT / "scripts" / "campaign_state.sh"), "save", "no_such_run"],
        env={**os.environ, "LOGS": str(logs), "STATE": str(state)},
        capture_output=True,
        text=True,
    )
    assert missing.returncode == 2 and "no run folder" in missing.stderr
