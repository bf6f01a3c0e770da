"""End-to-end evaluation on smoke checkpoints, and sweep batching equivalence."""

import csv
import dataclasses
import json
import shlex
import shutil

import numpy as np
import pytest

from forceloco import cli
from forceloco.eval import metrics, protocols
from forceloco.eval.controller import Controller
from forceloco.eval.evaluate import ORDER, _budget, comparison_summary, evaluate, parse_checkpoints
from forceloco.hardware import machine
from forceloco.train import checkpoint
from forceloco.train.config import preset_config
from forceloco.train.run_folder import precision_of, read_sessions
from forceloco.train.runner import train

FIGURES = [
    "fig3_force_sweep.png",
    "fig4_payload.png",
    "fig5_pulls.png",
    "fig6_payload_walk.png",
    "fig7_training.png",
    "fig8_tracking_sweep.png",
    "fig9_transient.png",
    "table4_survival.png",
]


@pytest.fixture(scope="module")
def smoke_checkpoints(tmp_path_factory):
    root = tmp_path_factory.mktemp("ckpt")
    return {v: train(preset_config("smoke", variant=v), root / v, progress=False) for v in ("ours", "dr")}


def test_evaluate_all_writes_every_file(smoke_checkpoints, tmp_path):
    out = tmp_path / "eval"
    settings = protocols.Settings(robots=2, survival_robots=2, seconds=1.0, progress=False)
    results = evaluate({m: p.parent for m, p in smoke_checkpoints.items()}, list(ORDER), settings, out)
    assert set(results) == set(ORDER)
    for name in [*FIGURES, "metrics.csv", "metrics.json", "report.md"]:
        assert (out / name).is_file(), name
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert {r["protocol"] for r in rows} == set(ORDER)
    forces = [r for r in rows if r["protocol"] == "force"]
    assert {r["method"] for r in forces} == {"ours", "contact-force reference"}
    assert len(forces) == 2 * 63
    report = (out / "report.md").read_text()
    assert "Table IV" in report and "paper" in report and "2 (paper: 4096)" in report
    summary = json.loads((out / "metrics.json").read_text())
    assert "reduction_vel_vs_dr" in summary["tracking"]["ours"]
    headline = json.loads((out / "summary.json").read_text())
    assert headline["robots"] == {"sweep": 2, "survival": 2}
    ours, dr = headline["variants"]["ours"], headline["variants"]["dr"]
    assert set(ours["survival"]) == {"x", "y", "z", "mean"} and 0.0 <= ours["survival"]["mean"] <= 1.0
    assert ours["samples"] == 16 * 8 * 3 and {"E_vel", "E_ori"} <= set(dr)
    assert headline["reductions"]["vs_dr"]["E_vel"] == pytest.approx(1 - ours["E_vel"] / dr["E_vel"])
    assert "Wilson" in report and "Down:" in report and "+ / − sign" in report
    assert set(ours["survival_by_sign"]) == {"x", "y", "z"}
    assert set(ours["survived_but_down"]) == {"x", "y", "z"}
    claimed = {c["claim"] for c in headline["claims"]}  # Ours against DR, from every protocol
    assert "Ours ends training with a higher reward than DR (Fig. 7)" in claimed
    assert "Ours survives more often than DR, mean over the three cases (Table IV)" in claimed
    assert len(claimed) == 10 and "## The paper's comparisons, checked" in report
    # the per-robot figures the drift and payload claims test are the robot-mean figures' robots
    for name, key, robot_key in (
        ("transient", "max_planar_speed_mps", None),
        ("payload-walk", "height_at_3s_m", "height_at_3s_m"),
        ("payload-walk", "pitch_at_7p5s_deg", "pitch_at_7p5s_deg"),
    ):
        entry = summary[name]["dr"]
        if robot_key is None:  # the peak of the mean trace is at most the mean of the peaks
            assert entry[key] <= np.mean(entry["per_robot"]["peak_planar_speed_mps"]) + 1e-12
        else:
            assert np.mean(entry["per_robot"][robot_key]) == pytest.approx(entry[key], abs=1e-9), key
        assert len(next(iter(entry["per_robot"].values()))) == 2

    # --resume keeps finished parts (their files are not rewritten)
    stamp = (out / "force" / "ours.json").stat().st_mtime_ns
    evaluate({m: p.parent for m, p in smoke_checkpoints.items()}, ["force"], settings, out, resume=True)
    assert (out / "force" / "ours.json").stat().st_mtime_ns == stamp


