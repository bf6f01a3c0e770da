import builtins
import hashlib
import json
from dataclasses import asdict

import numpy as np
import pytest

from forceloco import cli
from forceloco.bench import learn
from forceloco.eval import check, figures
from forceloco.eval.settings import CheckSettings
from forceloco.train import checkpoint
from forceloco.train.config import preset_config
from forceloco.train.runner import train
from tests.conftest import script_module


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("logs") / "smoke"
    train(preset_config("smoke"), run, progress=False)
    return run


def test_check_reports_walking_and_force_figures(smoke_run, tmp_path, capsys):
    out = tmp_path / "check.json"
    quick = CheckSettings(robots=4, seconds=1.0, force_robots=2, force_seconds=2.5)
    result = check.check(smoke_run, quick, json_path=out)
    written = json.loads(out.read_text())
    assert written["variant"] == "ours"
    assert written["settings"]["robots"] == 4 and written["settings"]["force_seconds"] == 2.5
    latest = checkpoint.latest(smoke_run)  # the file it measured, for tests/test_provenance.py
    assert written["source"] == {
        "checkpoint": str(latest),
        "sha256": hashlib.sha256(latest.read_bytes()).hexdigest(),
    }
    assert set(result["force"]["force_rmse_n"]) == {"+x", "-x", "+y", "-y", "+z", "-z"}
    # the standing-still reference under full-range commands is ≈ 0.69 (sqrt(1.417/3))
    assert 0.3 < result["walking"]["e_vel_standing_still"] < 1.0
    assert "E_vel" in capsys.readouterr().out


def test_check_table_reads_every_figure_from_the_check_and_survival_files(tmp_path):
    """scripts/check_table.py on hand-written files: one column per iteration in order, the
    worst of the six RMSEs, survival only where a summary sits beside the check."""

    check_table = script_module("check_table")

    def written(e_vel, falls, worst, robots=4):
        rmse = dict.fromkeys(["+x", "-x", "+y", "-y", "+z"], 1.0) | {"-z": worst}
        return {"settings": {"robots": robots}, "walking": {"e_vel": e_vel, "falls": falls},
                "force": {"force_rmse_n": rmse}}  # fmt: skip

    (tmp_path / "check_300.json").write_text(json.dumps(written(0.0586, 0, 2.154)))
    (tmp_path / "check_50.json").write_text(json.dumps(written(0.2614, 7, 0.5)))
    (tmp_path / "check_50.txt").write_text("the printed check, not read")
    rates = {"x": 0.5, "y": 0.75, "z": 1.0, "mean": 0.75}
    summary = {"robots": {"survival": 4}, "variants": {"ours": {"survival": rates}}}
    (tmp_path / "survival_50.json").write_text(json.dumps(summary))
    assert check_table.table(tmp_path).splitlines() == [
        "| iteration | 50 | 300 |",
        "|---|---|---|",
        "| E_vel | 0.261 | 0.059 |",
        "| falls in 4 | 7 | 0 |",
        "| worst ±30 N RMSE | 1.00 N | 2.15 N |",
        "| survival x / y / z (mean) | 50.0 / 75.0 / 100.0 % (75.0 %, 4 per case) |  |",
    ]
    assert check_table.table(tmp_path, first=100).splitlines()[:4] == [
        "| iteration | 300 |",
        "|---|---|",
        "| E_vel | 0.059 |",
        "| falls in 4 | 0 |",
    ]
    (tmp_path / "check_400.json").write_text(json.dumps(written(0.05, 1, 2.0, robots=64)))
    assert "| falls | 7 | 0 | 1 |" in check_table.table(tmp_path)  # robot counts differ
    dr = dict(written(0.1, 2, 0.0), force={"force_rmse_n": None, "note": "no force estimate"})
    (tmp_path / "check_450.json").write_text(json.dumps(dr))
    assert "| worst ±30 N RMSE | 1.00 N | 2.15 N | 2.00 N | – |" in check_table.table(tmp_path)
    with pytest.raises(SystemExit, match=r"no check_<iteration>\.json from iteration 500 on"):
        check_table.table(tmp_path, first=500)


def test_force_conditions_are_30n_along_each_axis():
    f = check.force_conditions()
    assert f.shape == (6, 3)
    np.testing.assert_allclose(np.abs(f).sum(axis=1), 30.0)
    np.testing.assert_allclose(f.sum(axis=0), 0.0)


