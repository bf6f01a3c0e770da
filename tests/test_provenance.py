"""Committed results name the checkpoint file they were measured on and its SHA-256 (a
`source`: `checkpoint.source`, `Runtime.source`); where that file is committed, it must still
hold those bytes, so a reshipped checkpoint cannot leave figures of the one before it behind."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ("checkpoints", "docs", "runs")  # where committed result files live


def sources(data) -> list[dict]:
    """Every {"checkpoint": path, "sha256": digest} dict anywhere in a loaded JSON."""
    if isinstance(data, dict):
        found = [data] if {"checkpoint", "sha256"} <= data.keys() else []
        return found + [s for value in data.values() for s in sources(value)]
    if isinstance(data, list):
        return [s for value in data for s in sources(value)]
    return []


def checked_sources(root: Path) -> tuple[int, list[str]]:
    """(how many sources name a checkpoint file under `root`, the stale ones: 'result: path')."""
    count, stale = 0, []
    for folder in RESULTS:
        for result in sorted((root / folder).rglob("*.json")):
            for source in sources(json.loads(result.read_text())):
                path = root / str(source["checkpoint"])
                if path.is_dir():
                    path = path / "model.pt"  # a shipped folder
                if not path.is_file():
                    continue  # a run folder or temporary file that is not committed
                count += 1
                if hashlib.sha256(path.read_bytes()).hexdigest() != source["sha256"]:
                    stale.append(f"{result.relative_to(root)}: {source['checkpoint']}")
    return count, stale


def test_committed_results_belong_to_the_committed_checkpoints():
    count, stale = checked_sources(ROOT)
    assert count >= 4 * 7  # the comparison: four variants, seven protocols
    assert not stale, "made from another checkpoint than the one committed now; rerun: " + ", ".join(stale)


def test_a_result_of_a_replaced_checkpoint_is_caught(tmp_path):
    model = tmp_path / "checkpoints" / "ours" / "model.pt"
    model.parent.mkdir(parents=True)
    model.write_bytes(b"weights")
    digest = hashlib.sha256(b"weights").hexdigest()
    results = tmp_path / "docs" / "results"
    results.mkdir(parents=True)
    fresh = {"source": {"checkpoint": "checkpoints/ours", "sha256": digest}}
    (results / "fresh.json").write_text(json.dumps(fresh))
    nested = {"rows": [{"source": {"checkpoint": "checkpoints/ours/model.pt", "sha256": "0" * 64}}]}
    (results / "stale.json").write_text(json.dumps(nested))
    gone = {"source": {"checkpoint": "logs/run/model_5.pt", "sha256": "1" * 64}}
    (results / "gone.json").write_text(json.dumps(gone))
    assert checked_sources(tmp_path) == (2, ["docs/results/stale.json: checkpoints/ours/model.pt"])