def test_resume_keeps_each_methods_part_of_the_same_checkpoint_and_settings(smoke_checkpoints, tmp_path):
    """A part is reused only with the checkpoint file (by SHA-256) and the settings it was made
    with; a method's numbers do not depend on the methods beside it."""
    out, names = tmp_path / "eval", ["tracking", "survival"]
    s = protocols.Settings(robots=1, survival_robots=2, seconds=0.4, progress=False)
    both = evaluate(dict(smoke_checkpoints), names, s, out)
    parts = {f"{n}/{m}": out / n / f"{m}.json" for n in names for m in ("ours", "dr")}

    def stamps() -> dict[str, int]:
        return {k: p.stat().st_mtime_ns for k, p in parts.items()}

    first = stamps()
    dr_only = evaluate({"dr": smoke_checkpoints["dr"]}, names, s, tmp_path / "dr_only")
    assert dr_only["survival"]["summary"]["dr"] == both["survival"]["summary"]["dr"]
    assert dr_only["tracking"]["rows"] == [r for r in both["tracking"]["rows"] if r["method"] == "dr"]

    # ours alone first, dr added later: the same joined result, reductions included
    evaluate({"ours": smoke_checkpoints["ours"]}, names, s, tmp_path / "later")
    later = evaluate(dict(smoke_checkpoints), names, s, tmp_path / "later", resume=True)
    assert json.loads(json.dumps(later)) == json.loads(json.dumps(both))
    assert "reduction_vel_vs_dr" in later["tracking"]["summary"]["ours"]

    # other survival robots: survival runs again, tracking (which does not read them) does not
    evaluate(dict(smoke_checkpoints), names, dataclasses.replace(s, survival_robots=3), out, resume=True)
    now = stamps()
    assert [k for k in parts if now[k] != first[k]] == ["survival/ours", "survival/dr"]
    assert json.loads(parts["survival/dr"].read_text())["settings"]["survival_robots"] == 3

    # another dr checkpoint file (the same weights, slimmed: other bytes): only dr runs again
    slim = checkpoint.slim(smoke_checkpoints["dr"], tmp_path / "dr_slim.pt")
    evaluate({**smoke_checkpoints, "dr": slim}, names, s, out, resume=True)
    after = stamps()
    assert [k for k in parts if after[k] != now[k]] == ["tracking/dr", "survival/ours", "survival/dr"]


def test_each_part_records_the_machine_it_ran_on_and_its_time(smoke_checkpoints, tmp_path, capsys):
    out = tmp_path / "eval"
    s = protocols.Settings(robots=1, survival_robots=1, seconds=0.2, progress=False)
    evaluate({"dr": smoke_checkpoints["dr"]}, ["survival"], s, out)
    part = out / "survival" / "dr.json"
    record = json.loads(part.read_text())
    assert record["machine"] == (machine() or "unknown CPU")
    assert record["wall_s"] > 0  # and one line per part made, progress bar or not:
    assert f"wrote {part} ({record['wall_s']:.0f} s)" in capsys.readouterr().err
    minutes = f"{record['wall_s'] / 60:.1f} min"
    assert f"| {record['code']} | {record['machine']} | {minutes} |" in (out / "report.md").read_text()

    # a part from before machines were recorded is still reused, and says so
    del record["machine"], record["wall_s"]
    part.write_text(json.dumps(record))
    stamp = part.stat().st_mtime_ns
    evaluate({"dr": smoke_checkpoints["dr"]}, ["survival"], s, out, resume=True)
    assert part.stat().st_mtime_ns == stamp
    assert "wrote" not in capsys.readouterr().err  # kept, not made
    assert f"| {record['code']} | not recorded | not recorded |" in (out / "report.md").read_text()


