"""`forceloco train` is generated from the TrainConfig tree: typed flags with the preset's (or
the resumed run's) defaults, range checks, typo hints, and only safe changes on --resume."""

from __future__ import annotations

import pytest

from forceloco import cli
from forceloco.config import changed_fields, flag_names
from forceloco.train import checkpoint, command
from forceloco.train.config import preset_config, preset_drift
from forceloco.train.runner import train


@pytest.fixture
def started(monkeypatch):
    calls = []
    monkeypatch.setattr(command, "start", lambda *args: calls.append(args) or "ckpt")
    return calls


def test_every_config_field_is_a_typed_flag_with_the_presets_default(started):
    cli.main(
        [
            "train",
            "--preset",
            "smoke",
            "--num-envs",
            "8",
            "--env.commands.resample-s",
            "5",
            "--env.disturbances.no-pushes",
            "--env.randomization.kp-scale",
            "0.8",
            "1.2",
            "--ppo.learning-rate",
            "5e-4",
        ]
    )
    ((base, config, run_dir, _, run_name, _),) = started
    assert run_dir is None and run_name is None and base == preset_config("smoke")
    assert config.num_envs == 8 and config.iterations == 3  # the smoke preset's, untouched
    assert config.env.commands.resample_s == 5.0 and config.env.disturbances.pushes is False
    assert config.env.randomization.kp_scale == (0.8, 1.2) and config.ppo.learning_rate == 5e-4
    assert flag_names(changed_fields(base, config)) == [
        "--num-envs",
        "--ppo.learning-rate",
        "--env.commands.resample-s",
        "--env.disturbances.pushes",
        "--env.randomization.kp-scale",
    ]
    started.clear()
    cli.main(["train"])  # no flags: the cpu recipe
    assert started[0][1] == preset_config("cpu")
    started.clear()
    cli.main(["train", "--preset=smoke", "--seed=3"])  # the --flag=value form too
    assert started[0][1] == preset_config("smoke", seed=3)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--env.commands.resample-s", "-1"], "resample_s must be > 0"),
        (["--env.commands.resample-s", "abc"], "abc"),
        (["--env.comands.resample-s", "5"], "--env.commands.resample-s"),  # the closest flag
        (["--env.randomization.kp-scale", "1.2", "0.8"], "low ≤ high"),
        (["--num-envs", "0"], "num_envs must be ≥ 1"),
    ],
)
def test_bad_flags_exit_2_with_a_message_naming_them(started, capsys, args, message):
    with pytest.raises(SystemExit) as stop:
        cli.main(["train", "--preset", "smoke", *args])
    assert stop.value.code == 2 and not started
    assert message in " ".join(capsys.readouterr().err.replace("│", " ").split())


def test_resume_changes_only_iterations_and_env_of_the_saved_config(tmp_path, capsys):
    root = tmp_path / "logs"
    train(preset_config("smoke", iterations=2, save_interval=2), root / "r", progress=False)
    run = ["train", "--resume", "r", "--log-root", str(root), "--no-progress"]
    cli.main([*run, "--iterations", "3", "--env.commands.resample-s", "2"])
    saved = checkpoint.load(root / "r")
    assert saved["iteration"] == 3 and saved["config"]["iterations"] == 3
    assert saved["config"]["env"]["commands"]["resample_s"] == 2.0
    assert saved["config"]["num_envs"] == 16  # the run's own, not a preset's
    for extra, message in (
        (["--num-envs", "8"], "only --iterations and --env.* may change, not --num-envs"),
        (["--preset", "smoke"], "drop --preset"),
        (["--run-name", "x"], "--run-name names a new run"),
    ):
        with pytest.raises(SystemExit) as stop:
            cli.main([*run, "--iterations", "4", *extra])
        assert stop.value.code == 2 and message in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["train", "--resume", "nothing", "--log-root", str(root)])
    assert "no run folder" in capsys.readouterr().err


def test_preset_drift_names_what_a_run_changed_from_its_preset():
    run = preset_config("cpu", variant="dr", seed=3, iterations=10)
    assert preset_drift(run) == []  # variant, seed and budget are the run's own
    old = preset_config("cpu", ppo={"context_lr_scale": 0.1}, env={"commands": {"resample_s": 5.0}})
    assert sorted(preset_drift(old)) == ["--env.commands.resample-s", "--ppo.context-lr-scale"]
