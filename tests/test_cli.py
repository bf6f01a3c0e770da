import json

import imageio.v2 as imageio
import numpy as np
import pytest

from forceloco import cli
from forceloco.render.scene import Go1Renderer
from forceloco.robot.model import render_model


def test_play_writes_video_and_png(tmp_path):
    video, png = tmp_path / "r.mp4", tmp_path / "r.png"
    cli.main(["play", "--seconds", "0.4", "--video", str(video), "--png", str(png), "--fps", "25"])
    frame = imageio.imread(png)
    assert frame.shape == (360, 480, 3) and frame.std() > 10
    frames = imageio.mimread(video)
    assert len(frames) == 10


def test_force_arrow_is_drawn():
    qpos = render_model().key_qpos[0]
    with Go1Renderer(160, 120) as renderer:
        plain = renderer.frame(qpos).astype(int)
        arrow = renderer.frame(qpos, np.array([0.0, 0.0, 40.0])).astype(int)
    orange = (arrow[..., 0] > 180) & (arrow[..., 2] < 90)
    assert orange.sum() > 20 and ((plain[..., 0] > 180) & (plain[..., 2] < 90)).sum() == 0


def test_play_without_output_is_a_clear_error(capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["play", "--seconds", "0.1"])
    assert exit_info.value.code == 2
    assert "give --video" in capsys.readouterr().err


def test_bench_env_writes_both_rates(tmp_path):
    out = tmp_path / "env.json"
    cli.main(["bench", "env", "--envs", "4", "--steps", "5", "--nthread", "1", "--json", str(out)])
    result = json.loads(out.read_text())
    assert result["raw_batch_steps_per_s"] > 0 and result["env_steps_per_s"] > 0
    assert result["ratio_env_over_raw"] == pytest.approx(
        result["env_steps_per_s"] / result["raw_batch_steps_per_s"]
    )
    assert result["machine"]["cpus"] >= 1


def test_only_the_projects_errors_become_one_line_messages(monkeypatch, capsys):
    import forceloco.cli as cli_module

    def broken() -> None:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli_module, "check", broken)
    with pytest.raises(ZeroDivisionError):  # an internal bug keeps its traceback
        cli_module.main(["check"])
    with pytest.raises(SystemExit) as stop:
        cli_module.main(["play", "--seconds", "0", "--png", "x.png"])
    assert stop.value.code == 2 and "--seconds must cover" in capsys.readouterr().err


def test_a_reader_that_leaves_early_gets_no_traceback():
    import os
    import subprocess
    import sys

    read, write = os.pipe()
    os.close(read)  # like `forceloco train --help | head` once head has exited
    try:
        done = subprocess.run(
            [sys.executable, "-m", "forceloco.cli", "train", "--help"],
            stdout=write,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    finally:
        os.close(write)
    assert done.returncode == 141 and done.stderr == ""