def test_gaussian_smoothing():
    np.testing.assert_allclose(figures.gaussian_smooth(np.full(20, 3.0)), 3.0)
    impulse = np.zeros(41)
    impulse[20] = 1.0
    s = figures.gaussian_smooth(impulse, sigma=3.0)
    assert s.argmax() == 20 and s[20] == pytest.approx(1 / (3.0 * np.sqrt(2 * np.pi)), rel=0.01)
    with_nan = np.array([1.0, np.nan, 1.0, 1.0])
    np.testing.assert_allclose(figures.gaussian_smooth(with_nan), 1.0)


def test_curves_command_writes_png(smoke_run, tmp_path):
    out = tmp_path / "curves.png"
    cli.main(["curves", f"ours={smoke_run}", "--out", str(out)])
    assert out.stat().st_size > 10_000


def test_learn_benchmark_runs_our_update():
    rollout = learn.random_rollout(32, 4)
    from forceloco.nets.actor_critic import ActorCritic

    seconds, losses = learn.time_ours(ActorCritic("ours"), rollout, bf16=True)
    assert seconds > 0 and losses["aux"] > 0


def test_learn_benchmark_names_the_missing_reference(monkeypatch):
    real_import = builtins.__import__

    def no_rsl(name, *args, **kwargs):
        if name.startswith("rsl_rl"):
            raise ImportError("No module named 'rsl_rl'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rsl)
    from forceloco.nets.actor_critic import ActorCritic

    with pytest.raises(ImportError, match=r"pip install rsl-rl-lib==5\.5\.1"):
        learn.time_rsl_rl(ActorCritic("ours"), learn.random_rollout(8, 2))


def test_learn_benchmark_against_rsl_rl(tmp_path):
    pytest.importorskip("rsl_rl")
    out = tmp_path / "learn.json"
    learn.run(num_envs=64, steps=4, json_path=out)
    result = json.loads(out.read_text())
    assert result["rsl_rl_lib_s"] > 0 and result["forceloco_bf16_s"] > 0


def test_fall_details_find_the_last_command_change():
    dt = 0.02
    commands = np.zeros((10, 2, 3))
    commands[:, :, 0] = 1.0
    commands[4:, 0] = [-1.0, 0.5, 0.0]  # robot 0: command changes before step 4, falls at step 6
    details = check.fall_details(commands, np.array([6, -1]), dt)
    assert details == [
        {
            "robot": 0,
            "time_s": 0.14,
            "since_command_change_s": 0.06,
            "command_before": [1.0, 0.0, 0.0],
            "command_after": [-1.0, 0.5, 0.0],
        }
    ]


def test_standing_under_holds_each_condition_force_on_its_robots_with_a_zero_command(smoke_run):
    from forceloco.eval import rollout
    from forceloco.eval.controller import Controller

    forces = np.array([[0.0, 0.0, -30.0], [20.0, 0.0, 0.0], [0.0, -10.0, 5.0]])
    res, env = rollout.standing_under(Controller.load(smoke_run), forces, robots=2, seconds=0.3, seed=1)
    assert env.num_envs == 6 and res.robots == 2 and res.d_vel.shape == (15, 3)
    np.testing.assert_array_equal(env.state.command, np.zeros((6, 3)))
    np.testing.assert_allclose(res.traces["force"], np.broadcast_to(forces, (15, 3, 3)), atol=1e-9)
    assert env.cfg.mode == "eval"


def test_true_estimates_replace_only_the_named_estimates_in_the_actor_input(smoke_run):
    import torch

    from forceloco import make_env
    from forceloco.env import layout
    from forceloco.errors import UsageError
    from forceloco.eval.controller import Controller

    env = make_env(3, seed=2, mode="eval")
    obs = env.reset()
    env.set_force(np.array([[0.0, 0.0, -30.0]] * 3))
    obs, *_ = env.step(np.zeros((3, 12)))
    normal = Controller.load(smoke_run)
    a_normal, e_normal = normal(obs)
    pol = normal.policy
    with torch.no_grad():
        x = pol.normalize({k: torch.from_numpy(v) for k, v in obs.items()})
        context = pol.context(x)
    v, xi = slice(0, 3), slice(3, 6)  # [v; ξ], then z
    inputs = {
        ("lin_vel", "force"): (x["targets"], context[:, 6:]),
        ("lin_vel",): (x["targets"][:, v], context[:, xi], context[:, 6:]),
        ("force",): (context[:, v], x["targets"][:, xi], context[:, 6:]),
    }
    assert layout.TARGETS.slice("lin_vel") == v and layout.TARGETS.slice("force") == xi
    for given, parts in inputs.items():
        a_true, e_true = Controller.load(smoke_run, true_estimates=given)(obs)
        np.testing.assert_array_equal(e_true, e_normal)  # the estimator's own figures are reported
        assert not np.allclose(a_true, a_normal)
        with torch.no_grad():
            expected = pol.actor(torch.cat([x["policy"], *parts], dim=-1))
        np.testing.assert_allclose(a_true, expected.numpy(), rtol=1e-6, atol=1e-7)
    with pytest.raises(UsageError, match="true estimates of height: choose from lin_vel, force"):
        Controller.load(smoke_run, true_estimates=("height",))(obs)


def test_push_scripts_read_true_estimates_as_none_both_or_the_named(tmp_path):

    module = script_module("push_by_yaw")
    parser = module.push_parser("push", force=[80.0, 0.0, 0.0], robots=2, seconds=1.0)
    read = {
        (): (),
        ("--true-estimates",): ("lin_vel", "force"),
        ("--true-estimates", "force"): ("force",),
        ("--true-estimates", "lin_vel"): ("lin_vel",),
    }
    for words, expected in read.items():
        assert module.given(parser.parse_args(["ckpt", *words]).true_estimates) == expected
    assert module.label(("force",)) == " (true force)" and module.label(()) == ""
    with pytest.raises(SystemExit):
        parser.parse_args(["ckpt", "--true-estimates", "height"])


def test_true_estimates_refuse_a_variant_without_estimates(tmp_path):
    run = tmp_path / "dr"
    train(preset_config("smoke", variant="dr"), run, progress=False)
    with pytest.raises(SystemExit):
        cli.main(["check", str(run), "--robots", "2", "--seconds", "0.1", "--true-estimates"])


def test_check_walks_at_the_requested_friction(smoke_run, monkeypatch):
    from forceloco.env import Go1Env

    pinned = []
    original = Go1Env.set_friction

    def record(self, mu, ids=None):
        pinned.append(mu)
        original(self, mu, ids)

    monkeypatch.setattr(Go1Env, "set_friction", record)
    quick = CheckSettings(robots=2, seconds=0.2, force_robots=1, force_seconds=2.1, friction=0.4)
    result = check.check(smoke_run, quick)
    assert pinned == [0.4] and result["walking_friction"] == 0.4
    with pytest.raises(ValueError, match="friction"):
        CheckSettings(friction=0.0)
    with pytest.raises(ValueError, match="force-seconds must exceed the 2 s"):
        CheckSettings(force_seconds=1.5)  # no sample would be left for the RMSE


def test_check_and_play_run_a_checkpoint_on_the_cone_it_trained_on(smoke_run, tmp_path, monkeypatch, capsys):
    """Without --friction-cone, check builds its walking and force envs on the checkpoint's
    training cone (and says so), `play` too; the flag overrides it."""
    import dataclasses

    import forceloco
    from forceloco.render.play import load_policy

    ckpt = checkpoint.load(checkpoint.latest(smoke_run))
    ckpt["config"]["env"]["friction_cone"] = "elliptic"
    elliptic = tmp_path / "elliptic.pt"
    checkpoint.write(elliptic, ckpt)
    built, original = [], forceloco.make_env

    def record(*args, **kwargs):
        built.append(kwargs.get("friction_cone"))
        return original(*args, **kwargs)

    monkeypatch.setattr(forceloco, "make_env", record)
    quick = CheckSettings(robots=1, seconds=0.1, force_robots=1, force_seconds=2.1)
    assert check.check(elliptic, quick)["friction_cone"] == "elliptic" and built == ["elliptic"] * 2
    assert "(ours, elliptic friction cone, as trained)" in capsys.readouterr().out
    built.clear()
    pyramidal = check.check(elliptic, dataclasses.replace(quick, friction_cone="pyramidal"))
    assert pyramidal["friction_cone"] == "pyramidal" and built == ["pyramidal"] * 2
    assert "(ours, pyramidal friction cone)" in capsys.readouterr().out
    assert load_policy(str(elliptic), 0)[1] == "elliptic"
    assert load_policy("random", 0)[1] == "pyramidal"


def test_check_exits_1_when_a_check_fails_and_validates_json_first(smoke_run, tmp_path):
    out = tmp_path / "check.json"
    with pytest.raises(SystemExit) as failed:  # a 3-iteration smoke policy neither walks nor estimates
        cli.main(
            [
                "check",
                str(smoke_run),
                "--robots",
                "2",
                "--seconds",
                "2.5",
                "--force-robots",
                "1",
                "--json",
                str(out),
            ]
        )
    assert failed.value.code == 1 and json.loads(out.read_text())["pass"] == {
        "walks": False,
        "estimates_force": False,
    }
    with pytest.raises(SystemExit) as bad_path:
        cli.main(["check", str(smoke_run), "--json", str(tmp_path / "missing" / "c.json")])
    assert bad_path.value.code == 2


def test_check_resume_keeps_the_record_of_the_same_checkpoint_and_settings(
    smoke_run, tmp_path, monkeypatch, capsys
):
    """check --resume reprints the --json record measured on the same checkpoint file with the
    same settings (and still exits 1 on its failed bars); other settings are measured again.
    A record from before records held their settings counts as the defaults on its cone."""
    import dataclasses

    out = tmp_path / "check.json"
    args = ["check", str(smoke_run), "--robots", "1", "--seconds", "0.5", "--force-robots", "1"]
    args += ["--force-seconds", "2.5", "--json", str(out), "--resume"]
    with pytest.raises(SystemExit):
        cli.main(args)
    first = json.loads(out.read_text())
    assert first["settings"]["friction_cone"] == first["friction_cone"]  # resolved, as run
    capsys.readouterr()

    def measured_again(*args, **kwargs):
        raise AssertionError("measured again")

    monkeypatch.setattr(check, "walking", measured_again)
    with pytest.raises(SystemExit) as kept:
        cli.main(args)
    printed = capsys.readouterr()
    assert kept.value.code == 1 and f"{out}: kept" in printed.err
    assert f"E_vel {first['walking']['e_vel']:.3f}" in printed.out and json.loads(out.read_text()) == first
    with pytest.raises(AssertionError, match="measured again"):
        cli.main([*args[:3], "2", *args[4:]])  # two robots
    with pytest.raises(SystemExit) as no_json:
        cli.main(["check", str(smoke_run), "--resume"])
    assert no_json.value.code == 2

    source, cone = first["source"], first["friction_cone"]
    out.write_text(json.dumps({k: v for k, v in first.items() if k != "settings"}))
    as_defaults = dataclasses.replace(check.DEFAULTS, friction_cone=cone)
    assert check.kept(out, source, as_defaults) is not None
    other_cone = {"pyramidal": "elliptic", "elliptic": "pyramidal"}[cone]
    assert check.kept(out, source, dataclasses.replace(as_defaults, friction_cone=other_cone)) is None


def test_checkpoint_spread_tables_a_run_without_a_force_estimate(tmp_path):
    """scripts/checkpoint_spread.py over a DR run's checkpoints: DR has no force RMSE ("–")."""
    import subprocess
    import sys
    from pathlib import Path

    run = tmp_path / "dr"
    train(preset_config("smoke", variant="dr", iterations=2, save_interval=1), run, progress=False)
    script = Path(__file__).parents[1] / "scripts" / "checkpoint_spread.py"
    args = [str(run), str(tmp_path / "spread"), "--last", "2", "--survival-robots", "2", "--robots", "2"]
    args += ["--seconds", "0.5", "--force-robots", "1", "--force-seconds", "2.5", "--survival-seconds", "3"]
    args += ["--friction-cone", "elliptic"]
    subprocess.run([sys.executable, str(script), *args], check=True, capture_output=True)
    data = json.loads((tmp_path / "spread" / "spread.json").read_text())
    assert [r["iteration"] for r in data["rows"]] == [1, 2] and data["friction_cone"] == "elliptic"
    assert data["survival_seconds"] == 3.0
    assert all(r["force_rmse_worst"] is None for r in data["rows"])
    assert "force_rmse_worst" not in data["spread"]
    rows = (tmp_path / "spread" / "spread.md").read_text().splitlines()[2:]
    assert [row.split(" | ")[3] for row in rows] == ["–", "–"]
    # each row was written as it was measured, and a rerun takes a row of the same checkpoint
    # and settings from there (a marked one, to tell) and measures one of another file again
    saved = {i: json.loads((tmp_path / "spread" / "rows" / f"model_{i}.json").read_text()) for i in (1, 2)}
    saved[1]["part"]["E_vel"] = 9.99
    saved[2]["source"]["sha256"] = "0" * 64
    for i, row in saved.items():
        (tmp_path / "spread" / "rows" / f"model_{i}.json").write_text(json.dumps(row))
    rerun = subprocess.run([sys.executable, str(script), *args], check=True, capture_output=True, text=True)
    again = json.loads((tmp_path / "spread" / "spread.json").read_text())["rows"]
    assert [r["E_vel"] for r in again] == [9.99, data["rows"][1]["E_vel"]]
    assert "model_1.json: kept (same checkpoint file and settings)" in rerun.stderr
    assert "model_2.json was made with another checkpoint: measuring it again" in rerun.stderr
    # a folder without checkpoints is refused, not tabled empty
    missing = [sys.executable, str(script), str(tmp_path / "none"), str(tmp_path / "s2")]
    refused = subprocess.run(missing, capture_output=True, text=True)
    assert refused.returncode == 2 and "no model_<iter>.pt and config.json in" in refused.stderr
    assert not (tmp_path / "s2").exists()
    # so is a run that lost saved checkpoints (carried elsewhere with its newest only): a
    # shorter table would pass for the spread of the last two
    (run / "model_1.pt").unlink()
    partial = subprocess.run(
        [sys.executable, str(script), str(run), str(tmp_path / "s3"), *args[2:]],
        capture_output=True,
        text=True,
    )
    assert (
        partial.returncode == 2 and "lacks 1 of its last 2 saved checkpoints (model_1.pt)" in partial.stderr
    )
    assert "--last 1" in partial.stderr and not (tmp_path / "s3").exists()


def test_push_by_yaw_bins_falls_by_heading_off_the_world_axes(smoke_run, tmp_path):
    """scripts/push_by_yaw.py: headings fold onto 0–45° off the nearest world axis, and a short
    run writes a bin per 9° whose robot counts add up."""
    import subprocess
    import sys

    from forceloco.env.spatial import yaw_quat
    from forceloco.robot import go1

    module = script_module("push_by_yaw")
    yaws = np.radians([0.0, 30.0, 60.0, 100.0, -45.0, 180.0])
    np.testing.assert_allclose(
        module.off_axis_deg(yaw_quat(yaws)), [0.0, 30.0, 30.0, 10.0, 45.0, 0.0], atol=1e-9
    )

    # the timeline averages the robots not yet fallen: robot 1 falls at step 1, robot 2 never
    rec = module.Recording(controller=None)
    rec.velocities = [np.array([[1.0, 0, 0], [3.0, 0, 0], [5.0, 0, 0]])] * 3
    rec.estimates = [np.array([[0, 0, 0, 10.0, 0, 0], [0, 0, 0, 20.0, 0, 0], [0, 0, 0, 60.0, 0, 0]])] * 3
    rows = module.timeline(rec, np.array([5, 1, -1]), every=2)
    assert [r["t_s"] for r in rows] == pytest.approx([0.0, 2 * go1.CONTROL_DT])
    assert [r["up"] for r in rows] == pytest.approx([1.0, 2 / 3])
    assert [r["velocity_mps"][0] for r in rows] == pytest.approx([3.0, 3.0])
    assert [r["estimated_force_n"][0] for r in rows] == pytest.approx([30.0, 35.0])

    out = tmp_path / "yaw.json"
    args = [str(smoke_run), "--robots", "6", "--seconds", "0.6", "--onset-s", "0.2", "--json", str(out)]
    subprocess.run(
        [sys.executable, module.__file__, *args, "--friction-cone", "elliptic"],
        check=True,
        capture_output=True,
    )
    data = json.loads(out.read_text())
    assert data["friction_cone"] == "elliptic" and data["onset_s"] == 0.2
    assert [b["off_axis_deg"][0] for b in data["by_off_axis_yaw"]] == [0.0, 9.0, 18.0, 27.0, 36.0]
    assert sum(b["robots"] for b in data["by_off_axis_yaw"]) == 6
    assert [r["t_s"] for r in data["timeline"]] == pytest.approx([0.0, 0.5])
    assert all(len(r["velocity_mps"]) == 3 and len(r["estimated_force_n"]) == 3 for r in data["timeline"])
    assert data["source"] == checkpoint.source(smoke_run)  # the file measured, for tests/test_provenance.py


def test_falls_by_command_times_falls_from_the_last_command_change(smoke_run, tmp_path):
    """scripts/falls_by_command.py: the last change of a command series is found by hand, and a
    short walking run under a push writes its summary."""
    import subprocess
    import sys

    module = script_module("falls_by_command")
    commands = np.zeros((6, 3))
    commands[2:, 0] = 1.0  # changes at step 2 …
    commands[4:, 2] = -0.5  # … and at step 4
    assert [module.last_change(commands, t) for t in range(6)] == [0, 0, 2, 2, 4, 4]
    assert module.last_change(np.zeros((3, 3)), 2) == 0

    # estimate errors are scored from 2 s on, while up and more than 1 s before a first fall
    dt = module.go1.CONTROL_DT
    start, before = round(module.SETTLED_S / dt), round(module.BEFORE_FALL_S / dt)
    errors = np.zeros((start + 2 * before, 2, 6))
    errors[:, 0, 0] = 1.0  # robot 0: v̂_x 1 m/s high throughout, never falls
    errors[:, 1, 5] = -3.0  # robot 1: ξ̂_z 3 N low until it falls …
    errors[start + before :, 1, 5] = 100.0  # … and wrong in its last second and after
    errors[:start] = 50.0  # and anything before 2 s is not scored
    scored = module.estimate_errors(errors, np.array([False, True]), np.array([-1, start + 2 * before]))
    n0, n1 = 2 * before, before  # steps scored per robot
    assert scored["lin_vel"]["bias"] == pytest.approx([n0 / (n0 + n1), 0.0, 0.0])
    assert scored["lin_vel"]["rmse"] == pytest.approx([np.sqrt(n0 / (n0 + n1)), 0.0, 0.0])
    assert scored["force"]["bias"] == pytest.approx([0.0, 0.0, -3.0 * n1 / (n0 + n1)])
    assert scored["force"]["rmse"] == pytest.approx([0.0, 0.0, np.sqrt(9.0 * n1 / (n0 + n1))])

    out = tmp_path / "falls.json"
    args = [str(smoke_run), "--robots", "4", "--seconds", "2.1", "--force", "0", "0", "60"]
    args += ["--json", str(out)]  # 2.1 s: the estimate is averaged from 2 s
    subprocess.run([sys.executable, module.__file__, *args], check=True, capture_output=True)
    data = json.loads(out.read_text())
    assert data["robots"] == 4 and data["force_base_n"] == [0.0, 0.0, 60.0]
    assert 0.0 <= data["fell"] <= 1.0 and len(data["mean_estimate_n"]) == 3
    assert data["source"] == checkpoint.source(smoke_run)
    errors = data["estimate_error_up"]
    assert set(errors) == {"lin_vel", "force"} and all(len(e["rmse"]) == 3 for e in errors.values())
    assert data["true_estimates"] == []


def test_standing_lift_reads_a_known_lift_three_ways(tmp_path):
    """scripts/standing_lift.py on the shipped Ours: a 30 N lift reads about 30 N as deployed,
    the noisy controller's actions scatter around the mean with the policy's own std, the calf
    changes come out as computed by hand, the attribution's segments add up to the estimate's
    change, and the JSON holds every reading for every lift (a larger lift: the knee sags less
    while its target bends more)."""
    import subprocess
    import sys
    from pathlib import Path

    import torch

    import forceloco
    from forceloco.eval.controller import Controller

    root = Path(__file__).parents[1]
    module = script_module("standing_lift")
    controller = Controller.load(root / "checkpoints" / "ours")
    noisy = module.NoisyActions(controller, seed=0)
    env = forceloco.make_env(512, seed=0, mode="eval")
    env.reset()
    obs = env.observation
    mean, _ = controller(obs)
    actions, _ = noisy(obs)
    np.testing.assert_allclose((actions - mean).std(axis=0), noisy.std, rtol=0.15)

    from forceloco.env import layout

    low = torch.zeros(layout.HISTORY_SIZE)
    high = low.clone().view(layout.HISTORY_LENGTH, layout.POLICY.size)
    high[:, layout.POLICY.slice("joint_pos")] = torch.tensor([0.0, 0.0, 0.1] * 4)
    high[:, layout.POLICY.slice("last_action")] = torch.tensor([0.3, 0.3, -0.5] * 4)
    high = high.flatten()
    change = module.calf_change(low, high)  # q_des = q_nominal + 0.2 a
    assert change == {"calf_q_change_rad": pytest.approx(0.1), "calf_q_des_change_rad": pytest.approx(-0.1)}
    parts = module.attribution(controller, low, high)
    total = parts["estimate_high_n"] - parts["estimate_low_n"]
    assert sum(parts["segments_n"].values()) == pytest.approx(total, abs=0.02 * abs(total) + 0.1)
    assert set(parts["segments_n"]) == {seg.name for seg in layout.POLICY.segments}

    out = tmp_path / "lift.json"
    args = ["checkpoints/ours", "--lifts", "30", "50", "--robots", "2", "--seconds", "3", "--json", str(out)]
    subprocess.run([sys.executable, module.__file__, *args], check=True, cwd=root, capture_output=True)
    data = json.loads(out.read_text())
    assert data["source"]["checkpoint"].startswith("checkpoints/ours")
    assert set(data["readings"]) == set(module.READINGS)
    for reading in data["readings"].values():
        assert set(reading) == {"30", "50"} and reading["30"]["falls"] == 0
        assert 0.2 < reading["30"]["base_height_m"] < 0.3
    assert data["readings"]["deployed"]["30"]["estimate_z_n"] == pytest.approx(30.0, abs=3.0)
    assert data["attribution"]["lifts_n"] == [30.0, 50.0]
    assert data["attribution"]["calf_q_des_change_rad"] < 0.0 < data["attribution"]["calf_q_change_rad"]


def test_estimator_finetune_fits_its_own_rollouts(tmp_path):
    """scripts/estimator_finetune.py on the shipped Ours, tiny: the fine-tuned copy lowers
    L_adapt on the samples it trained on and leaves the policy's own estimator untouched."""
    from pathlib import Path

    import torch

    from forceloco.eval.controller import Controller

    root = Path(__file__).parents[1]
    module = script_module("estimator_finetune")
    controller = Controller.load(root / "checkpoints" / "ours")
    before = {k: v.clone() for k, v in controller.policy.context.estimator.state_dict().items()}
    torch.manual_seed(0)
    data = module.collect(controller, robots=8, iterations=1, seed=0)
    assert (
        data["history"].shape == (8 * module.STEPS_PER_ITERATION, 450)
        and data["standing"].dtype == torch.bool
    )
    train = torch.arange(data["targets"].shape[0])

    def rmse(estimator) -> float:
        err = module.force_errors(controller, estimator, data["history"], data["targets"])
        return float(err.pow(2).sum(1).mean().sqrt())

    tuned = module.finetune(controller, data, train, lr=1e-3, epochs=30, seed=0)
    assert rmse(tuned) < 0.8 * rmse(controller.policy.context.estimator)
    for name, value in controller.policy.context.estimator.state_dict().items():
        assert torch.equal(value, before[name])
    readings = module.lift_readings(controller, tuned, robots=1)
    assert set(readings) == {f"{lift:g}" for lift in module.LIFTS}
    assert controller.policy.context.estimator is not tuned


def test_acceptance_table_marks_each_target_met_or_missed(tmp_path, monkeypatch):
    """scripts/acceptance_table.py on hand-made acceptance files: each bar is met or missed as
    the figures say, an absent spread is "not measured", figures measured short of their
    protocol (fewer robots or seconds, or the true estimates) are not judged, a missing file
    is named."""
    import sys

    module = script_module("acceptance_table")

    def shipped(name, e_vel, falls, rmse, survival, worst, bias, sweep_pass, spread, settings=None):
        """A folder's acceptance files; `settings`: (check's settings, survival robots, sweep s),
        else a check.json from before it recorded them, 1024 robots and 10 s."""
        check_settings, robots, sweep_seconds = settings or ({}, 1024, 10.0)
        acceptance = tmp_path / name / "acceptance"
        (acceptance / "survival").mkdir(parents=True)
        fall_details = [{"since_command_change_s": 0.5}] * falls
        check_data = {"walking": {"e_vel": e_vel, "falls": falls, "fall_details": fall_details}}
        if check_settings:
            check_data["settings"] = {**asdict(CheckSettings()), **check_settings}
        check_data["force"] = {"force_rmse_n": {"+x": 1.0, "-z": rmse}}
        (acceptance / "check.json").write_text(json.dumps(check_data))
        rows = [
            {"motion": "standing", "case": "+50 N z", "menagerie": {"force_rmse_n": worst}},
            {"motion": "walking", "case": "no force", "menagerie": {"force_rmse_n": 0.5}},
        ]
        summary = {"worst_force_rmse_n": worst, "walking_bias_n": bias, "falls": 0}
        sweep = {"rows": rows, "summary": {"menagerie": summary}}  # pass: the sweep's own verdict
        sweep["settings"] = {"seconds": sweep_seconds}
        sweep["pass"] = dict(zip(("worst_force_rmse", "walking_bias", "no_falls"), sweep_pass, strict=True))
        (acceptance / "sweep.json").write_text(json.dumps(sweep))
        x, y, z = survival
        rates = {"x": x, "y": y, "z": z, "mean": (x + y + z) / 3}
        (acceptance / "survival" / "summary.json").write_text(
            json.dumps({"robots": {"survival": robots}, "variants": {"ours": {"survival": rates}}})
        )
        if spread:
            (acceptance / "spread").mkdir()
            ranges = {"survival_mean": {"min": 0.9, "max": 0.92}, "E_vel": {"min": 0.0498, "max": 0.0501}}
            (acceptance / "spread" / "spread.json").write_text(json.dumps({"spread": ranges}))
        return tmp_path / name

    good = shipped("good", 0.05, 0, 2.9, (1.0, 0.99, 0.91), 3.9, [1.4, -1.5, 0.0], (True,) * 3, spread=True)
    bad = shipped(
        "bad", 0.07, 2, 3.1, (1.0, 1.0, 0.85), 4.1, [0.0, -1.6, 0.0], (False, False, True), spread=False
    )
    assessed = {str(p): module.assess(module.load(p)) for p in (good, bad)}
    met = {name: [r["met"] for r in a["rows"]] for name, a in assessed.items()}
    # E_vel, falls, ±30 N RMSE, each case, mean, Menagerie worst, walking bias, falls, spread
    assert met[str(good)] == [True, True, True, True, True, True, True, True, None]
    # bad: mean (1 + 1 + 0.85) / 3 = 0.95 ≥ 0.946 although z misses its 90 %
    assert met[str(bad)] == [False, False, False, False, True, False, False, True, None]
    assert (assessed[str(good)]["met"], assessed[str(bad)]["met"], assessed[str(bad)]["bars"]) == (8, 2, 8)
    good_rows, bad_rows = assessed[str(good)]["rows"], assessed[str(bad)]["rows"]
    assert bad_rows[1]["figure"] == "2 (0.50, 0.50 s after a command change)"
    assert bad_rows[2]["figure"] == "3.10 N (−z)" and good_rows[5]["figure"] == "3.90 N (standing, +50 N z)"
    assert good_rows[6]["figure"] == "+1.40 / −1.50 / +0.00 N"
    # E_vel 0.0498–0.0501 prints as one figure: both ends read 0.050
    assert good_rows[8]["figure"] == "survival mean 90.0–92.0 %, E_vel 0.050"
    assert bad_rows[8]["figure"] == "not measured"
    lines = module.table(assessed).splitlines()
    assert lines[2] == "| `forceloco check` E_vel | **0.050** | 0.070 | ≤ 0.06 |"
    assert lines[-1] == "| bars met | 8 of 8 | 2 of 8 | |"

    # measured short of the protocols: shown, not judged
    quick = ({"robots": 8, "seconds": 5.0}, 256, 2.5)
    short = module.assess(
        module.load(shipped("short", 0.05, 0, 2.9, (1.0,) * 3, 3.9, [0.0] * 3, (True,) * 3, False, quick))
    )
    assert [r["met"] for r in short["rows"]] == [None, None, True] + [None] * 6
    assert (short["met"], short["bars"], short["not_judged"]) == (1, 1, 7)
    assert short["rows"][0]["figure"] == "0.050 (not judged: robots 8 < 64, seconds 5 < 30)"
    assert short["rows"][4]["figure"] == "100.0 % (not judged: survival_robots 256 < 1024)"
    assert short["rows"][7]["figure"].endswith("(not judged: seconds 2.5 < 10)")
    assert module.table({"short": short}).splitlines()[-1] == "| bars met | 1 of 1 (7 not judged) | |"
    given = ({"true_estimates": True}, 1024, 10.0)
    told = module.assess(
        module.load(shipped("told", 0.05, 0, 2.9, (1.0,) * 3, 3.9, [0.0] * 3, (True,) * 3, False, given))
    )
    assert [r["met"] for r in told["rows"][:3]] == [None] * 3 and told["bars"] == 5
    assert told["rows"][2]["figure"].endswith("(not judged: the actor was given the true estimates)")

    out = ["--json", str(tmp_path / "t.json"), "--md", str(tmp_path / "t.md")]
    monkeypatch.setattr(sys, "argv", ["acceptance_table.py", str(good), str(bad), *out])
    module.main()
    assert json.loads((tmp_path / "t.json").read_text())["targets"] == json.loads(json.dumps(assessed))
    assert (tmp_path / "t.md").read_text() == module.table(assessed)

    (good / "acceptance" / "sweep.json").unlink()
    monkeypatch.setattr(sys, "argv", ["acceptance_table.py", str(good)])
    with pytest.raises(SystemExit, match=r"sweep\.json is missing: run `bash scripts/acceptance\.sh"):
        module.main()


def test_solver_iterations_counts_the_solver_in_the_training_env(smoke_run):
    """scripts/solver_iterations.py: a walking robot's contacts take the Newton solver at least
    one iteration per physics step and no more than the model allows, under either cone."""
    module = script_module("solver_iterations")
    for cone in ("pyramidal", "elliptic"):
        row = module.solver_iterations(smoke_run, cone, robots=2, seconds=0.2)
        assert row["cone"] == cone and row["opt_iterations"] == 100
        assert 1.0 <= row["mean"] <= row["max"] <= row["opt_iterations"]
        assert row["median"] <= row["p95"] <= row["max"]
