"""Run folders survive interruption and misuse: lock, clean stop on signals, cut logs and
checkpoints on resume, refused iteration counts and run names."""

import os
import signal
import subprocess
import sys
import time

import pytest

from forceloco import cli, hardware
from forceloco.results import code_version
from forceloco.train import checkpoint
from forceloco.train.config import preset_config
from forceloco.train.logger import csv_up_to, read_csv, time_spent
from forceloco.train.run_folder import (
    RunFolderError,
    RunLock,
    machines,
    numerics,
    read_sessions,
    run_folder,
)
from forceloco.train.runner import resume, saved_line, train
from tests.test_progress import Terminal


@pytest.fixture
def smoke_run(tmp_path):
    run = tmp_path / "logs" / "r"
    train(preset_config("smoke", iterations=4, save_interval=2), run, progress=False)
    return run


def test_without_a_progress_bar_each_checkpoint_prints_its_line(tmp_path, capsys):
    run = tmp_path / "r"
    train(preset_config("smoke", iterations=4, save_interval=2), run, progress=False)
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("iteration ")]
    assert [line.split(":")[0] for line in lines] == ["iteration 2/4", "iteration 4/4"]
    assert lines[-1].endswith(f"saved {run / 'model_4.pt'}") and " s/it, 0 h 00 min left" in lines[-1]


@pytest.mark.parametrize("terminal", [False, True])
def test_a_progress_bar_is_drawn_on_a_terminal_and_a_log_gets_the_checkpoint_lines(
    tmp_path, capsys, monkeypatch, terminal
):
    screen = Terminal()
    if terminal:
        monkeypatch.setattr(sys, "stderr", screen)
    train(preset_config("smoke", iterations=4, save_interval=2), tmp_path / "r", progress=True)
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("iteration ")]
    drawn = screen.getvalue() + capsys.readouterr().err
    assert ("4/4" in drawn and "\r" in drawn) == terminal  # tqdm's bar, redrawn in place
    assert len(lines) == (0 if terminal else 2)


def test_the_checkpoint_line_paces_the_time_left_on_this_restart():
    # resumed at 10 and 30 s later at 20: 3 s/it, so 3600 iterations left take 3 h
    line = saved_line(20, 3620, (10, time.perf_counter() - 30.0), {"episode/return": 21.75}, "m.pt")
    assert line == "iteration 20/3620: 3.00 s/it, 3 h 00 min left, return 21.75, saved m.pt"
    # 239.6 min left rounds to 4 h 00 min, never "3 h 60 min"
    line = saved_line(20, 3620, (10, time.perf_counter() - 39.9333), {}, "m.pt")
    assert "3.99 s/it, 4 h 00 min left, return nan" in line


def test_a_locked_run_folder_refuses_a_second_process(tmp_path):
    run = tmp_path / "r"
    with RunLock(run):
        with pytest.raises(
            RunFolderError, match=f"in use by another training process \\(pid {os.getpid()}\\)"
        ):
            RunLock(run).__enter__()
        with pytest.raises(RunFolderError, match="in use"):
            train(preset_config("smoke"), run, progress=False)
    with RunLock(run):  # released on exit
        pass


def test_sigterm_checkpoints_at_the_iteration_boundary_and_resume_continues(tmp_path):
    root = tmp_path / "logs"
    cmd = [
        sys.executable,
        "-m",
        "forceloco.cli",
        "train",
        "--preset",
        "smoke",
        "--iterations",
        "500",
        "--run-name",
        "sig",
        "--log-root",
        str(root),
        "--no-progress",
        "--freeze-normalizers-after",
        "1",
        "--average-from",
        "1",
    ]
    proc = subprocess.Popen(
        cmd, stderr=subprocess.PIPE, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"}
    )
    metrics = root / "sig" / "metrics.csv"
    deadline = time.time() + 120
    while not (metrics.exists() and len(metrics.read_text().splitlines()) >= 4) and time.time() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "stopped by SIGTERM" in err and "--resume" in err and "Traceback" not in err
    last = checkpoint.load(root / "sig")
    rows = read_csv(metrics)
    assert last["iteration"] == rows["iteration"][-1] >= 3  # nothing since the checkpoint is lost
    assert last["average"]["count"] == last["iteration"] // 2  # the scheduled checkpoints only
    resume(root / "sig", iterations=last["iteration"] + 1, progress=False)
    assert read_csv(metrics)["iteration"] == [float(i) for i in range(1, last["iteration"] + 2)]


def test_resume_drops_a_cut_metrics_row_and_skips_a_cut_checkpoint(smoke_run):
    text = (smoke_run / "metrics.csv").read_text()
    (smoke_run / "metrics.csv").write_text(text + "5,0.1,0.")  # a crash in the middle of a row
    newest = smoke_run / "model_4.pt"
    newest.write_bytes(newest.read_bytes()[:1000])  # cut short
    with pytest.warns(UserWarning, match="skipping model_4.pt"):
        resume(smoke_run, iterations=3, progress=False)
    assert read_csv(smoke_run / "metrics.csv")["iteration"] == [1.0, 2.0, 3.0]
    assert csv_up_to("it,a\n1,2\n2,", 5) == "it,a\n1,2\n"


def test_meaningless_iterations_and_escaping_names_are_refused(smoke_run, tmp_path):
    with pytest.raises(ValueError, match="already at iteration 4"):
        resume(smoke_run, iterations=2, progress=False)
    with pytest.raises(ValueError, match="finished its 4 iterations"):
        resume(smoke_run, progress=False)
    with pytest.raises(ValueError, match="iterations must be ≥ 1"):
        preset_config("smoke", iterations=0)
    for name in ("../x", "a/b", ".hidden", ""):
        with pytest.raises(RunFolderError, match="plain folder name"):
            run_folder(tmp_path, name)
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["train", "--preset", "smoke", "--run-name", "../x", "--log-root", str(tmp_path)])
    assert exit_info.value.code == 2
    assert not (tmp_path.parent / "x").exists()


