"""A short real training run whose estimation loss moves; checkpoints, resume and bad input."""

import csv

import pytest
import torch

from forceloco.eval.controller import Controller
from forceloco.train import checkpoint, run_folder
from forceloco.train.config import PRESETS, preset_config
from forceloco.train.run_folder import RunFolderError
from forceloco.train.runner import resume, train


@pytest.fixture(scope="module")
def ours_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("logs") / "ours"
    cfg = preset_config("smoke", num_envs=64, steps_per_env=24, iterations=6, save_interval=3)
    train(cfg, run, progress=False)
    return run


def test_training_writes_logs_and_checkpoints(ours_run):
    assert sorted(p.name for p in ours_run.glob("model_*.pt")) == ["model_3.pt", "model_6.pt"]
    rows = list(csv.DictReader((ours_run / "metrics.csv").open()))
    assert len(rows) == 6
    aux = [float(r["loss/aux"]) for r in rows]
    assert aux[-1] < 0.8 * aux[0]  # L_adapt falls from the first iteration
    assert float(rows[-1]["estimation/force_rmse_n"]) > 0
    assert list(ours_run.glob("events.out.tfevents.*"))


def test_resume_continues_counters_and_state(ours_run):
    before = checkpoint.load(ours_run)
    resume(ours_run, iterations=7, progress=False)
    after = checkpoint.load(ours_run)
    assert after["iteration"] == 7
    count = "normalizers.history.count"
    assert float(after["model"][count]) > float(before["model"][count])
    assert after["optimizer"]["state"][0]["step"] > before["optimizer"]["state"][0]["step"]
    rows = list(csv.DictReader((ours_run / "metrics.csv").open()))
    assert [int(r["iteration"]) for r in rows] == list(range(1, 8))


def test_refuses_to_overwrite_a_run(ours_run):
    with pytest.raises(RunFolderError, match="--resume"):
        train(preset_config("smoke"), ours_run, progress=False)


def test_wrong_variant_and_missing_checkpoint_are_clear(ours_run, tmp_path):
    with pytest.raises(checkpoint.CheckpointError, match="'ours' checkpoint, but 'dr'"):
        Controller.load(ours_run, variant="dr")
    with pytest.raises(checkpoint.CheckpointError, match="not found"):
        checkpoint.load(tmp_path / "nope.pt")
    junk = tmp_path / "junk.pt"
    junk.write_text("hello")
    with pytest.raises(checkpoint.CheckpointError, match="not a forceloco checkpoint"):
        checkpoint.load(junk)
    checkpoint.write(tmp_path / "old.pt", {"layout": {"policy": 48}})
    with pytest.raises(checkpoint.CheckpointError, match="layout"):
        checkpoint.load(tmp_path / "old.pt")
    torch.save({"format": 1, "model": {}}, tmp_path / "v1.pt")
    with pytest.raises(checkpoint.CheckpointError, match="format 2 expected"):
        checkpoint.load(tmp_path / "v1.pt")


def test_a_checkpoint_file_is_its_payload_and_little_more(ours_run):
    path = ours_run / "model_6.pt"
    payload = torch.load(path, map_location="cpu", weights_only=False)["payload"]
    assert path.stat().st_size < len(payload) + 4096


def test_a_corrupted_checkpoint_is_refused(ours_run, tmp_path):
    data = bytearray((ours_run / "model_3.pt").read_bytes())
    middle = len(data) // 2
    data[middle : middle + 400] = bytes(b ^ 0xFF for b in data[middle : middle + 400])
    (tmp_path / "bad.pt").write_bytes(bytes(data))
    with pytest.raises(checkpoint.CheckpointError, match=r"corrupted|damaged"):
        checkpoint.load(tmp_path / "bad.pt")


@pytest.mark.parametrize("variant", ["dr", "ia", "oracle"])
def test_every_variant_trains(tmp_path, variant):
    """Smoke-sized, with the cpu recipe's PPO and env settings (the final runs' algorithm)."""
    cpu = PRESETS["cpu"]
    cfg = preset_config("smoke", variant=variant, ppo=cpu["ppo"], env=cpu["env"])
    last = train(cfg, tmp_path / variant, progress=False)
    ctl = Controller.load(last, variant=variant)
    assert ctl.variant == variant