def test_resume_counts_a_setting_newer_than_the_part_at_its_default(smoke_checkpoints, tmp_path):
    """A part saved before `friction_cone` existed was made on the pyramidal cone: reused under
    the default, remade under the elliptic cone."""
    out = tmp_path / "eval"
    s = protocols.Settings(robots=1, survival_robots=1, seconds=0.2, progress=False)
    evaluate({"dr": smoke_checkpoints["dr"]}, ["survival"], s, out)
    part = out / "survival" / "dr.json"
    record = json.loads(part.read_text())
    assert record["settings"]["friction_cone"] == "pyramidal"
    del record["settings"]["friction_cone"]
    part.write_text(json.dumps(record))
    stamp = part.stat().st_mtime_ns
    evaluate({"dr": smoke_checkpoints["dr"]}, ["survival"], s, out, resume=True)
    assert part.stat().st_mtime_ns == stamp
    elliptic = dataclasses.replace(s, friction_cone="elliptic")
    evaluate({"dr": smoke_checkpoints["dr"]}, ["survival"], elliptic, out, resume=True)
    assert json.loads(part.read_text())["settings"]["friction_cone"] == "elliptic"


def test_evaluate_runs_on_the_cone_the_checkpoints_trained_on(smoke_checkpoints, tmp_path):
    """Without --friction-cone the protocols run on the checkpoints' own cone, and the report's
    command names it; checkpoints of different cones need the flag."""
    from forceloco.errors import UsageError

    s = protocols.Settings(robots=1, survival_robots=1, seconds=0.2, progress=False)
    ckpt = checkpoint.load(smoke_checkpoints["dr"])
    assert checkpoint.friction_cone(ckpt) == "pyramidal"  # the smoke preset's
    ckpt["config"]["env"]["friction_cone"] = "elliptic"
    elliptic = tmp_path / "dr_elliptic.pt"
    checkpoint.write(elliptic, ckpt)
    out = tmp_path / "eval"
    evaluate({"dr": elliptic}, ["survival"], s, out)
    assert json.loads((out / "survival" / "dr.json").read_text())["settings"]["friction_cone"] == "elliptic"
    assert "--friction-cone elliptic" in (out / "report.md").read_text()
    both = {"ours": smoke_checkpoints["ours"], "dr": elliptic}
    with pytest.raises(UsageError, match=r"different friction cones \(ours: pyramidal, dr: elliptic\)"):
        evaluate(both, ["survival"], s, tmp_path / "mixed")
    evaluate(both, ["survival"], dataclasses.replace(s, friction_cone="pyramidal"), tmp_path / "mixed")
    mixed = json.loads((tmp_path / "mixed" / "survival" / "dr.json").read_text())
    assert mixed["settings"]["friction_cone"] == "pyramidal"
    del ckpt["config"]["env"]["friction_cone"]  # a config from before the setting
    assert checkpoint.friction_cone(ckpt) == "pyramidal"


def test_survival_by_force_sign_splits_the_robots_of_a_case():
    fell = np.array([True, False, False, True, True])
    sign = np.array([1.0, 1.0, -1.0, -1.0, -1.0])
    assert protocols._by_sign(fell, sign) == {"+": 0.5, "-": pytest.approx(1 / 3)}
    assert protocols._by_sign(fell[:2], sign[:2]) == {"+": 0.5, "-": None}  # no robot pulled back


def test_the_evaluation_time_sums_the_parts_and_says_which_were_not_timed(smoke_checkpoints):
    path = smoke_checkpoints["dr"]
    ckpt = checkpoint.load(path)
    records = [{"code": "a", "machine": "m", "wall_s": 30.0}, {"code": "a", "machine": "m", "wall_s": 60.0}]
    assert _budget(path, ckpt, records)["wall"] == "1.5 min"
    old = {"code": "a", "machine": "m"}  # a part made before parts were timed
    assert _budget(path, ckpt, [*records, old])["wall"] == "1.5 min (1 of 3 parts not timed)"
    assert _budget(path, ckpt, [old])["wall"] == "not recorded"
    precision = precision_of(read_sessions(path.parent)[0])
    assert _budget(path, ckpt, records)["budget"].endswith(f"196.6 M), {precision} throughout")