def test_a_resumed_run_repeats_the_uninterrupted_one_bit_for_bit(tmp_path):
    averaging = {"freeze_normalizers_after": 2 * 16 * 8, "average_from": 2}  # the weight average too
    cfg = preset_config("smoke", iterations=6, save_interval=3, **averaging)
    train(cfg, tmp_path / "whole", progress=False)
    cut_cfg = preset_config("smoke", iterations=3, save_interval=3, **averaging)
    train(cut_cfg, tmp_path / "cut", progress=False)
    resume(tmp_path / "cut", iterations=6, progress=False)
    whole, cut = read_csv(tmp_path / "whole" / "metrics.csv"), read_csv(tmp_path / "cut" / "metrics.csv")
    measured = [k for k in whole if not k.startswith("perf/")]
    assert len(measured) > 20
    for key in measured:
        assert cut[key] == pytest.approx(whole[key], nan_ok=True, rel=0, abs=0), key
    a, b = checkpoint.load(tmp_path / "whole"), checkpoint.load(tmp_path / "cut")
    for name, value in a["model"].items():
        assert (value == b["model"][name]).all(), name
    assert a["average"]["count"] == b["average"]["count"] == 2  # checkpoints 3 and 6
    for name, value in a["average"]["weights"].items():
        assert (value == b["average"]["weights"][name]).all(), name
    # each (re)start recorded where it began, with what code and machine
    sessions = read_sessions(tmp_path / "cut")
    assert [r["iteration"] for r in sessions] == ["0", "3"]
    assert {r["code_version"] for r in sessions} == {code_version()}
    assert all(r["bf16_autocast"] in ("True", "False") and int(r["torch_threads"]) >= 1 for r in sessions)
    assert {r["cpu_model"] for r in sessions} == {hardware.machine()}  # model and vector extension
    assert len(read_sessions(tmp_path / "whole")) == 1


def test_a_checkpoint_without_env_state_resumes_from_fresh_episodes(smoke_run):
    path = checkpoint.latest(smoke_run)
    ckpt = checkpoint.load(path)
    ckpt.pop("env_state")
    checkpoint.write(path, ckpt)
    with pytest.warns(UserWarning, match="fresh episodes"):
        resume(smoke_run, iterations=5, progress=False)
    assert checkpoint.load(smoke_run)["iteration"] == 5


def test_resume_of_a_missing_run_names_what_was_asked_and_the_runs_there(tmp_path):
    from forceloco.errors import MissingFileError
    from forceloco.train.run_folder import existing_run

    logs = tmp_path / "logs"
    (logs / "dr_cpu_s7").mkdir(parents=True)
    assert existing_run(logs, "dr_cpu_s7") == logs / "dr_cpu_s7"  # a run name
    assert existing_run(tmp_path / "x", str(logs / "dr_cpu_s7")) == logs / "dr_cpu_s7"  # a path
    with pytest.raises(MissingFileError) as err:
        existing_run(logs, "logs/nothing")
    message = str(err.value)
    assert "'logs/nothing'" in message and "logs/logs" not in message and "dr_cpu_s7" in message


def test_time_spent_separates_pauses_from_the_pace():
    # nine 60 s iterations and one paused for 600 s: 19 min logged, 10 at the median pace
    assert time_spent([60.0] * 9 + [600.0, float("nan")]) == (
        "19.0 min of rollout + update (sum of logged iteration times); 10.0 min at the median "
        "60.00 s per iteration (1 iteration over 3× the median, paused or slowed by other work, "
        "added 9.0 min)"
    )
    assert time_spent([120.0, 180.0, 240.0]).endswith("; 9.0 min at the median 180.00 s per iteration")


def test_numerics_names_each_span_of_one_precision():
    def rows(*spans: tuple[int, bool]) -> list[dict[str, str]]:
        return [{"iteration": str(i), "bf16_autocast": str(b)} for i, b in spans]

    assert numerics(rows((0, False), (950, False))) == "fp32 throughout"
    assert numerics(rows((0, True), (475, True), (2400, False), (3100, False))) == (
        "bf16 autocast from iteration 0, fp32 from iteration 2400"
    )
    assert numerics(rows((0, False), (10, True), (20, False))) == (
        "fp32 from iteration 0, bf16 autocast from iteration 10, fp32 from iteration 20"
    )
    unknown = "precision not recorded before iteration 475, bf16 autocast from iteration 475"
    assert numerics(rows((475, True))) == unknown
    assert numerics([]) == "precision not recorded"


def test_machines_names_each_span_of_one_machine():
    def rows(*spans: tuple[int, str, int]) -> list[dict[str, str]]:
        return [{"iteration": str(i), "cpu_model": m, "torch_threads": str(t)} for i, m, t in spans]

    avx2, avx512 = "AMD EPYC (AVX2)", "AMD EPYC (AVX-512)"
    one = "AMD EPYC (AVX-512), 2 torch threads throughout"
    assert machines(rows((0, avx512, 2), (1737, avx512, 2))) == one
    assert machines(rows((0, avx512, 2), (2201, avx2, 2), (3000, avx2, 4))) == (
        "AMD EPYC (AVX-512), 2 torch threads from iteration 0, AMD EPYC (AVX2), 2 torch threads from "
        "iteration 2201, AMD EPYC (AVX2), 4 torch threads from iteration 3000"
    )
    assert machines(rows((0, "", 2))) == "CPU model unknown, 2 torch threads throughout"
    assert machines([]) == "machine not recorded"