def test_slim_checkpoint_loads_for_inference_but_not_for_resume(ours_run, tmp_path):
    from forceloco.train.runner import Runner

    shipped = tmp_path / "ship"
    shipped.mkdir()
    checkpoint.slim(checkpoint.latest(ours_run), shipped / "model.pt")
    assert Controller.load(shipped).variant == "ours"  # a folder with model.pt loads too
    ckpt = checkpoint.load(shipped)
    assert ckpt["optimizer"] is None and ckpt["slim"]
    runner = Runner(preset_config("smoke"), tmp_path / "r")
    with pytest.raises(checkpoint.CheckpointError, match="slim"):
        runner.restore(ckpt)


def test_env_overrides_are_typed_validated_and_reach_the_env(tmp_path):
    from forceloco.config import ConfigError
    from forceloco.train.runner import Runner

    env = {"commands": {"resample_s": "5"}, "disturbances": {"pushes": "False"}, "episode_s": "10"}
    cfg = preset_config("smoke", env=env)
    assert cfg.env.commands.resample_s == 5.0 and cfg.env.disturbances.pushes is False
    assert cfg.env.commands.standing_share == 0.15  # untouched fields keep their defaults
    runner = Runner(cfg, tmp_path / "run")
    assert runner.env.cfg.commands.resample_s == 5 and runner.env.max_steps == 500
    bad = {
        "did you mean 'resample_s'": {"commands": {"resample": "5"}},
        "resample_s is a number, got 'abc'": {"commands": {"resample_s": "abc"}},
        "resample_s must be > 0": {"commands": {"resample_s": "-1"}},
        "pushes is true or false": {"disturbances": {"pushes": "maybe"}},
        "friction_range takes 2": {"disturbances": {"friction_range": "0.5"}},
        "low ≤ high": {"disturbances": {"friction_range": "1.2,0.5"}},
    }
    for message, changes in bad.items():
        with pytest.raises(ConfigError, match=message):
            preset_config("smoke", env=changes)
    ranged = preset_config("smoke", env={"disturbances": {"friction_range": "0.4,1.0"}})
    assert ranged.env.disturbances.friction_range == (0.4, 1.0)


def test_run_folder_and_checkpoint_hold_the_resolved_config(ours_run):
    import json

    from forceloco.train.config import config_from_dict

    saved = json.loads((ours_run / "config.json").read_text())
    assert saved["env"]["rewards"]["base_height"] == -50.0  # every field, not only overrides
    assert saved["env"]["disturbances"]["force_max"] == 70.0
    assert config_from_dict(saved) == config_from_dict(checkpoint.load(ours_run)["config"])


def test_resume_with_env_overrides_saves_them(ours_run):
    import json

    resume(ours_run, iterations=8, progress=False, env={"commands": {"resample_s": "5"}})
    assert checkpoint.load(ours_run)["config"]["env"]["commands"]["resample_s"] == 5.0
    assert json.loads((ours_run / "config.json").read_text())["env"]["commands"]["resample_s"] == 5.0


def test_resumed_logger_drops_iterations_past_the_checkpoint(tmp_path):
    from forceloco.train.logger import RunLogger, read_csv

    logger = RunLogger(tmp_path)
    for it in range(1, 6):  # an interrupted process logged 1–5, its last checkpoint was 3
        logger.log(it, {"loss": float(it)})
    logger.close()
    logger = RunLogger(tmp_path, start_iteration=3)
    logger.log(4, {"loss": 40.0})
    logger.close()
    stats = read_csv(tmp_path / "metrics.csv")
    assert stats["iteration"] == [1.0, 2.0, 3.0, 4.0]
    assert stats["loss"] == [1.0, 2.0, 3.0, 40.0]