def test_the_budget_states_the_precision_of_the_iterations_that_made_the_checkpoint(
    smoke_checkpoints, tmp_path
):
    run = tmp_path / "run"
    shutil.copytree(smoke_checkpoints["dr"].parent, run)
    ckpt = checkpoint.load(run)  # iteration 3
    row = read_sessions(run)[0]

    def sessions(*spans: tuple[int, bool]) -> str:
        with (run / "sessions.csv").open("w") as f:
            writer = csv.DictWriter(f, fieldnames=list(row))
            writer.writeheader()
            writer.writerows({**row, "iteration": str(i), "bf16_autocast": str(b)} for i, b in spans)
        return _budget(run, ckpt, [])["budget"]

    # a session that starts at the checkpoint's iteration trained none of it
    assert sessions((0, False), (3, True)).endswith("196.6 M), fp32 throughout")
    assert sessions((0, False), (2, True), (3, False)).endswith(
        "), fp32 from iteration 0, bf16 autocast from iteration 2"
    )


def test_resume_remakes_a_survival_part_without_per_robot_outcomes(smoke_checkpoints, tmp_path, capsys):
    out = tmp_path / "eval"
    s = protocols.Settings(robots=1, survival_robots=3, seconds=0.2, progress=False)
    evaluate({"dr": smoke_checkpoints["dr"]}, ["survival"], s, out)
    part = out / "survival" / "dr.json"
    record = json.loads(part.read_text())
    survived = record["part"]["summary"]["dr"]["survived"]
    for case in ("x", "y", "z"):  # 3 robots in one packed byte, matching the rate
        flags = metrics.unpack_outcomes(survived[case], 3)
        assert flags.mean() == pytest.approx(record["part"]["summary"]["dr"][case])
    # a part from before outcomes were saved: the paired test cannot use it, so it runs again
    del record["part"]["summary"]["dr"]["survived"]
    part.write_text(json.dumps(record))
    evaluate({"dr": smoke_checkpoints["dr"]}, ["survival"], s, out, resume=True)
    assert "survived" in json.loads(part.read_text())["part"]["summary"]["dr"]
    assert "lacks survived (made by older code): measuring it again" in capsys.readouterr().err
    # each case's rate is the robots' mean over both signs
    sign = protocols.survival_signs(s.seed, 3).reshape(3, 3)
    summary = json.loads(part.read_text())["part"]["summary"]["dr"]
    for c, case in enumerate("xyz"):
        by_sign, plus = summary["by_sign"][case], (sign[c] > 0).sum()
        parts = [(plus, by_sign["+"]), (3 - plus, by_sign["-"])]
        assert sum(n * rate for n, rate in parts if n) / 3 == pytest.approx(summary[case])


class _Recording:
    """Settings that note which fields are read."""

    def __init__(self, settings: protocols.Settings) -> None:
        self._settings, self.read = settings, set()

    def __getattr__(self, name: str):
        self.read.add(name)
        return getattr(self._settings, name)


@pytest.mark.parametrize("name", ORDER)
def test_a_protocol_reads_exactly_the_settings_it_declares(smoke_checkpoints, name):
    """What `--resume` compares (`Protocol.settings`) is what the protocol reads: a setting
    read but not declared would let a resumed evaluation keep stale numbers."""
    protocol, ctl = protocols.PROTOCOLS[name], Controller.load(smoke_checkpoints["ours"])
    s = _Recording(
        protocols.Settings(
            robots=1, survival_robots=1, seconds=0.2, progress=False, friction_cone="pyramidal"
        )
    )
    protocol.part("ours", ctl, s)
    assert s.read - {"progress"} == set(protocol.settings(protocols.Settings()))


