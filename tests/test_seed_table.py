"""scripts/seed_table.py on hand-made evaluation records: per-variant figures over seeds,
survival pooled over the seeds' robots, every Ours–baseline seed pairing tested as the
single-seed claims are, and the inputs it refuses."""

import json
import sys
from pathlib import Path

import pytest

from forceloco.eval import metrics
from tests.conftest import script_module

TRACKING = {"seed": 0, "robots": 4, "seconds": 30.0, "friction_cone": "elliptic"}
SURVIVAL = {"seed": 0, "survival_robots": 8, "seconds": 30.0, "friction_cone": "elliptic"}
CONDITIONS = [f"x{f}N" for f in (-50, -30, -10, 10, 30, 50)]


@pytest.fixture
def seed_table():
    return script_module("seed_table")


def write_run(root: Path, folder: str, checkpoint: str, variant: str, seed: int, e_vel, d_vel, alive, **kw):
    """One checkpoint's config.json and its tracking and survival records in `folder`."""
    (root / checkpoint).mkdir(parents=True, exist_ok=True)
    (root / checkpoint / "config.json").write_text(
        json.dumps({"variant": kw.get("config", variant), "seed": seed})
    )
    source = {"checkpoint": f"{checkpoint}/model.pt", "sha256": kw.get("sha", checkpoint)}
    rows = [
        {"protocol": "tracking", "method": variant, "condition": c, "metric": metric, "value": v}
        for c, v in zip(CONDITIONS, d_vel, strict=True)
        for metric in ("d_vel", "d_ori")
    ]
    tracking = {"summary": {variant: {"e_vel": e_vel, "e_ori": e_vel / 4, "falls": 0}}, "rows": rows}
    rates = {case: sum(alive[case]) / 8 for case in "xyz"}
    rates["mean"] = sum(rates.values()) / 3
    packed = {case: metrics.pack_outcomes(alive[case]) for case in "xyz"}
    survival = {"summary": {variant: {**rates, "survived": packed}}, "rows": []}
    for protocol, part, settings in (
        ("tracking", tracking, kw.get("tracking", TRACKING)),
        ("survival", survival, SURVIVAL),
    ):
        out = root / folder / protocol / f"{variant}.json"
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({"source": source, "settings": settings, "part": part}))


def bits(text: str) -> list[bool]:
    return [c == "1" for c in text]


def campaign(root: Path) -> None:
    """Ours seeds 7 and 8 against IA seed 7, whose records are in both folders."""
    all_up = bits("11111111")
    write_run(
        root,
        "a",
        "ours7",
        "ours",
        7,
        0.05,
        [0.05] * 6,
        {"x": bits("11111110"), "y": all_up, "z": bits("11110000")},
    )
    write_run(
        root,
        "b",
        "ours8",
        "ours",
        8,
        0.081,
        [0.05, 0.05, 0.05, 0.09, 0.09, 0.09],
        {"x": bits("11111100"), "y": all_up, "z": bits("11111100")},
    )
    for folder in ("a", "b"):
        write_run(
            root, folder, "ia7", "ia", 7, 0.08, [0.08] * 6, {"x": bits("10000000"), "y": all_up, "z": all_up}
        )


def test_seed_table_pools_the_seeds_and_tests_every_pairing(tmp_path, seed_table, monkeypatch):
    campaign(tmp_path)
    trained, settings = seed_table.collect([tmp_path / "a", tmp_path / "b"], tmp_path)
    assert [(t.variant, t.seed) for t in trained] == [
        ("ours", 7),
        ("ours", 8),
        ("ia", 7),
    ]  # IA's counted once
    result = seed_table.table(trained, settings)

    ours = result["variants"]["ours"]
    assert ours["seeds"] == [7, 8]
    assert ours["e_vel"] == {"mean": pytest.approx(0.0655), "min": 0.05, "max": 0.081}
    assert ours["survival"]["x"]["rate"] == 13 / 16  # 7 + 6 of 8 robots
    assert ours["survival"]["x"]["robots"] == 16
    assert ours["survival"]["x"]["ci95"] == pytest.approx(list(metrics.wilson_interval(13, 16)))
    assert ours["survival"]["mean"]["rate"] == (7 + 8 + 4 + 6 + 8 + 6) / 48

    first, second = result["claims"]["vs_ia"]
    assert (first["ours_seed"], first["seed"], second["ours_seed"]) == (7, 7, 8)
    # seed 7: lower in all six conditions, p = 2 / 2^6; seed 8: lower in three, higher in three
    assert first["E_vel"]["reduction"] == pytest.approx(1 - 0.05 / 0.08)
    assert (first["E_vel"]["lower_in"], first["E_vel"]["p"], first["E_vel"]["verdict"]) == (
        6,
        2 / 64,
        "holds",
    )
    assert (second["E_vel"]["lower_in"], second["E_vel"]["higher_in"]) == (3, 3)
    assert second["E_vel"]["verdict"] == "no significant difference"
    # x: six robots only Ours' seed 7 keeps (p = 2 / 2^6), five only its seed 8 (p = 2 / 2^5)
    assert (first["survival_x"]["only_ours"], first["survival_x"]["only_other"]) == (6, 0)
    assert first["survival_x"]["verdict"] == "holds"
    assert second["survival_x"]["p"] == 2 / 32
    assert second["survival_x"]["verdict"] == "no significant difference"
    assert first["survival_z"]["gap_pp"] == -50.0  # 4 against 8 of 8; p = 2 / 2^4: not significant

    text = seed_table.markdown(result)
    assert "| ours | 7, 8 | 0.0655 (0.0500–0.0810) |" in text
    assert "| survival x vs IA | +47.8 pp | 7–7: +75.0 pp, p = 0.031; 8–7: +62.5 pp, p = 0.062 | " in text
    assert "holds 1, no significant difference 1 of 2 |" in text

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["seed_table.py", "a", "b", "--out", "seeds"])
    seed_table.main()
    result["folders"] = ["a", "b"]
    assert json.loads((tmp_path / "seeds" / "seeds.json").read_text()) == json.loads(json.dumps(result))
    assert (tmp_path / "seeds" / "seeds.md").read_text() == seed_table.markdown(result)
    assert "Written by `python scripts/seed_table.py a b` from the records" in seed_table.markdown(result)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"tracking": {**TRACKING, "robots": 64}}, r"measured with other settings: evaluate both alike"),
        ({"sha": "another file"}, r"are both ours seed 7: pass one per seed"),
        ({"config": "dr"}, r"is a dr checkpoint, evaluated as ours"),
    ],
)
def test_seed_table_refuses_records_it_cannot_put_side_by_side(tmp_path, seed_table, change, message):
    campaign(tmp_path)
    up = bits("11111111")
    write_run(
        tmp_path,
        "c",
        "ours7b" if "sha" in change else "ours7",
        "ours",
        7,
        0.05,
        [0.05] * 6,
        {c: up for c in "xyz"},
        **change,
    )
    with pytest.raises(SystemExit, match=message):
        seed_table.collect([tmp_path / "a", tmp_path / "c"], tmp_path)


def test_seed_table_names_a_missing_record_or_folder(tmp_path, seed_table):
    campaign(tmp_path)
    (tmp_path / "b" / "survival" / "ours.json").unlink()
    with pytest.raises(SystemExit, match=r"ours8/model.pt has no survival record in these folders"):
        seed_table.collect([tmp_path / "a", tmp_path / "b"], tmp_path)
    (tmp_path / "empty").mkdir()
    with pytest.raises(SystemExit, match=r"holds no tracking/ or survival/ records"):
        seed_table.collect([tmp_path / "empty"], tmp_path)