def test_init_from_warm_starts_a_new_run_with_other_envs(tmp_path):
    import dataclasses

    from forceloco.train.runner import Runner

    source = train(preset_config("smoke", iterations=2), tmp_path / "src", progress=False)
    src = checkpoint.load(source)
    cfg = preset_config("smoke", num_envs=24, iterations=3, seed=7, init_from=str(source))
    runner = Runner(cfg, tmp_path / "warm")
    runner.warm_start(src)
    for name, value in runner.policy.state_dict().items():
        assert torch.equal(value, src["model"][name]), name
    assert runner.ppo.learning_rate == src["learning_rate"] and runner.iteration == 2
    last = checkpoint.load(train(cfg, tmp_path / "warm2", progress=False))
    assert last["iteration"] == 3 and last["config"]["init_from"] == str(source)
    assert last["config"]["num_envs"] == 24
    assert src["samples"] == 16 * 8 * 2 and last["samples"] == src["samples"] + 24 * 8
    legacy = {k: v for k, v in last.items() if k != "samples"}  # from before samples were recorded
    assert checkpoint.samples(legacy) == 24 * 8 * 3  # its own run's envs × steps × iterations
    steps = cfg.ppo.epochs * cfg.ppo.minibatches  # Adam steps of the one new iteration
    assert last["optimizer"]["state"][0]["step"] == src["optimizer"]["state"][0]["step"] + steps
    rows = list(csv.DictReader((tmp_path / "warm2" / "metrics.csv").open()))
    assert [int(r["iteration"]) for r in rows] == [3]
    with pytest.raises(ValueError, match="already at iteration 2"):
        train(dataclasses.replace(cfg, iterations=2), tmp_path / "short", progress=False)
    with pytest.raises(checkpoint.CheckpointError, match="'dr' was asked for; pass --variant ours"):
        train(dataclasses.replace(cfg, variant="dr"), tmp_path / "dr", progress=False)


def test_ship_checkpoint_joins_a_warm_started_chain(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    source = train(preset_config("smoke", iterations=2), tmp_path / "src", progress=False)
    cfg = preset_config("smoke", num_envs=24, iterations=4, init_from=str(source))
    train(cfg, tmp_path / "warm", progress=False)
    script = Path(__file__).parents[1] / "scripts" / "ship_checkpoint.py"
    dest = tmp_path / "ship"

    def ship(run: str) -> str:
        done = subprocess.run(
            [sys.executable, str(script), run, str(dest), "--command", "c"], capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr[-3000:]  # the traceback, if it failed
        return done.stdout

    ship(str(tmp_path / "warm"))
    rows = list(csv.DictReader((dest / "metrics.csv").open()))
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3, 4]  # source to 2, warm run 3-4
    shipped = checkpoint.load(dest)
    assert shipped["slim"] and shipped["iteration"] == 4
    assert checkpoint.samples(shipped) == 16 * 8 * 2 + 24 * 8 * 2
    card = (dest / "TRAINING.md").read_text()
    assert "4 (16 envs to 2 then 24 envs to 4) × 8 steps = 640 samples" in card
    where = run_folder.machine_of(run_folder.read_sessions(tmp_path / "warm")[0])
    # read from the run's sessions.csv, which starts where the warm start did
    assert f"- training time (machine not recorded before iteration 2, {where} from iteration 2): " in card

    # results made from the shipped model stay while the same model is shipped again, and go
    # when another one replaces it
    (dest / "acceptance").mkdir()
    (dest / "acceptance" / "check.json").write_text("{}")
    (dest / "check.json").write_text("{}")
    ship(str(tmp_path / "warm"))
    assert (dest / "acceptance" / "check.json").is_file() and (dest / "check.json").is_file()
    assert "removed the results of the model shipped to" in ship(str(tmp_path / "src"))
    files = {"model.pt", "config.json", "metrics.csv", "sessions.csv", "training_curves.png", "TRAINING.md"}
    assert {p.name for p in dest.iterdir()} == files
    assert (dest / "sessions.csv").read_text() == (tmp_path / "src" / "sessions.csv").read_text()
    assert checkpoint.load(dest)["iteration"] == 2