def test_batched_sweep_matches_single_condition(smoke_checkpoints):
    """A condition inside the 63-condition batch gives the numbers it gives alone (same seed)."""
    ctl = Controller.load(smoke_checkpoints["ours"])
    s = protocols.Settings(robots=1, seconds=0.5, progress=False, friction_cone="pyramidal")
    conditions = protocols.sweep_conditions("xyz")
    full = protocols._sweep(ctl, conditions, s)
    k = 30  # y-axis, −50 + 5·(30 − 21) = −5 N
    alone = protocols._sweep(ctl, conditions[k : k + 1], s)
    np.testing.assert_allclose(full.d_force[:, k], alone.d_force[:, 0], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(full.d_vel[:, k], alone.d_vel[:, 0], rtol=1e-5, atol=1e-6)


def test_cli_takes_repeated_checkpoint_flags(smoke_checkpoints, tmp_path):
    out = tmp_path / "cli"
    ours, dr = smoke_checkpoints["ours"], smoke_checkpoints["dr"]
    args = ["evaluate", "--checkpoint", f"ours={ours}", "--checkpoint", f"dr={dr}", "--protocol", "survival"]
    cli.main([*args, "--survival-robots", "1", "--seconds", "0.2", "--out", str(out), "--no-progress"])
    assert set(json.loads((out / "metrics.json").read_text())["survival"]) == {"ours", "dr"}

    # the report's command makes the same results: rerun, it keeps every part
    report = (out / "report.md").read_text()
    command = report.split("Made with `")[1].split("`")[0]
    assert "--survival-robots 1 --seconds 0.2" in command and "--robots" not in command
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("survival/*.json")}
    cli.main([*shlex.split(command)[1:], "--no-progress"])
    assert {p: p.stat().st_mtime_ns for p in out.glob("survival/*.json")} == stamps
    assert (out / "report.md").read_text() == report


def test_bad_input_is_one_clear_line(smoke_checkpoints, capsys):
    with pytest.raises(ValueError, match="METHOD=PATH"):
        parse_checkpoints(["checkpoints/ours"])
    with pytest.raises(ValueError, match="must be one of"):
        parse_checkpoints(["fancy=x"])
    with pytest.raises(ValueError, match="at least 1"):
        protocols.Settings(robots=0)
    with pytest.raises(SystemExit):
        cli.main(["evaluate", "--checkpoint", f"dr={smoke_checkpoints['ours']}", "--out", "/tmp/x"])
    err = capsys.readouterr().err
    assert "'ours' checkpoint, but 'dr'" in err and "evaluate it as --checkpoint ours=" in err
    with pytest.raises(SystemExit):
        cli.main(["evaluate", "--checkpoint", "ours=/nonexistent", "--out", "/tmp/x"])
    assert "not found" in capsys.readouterr().err


def test_friction_diagnostic_reaches_every_protocol_env():
    plain = protocols._eval_env(2, protocols.Settings(friction_cone="pyramidal"))
    slippery = protocols._eval_env(2, protocols.Settings(friction_cone="pyramidal", friction=0.3))
    feet = plain.backend._contact_geoms
    np.testing.assert_allclose(plain.backend._friction[:, feet, 0], 0.7)  # §IV-B
    np.testing.assert_allclose(slippery.backend._friction[:, feet, 0], 0.3)
    with pytest.raises(ValueError, match="friction"):
        protocols.Settings(friction=-1.0)


def test_down_is_a_low_base_for_over_a_second_restarted_by_a_termination():
    from forceloco.eval.rollout import DOWN_HEIGHT_M, DOWN_S, count_low

    steps, limit = 120, round(DOWN_S / 0.02)  # 50 steps of 20 ms
    low, up = DOWN_HEIGHT_M - 0.05, 0.30
    height = np.full((steps, 4), up)
    height[10:, 1] = low  # robot 1: down from step 10 on
    height[10 : 10 + limit, 2] = low  # robot 2: low for exactly 1 s, then up: not down
    height[:, 3] = low  # robot 3: low throughout, but reset by a fall at step 30 and 90
    terminated = np.zeros((steps, 4), dtype=bool)
    terminated[[30, 90], 3] = True
    count, down, first = np.zeros(4, dtype=int), np.zeros(4, dtype=bool), np.full(4, -1)
    for t in range(steps):
        count = count_low(count, height[t], terminated[t])
        newly = (count > limit) & ~down
        first[newly], down = t, down | newly
    assert down.tolist() == [False, True, False, True]
    assert first[1] == 10 + limit  # the 51st low step in a row
    assert first[3] == 30 + limit + 1  # counted again from the step after the fall at 30


def test_the_summary_names_no_survival_count_where_survival_was_not_run():
    tracking = {"summary": {"ours": {"e_vel": 0.06, "e_ori": 0.02}}}
    summary = comparison_summary({"tracking": tracking}, {"ours": 10}, protocols.Settings(robots=64))
    assert summary["robots"] == {"sweep": 64, "survival": None}
    assert summary["variants"] == {"ours": {"samples": 10, "E_vel": 0.06, "E_ori": 0.02}}
