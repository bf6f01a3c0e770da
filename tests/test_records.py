"""forceloco.eval.records: a measured record is taken again only for the same checkpoint file,
settings and contents; anything else is measured anew, without a traceback."""

from __future__ import annotations

import json

from forceloco.eval import records
from forceloco.results import read_json, write_json

SOURCE = {"checkpoint": "logs/run/model_25.pt", "sha256": "a" * 64}
SETTINGS = {"robots": 4, "friction_cone": "elliptic"}


class Counter:
    """A measurement that counts its calls and returns a fresh part each time."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self) -> dict:
        self.calls += 1
        return {"summary": {"ours": {"x": 0.5, "survived": [1, 0]}}, "call": self.calls}


def test_a_record_is_kept_for_the_same_checkpoint_and_settings_and_made_again_otherwise(tmp_path, capsys):
    path, measure = tmp_path / "part" / "ours.json", Counter()
    record = records.measured(path, SOURCE, SETTINGS, measure)
    saved = json.loads(path.read_text())
    assert saved == record and measure.calls == 1 and not list(tmp_path.rglob("*.tmp"))
    assert set(saved) == {"source", "settings", "code", "machine", "wall_s", "part"}
    assert saved["source"] == SOURCE and saved["settings"] == SETTINGS and saved["wall_s"] >= 0
    assert f"wrote {path}" in capsys.readouterr().err

    # the same file and settings: what the file holds is taken, not measured (marked to tell)
    saved["part"]["call"] = 99
    path.write_text(json.dumps(saved))
    assert records.measured(path, SOURCE, SETTINGS, measure)["part"]["call"] == 99
    assert measure.calls == 1 and f"{path}: kept" in capsys.readouterr().err
    assert records.measured(path, SOURCE, SETTINGS, measure, resume=False)["part"]["call"] == 2

    other_file = {**SOURCE, "sha256": "b" * 64}
    assert records.measured(path, other_file, SETTINGS, measure)["part"]["call"] == 3
    assert "was made with another checkpoint: measuring it again" in capsys.readouterr().err
    assert records.measured(path, other_file, {**SETTINGS, "robots": 8}, measure)["part"]["call"] == 4
    assert "was made with other settings: measuring it again" in capsys.readouterr().err
    unknown = {**SOURCE, "sha256": None}  # an export whose layout.json names no digest
    records.measured(path, unknown, SETTINGS, measure)
    assert records.measured(path, unknown, SETTINGS, measure)["part"]["call"] == 6
    assert "without a SHA-256" in capsys.readouterr().err


def test_a_setting_the_record_lacks_counts_at_its_default(tmp_path):
    path, measure = tmp_path / "ours.json", Counter()
    records.measured(path, SOURCE, SETTINGS, measure)
    saved = json.loads(path.read_text())
    del saved["settings"]["friction_cone"]  # made before the setting existed
    path.write_text(json.dumps(saved))
    defaults = {"friction_cone": "pyramidal", "seed": 0}
    assert records.reusable(path, SOURCE, SETTINGS, defaults) is None
    pyramidal = {**SETTINGS, "friction_cone": "pyramidal"}
    assert records.reusable(path, SOURCE, pyramidal, defaults)["part"]["call"] == 1
    assert records.reusable(path, SOURCE, pyramidal) is None  # no default: another setting

    saved["cone"] = "pyramidal"  # the record names its default, e.g. at its top level
    path.write_text(json.dumps(saved))

    def from_record(record: dict) -> dict:
        return {"friction_cone": record["cone"]}

    assert records.reusable(path, SOURCE, pyramidal, from_record)["part"]["call"] == 1
    assert records.reusable(path, SOURCE, SETTINGS, from_record) is None


def test_a_record_lacking_an_entry_or_cut_off_is_measured_again(tmp_path, capsys):
    path, measure = tmp_path / "ours.json", Counter()
    records.measured(path, SOURCE, SETTINGS, measure)

    def lacks(part: dict) -> list[str]:
        return [k for k in ("survived", "by_sign") if k not in part["summary"]["ours"]]

    assert records.measured(path, SOURCE, SETTINGS, measure, lacks=lacks)["part"]["call"] == 2
    assert "lacks by_sign (made by older code): measuring it again" in capsys.readouterr().err
    assert records.measured(path, SOURCE, SETTINGS, measure, lacks=lambda part: [])["part"]["call"] == 2

    path.write_text(path.read_text()[:40])  # a write cut off by an older, non-atomic writer
    assert read_json(path) is None
    assert records.measured(path, SOURCE, SETTINGS, measure)["part"]["call"] == 3
    path.write_text("[1, 2]")  # JSON, but no record
    assert records.measured(path, SOURCE, SETTINGS, measure)["part"]["call"] == 4


def test_write_json_replaces_the_file_whole(tmp_path):
    path = tmp_path / "deep" / "report.json"
    write_json(path, {"a": 1})
    write_json(path, {"a": [2, 3]}, indent=1)
    assert read_json(path) == {"a": [2, 3]} and path.read_text().endswith("\n")
    assert sorted(p.name for p in path.parent.iterdir()) == ["report.json"]
    assert read_json(tmp_path / "none.json") is None
