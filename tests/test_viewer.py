"""The interactive viewer under a virtual display (Xvfb), with a scripted mouse drag whose
force must show up in the applied-force readout."""

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from forceloco.render.viewer import KEY_PAYLOAD, KEY_STEPS, KEY_STOP, ViewerState, readout

CHECKPOINT = Path(__file__).resolve().parents[1] / "checkpoints" / "ours"


def test_keys_set_commands_within_the_trained_ranges():
    state = ViewerState(limits=np.array([1.5, 1.0, 1.0]))
    for _ in range(10):
        state.on_key(265)  # up: +0.25 m/s each
    state.on_key(263)
    np.testing.assert_allclose(state.command, [1.5, 0.0, 0.25])  # clipped at 1.5 m/s
    state.on_key(KEY_PAYLOAD)
    assert state.payload
    state.on_key(KEY_STOP)
    assert not state.command.any() and set(KEY_STEPS) == {265, 264, 263, 262, 44, 46}
    line = readout(
        {
            "t": 1.0,
            "applied_force_base": [1.0, 2.0, 3.0],
            "estimate_base": [0.0, 0.0, -49.0],
            "command": [0.0] * 3,
        }
    )
    assert "applied [1.0, 2.0, 3.0] N" in line and "estimate [0.0, 0.0, -49.0] N" in line


@pytest.fixture
def display():
    if shutil.which("Xvfb") is None or shutil.which("xdotool") is None:
        pytest.skip("needs Xvfb and xdotool (scripts/install_system_deps.sh)")
    number = 90 + os.getpid() % 9
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "800x600x24"], stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    yield f":{number}"
    server.terminate()
    server.wait()


def _applied(lines: list[str]) -> list[np.ndarray]:
    found = [re.search(r"applied \[([^\]]*)\] N", line) for line in lines]
    return [np.array([float(v) for v in m.group(1).split(",")]) for m in found if m]


def test_viewer_walks_and_reports_a_scripted_mouse_drag(display, tmp_path):
    env = {**os.environ, "DISPLAY": display, "MUJOCO_GL": "glfw"}
    shot = tmp_path / "viewer.png"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "forceloco.cli",
            "viewer",
            "--checkpoint",
            str(CHECKPOINT),
            "--seconds",
            "12",
            "--screenshot",
            str(shot),
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    xdo = ["xdotool"]

    def run(*args):
        subprocess.run([*xdo, *args], env=env, check=True, timeout=10)

    window, deadline = [], time.time() + 60  # a loaded machine opens the window late
    while not window and time.time() < deadline and proc.poll() is None:
        time.sleep(0.5)
        window = subprocess.run(
            [*xdo, "search", "--onlyvisible", "--name", "MuJoCo"], env=env, capture_output=True, text=True
        ).stdout.split()
    assert window, f"no MuJoCo window (viewer exit code {proc.poll()})"
    time.sleep(2.0)  # the robot stands
    geometry = subprocess.run(
        [*xdo, "getwindowgeometry", window[0]], env=env, capture_output=True, text=True
    ).stdout
    width, height = map(int, re.search(r"Geometry: (\d+)x(\d+)", geometry).group(1, 2))
    x, y = int(0.49 * width), int(0.37 * height)  # the trunk, seen by the viewer's default camera
    run("mousemove", "--window", window[0], str(x), str(y))
    run("click", "--repeat", "2", "--delay", "80", "1")  # double-click selects the body under the cursor
    time.sleep(1.5)  # software GL: the viewer handles the click at its next frame
    run("keydown", "ctrl", "mousedown", "3")
    for k in range(20):  # Ctrl + right-drag: a perturbation force towards the cursor
        run("mousemove", "--window", window[0], str(x + 6 * k), str(y))
        time.sleep(0.1)
    time.sleep(2.0)
    run("mouseup", "3", "keyup", "ctrl")
    out, err = proc.communicate(timeout=240)  # software GL: slow on a loaded machine
    assert proc.returncode == 0, err
    assert len(_applied(out.splitlines())) >= 2  # a readout every simulated second
    largest = float(re.search(r"largest applied force ([\d.]+) N", out).group(1))
    assert largest > 5.0, out  # the drag's force reached the applied-force readout
    assert shot.stat().st_size > 10_000
