"""`forceloco viewer`: MuJoCo's interactive viewer with the policy walking in real time.

One Go1 in the training physics (dt 0.005 s, 50 Hz policy through the deployment runtime).
Command mode: the keyboard sets (v_x, v_y, ω_z) within the model's trained ranges. The user
pushes or pulls any body with MuJoCo's perturbation (double-click a body, then Ctrl +
right-drag); that force is applied and drawn (orange) beside the policy's estimate ξ̂ (blue),
both in N on the overlay. `--leash`: the estimate drives the guidance layer instead, so the
mouse leads the robot like a leash. P toggles a 5 kg payload (−49 N on the trunk).

`viewer.sync()` zeroes `xfrc_applied` and writes the mouse perturbation into it, so the
human's force is read right after each sync and the payload is added after that.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from forceloco.deploy.runtime import Runtime
from forceloco.deploy.single_robot import SimGo1
from forceloco.interaction.guidance import Guidance, GuidanceConfig
from forceloco.render import RenderError
from forceloco.render.scene import ARROW_LIFT, ARROW_RGBA, ESTIMATE_RGBA, add_force_arrow
from forceloco.robot import go1

PAYLOAD_KG = 5.0
#: GLFW key codes → command change (v_x m/s, v_y m/s, ω_z rad/s) per press
KEY_STEPS = {
    265: (0.25, 0.0, 0.0),  # up
    264: (-0.25, 0.0, 0.0),  # down
    263: (0.0, 0.0, 0.25),  # left: turn left
    262: (0.0, 0.0, -0.25),  # right
    44: (0.0, 0.25, 0.0),  # ",": step left
    46: (0.0, -0.25, 0.0),  # ".": step right
}
KEY_STOP = 259  # backspace: zero command
KEY_PAYLOAD = 80  # P


@dataclass
class ViewerState:
    """What the keyboard changes (key callbacks run on the viewer's thread)."""

    limits: np.ndarray
    command: np.ndarray = field(default_factory=lambda: np.zeros(3))
    payload: bool = False

    def on_key(self, key: int) -> None:
        if key in KEY_STEPS:
            self.command = np.clip(self.command + KEY_STEPS[key], -self.limits, self.limits)
        elif key == KEY_STOP:
            self.command = np.zeros(3)
        elif key == KEY_PAYLOAD:
            self.payload = not self.payload


def readout(figures: dict) -> str:
    """One stdout line: time, applied and estimated force (N, base frame), command."""
    applied, estimate = np.round(figures["applied_force_base"], 1), np.round(figures["estimate_base"], 1)
    return (
        f"t {figures['t']:5.1f} s  applied {applied.tolist()} N  estimate {estimate.tolist()} N  "
        f"command {np.round(figures['command'], 2).tolist()}"
    )


def overlay(state: ViewerState, leash: bool, human_base: np.ndarray, estimate: np.ndarray, t: float) -> list:
    """The text overlay: mode, command, applied and estimated force (N, base frame)."""
    left = "\n".join(
        [
            "mode",
            "command (vx, vy, wz)",
            "applied force (N, base)",
            "estimate xi (N, base)",
            "payload 5 kg (P)",
            "time",
        ]
    )
    right = "\n".join(
        [
            "leash (drag the robot)" if leash else "keys: arrows , . backspace",
            " ".join(f"{c:+.2f}" for c in state.command),
            " ".join(f"{f:+6.1f}" for f in human_base),
            " ".join(f"{f:+6.1f}" for f in estimate),
            "on" if state.payload else "off",
            f"{t:.1f} s",
        ]
    )
    return [(mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos.mjGRID_TOPLEFT, left, right)]


def run_viewer(
    runtime: Runtime,
    leash: bool = False,
    seconds: float | None = None,
    screenshot: Path | None = None,
    log_every_s: float = 1.0,
    fps: float = 10.0,
    shadows: bool = False,
    panels: bool = False,
) -> dict:
    """Open the viewer and walk until it is closed or `seconds` have passed; prints the applied
    and estimated force every `log_every_s`; returns the last tick's figures.

    The display is synced at most `fps` times a second while the policy and physics keep
    their 50 Hz: with software OpenGL a frame takes longer than a 20 ms tick, and the
    perturbation force read at a sync is held until the next one. `panels`: MuJoCo's side
    panels (off: the whole window is the scene, which also renders faster)."""
    if not os.environ.get("DISPLAY"):
        raise RenderError("the viewer needs a display: set DISPLAY or run it under xvfb-run")
    import mujoco.viewer

    sim = SimGo1("training", go1.PHYSICS_DT, visual=True, training_cone=runtime.friction_cone)
    state = ViewerState(limits=np.asarray(runtime.spec["command_limits"], dtype=float))
    guidance = Guidance(GuidanceConfig(), tuple(state.limits), go1.CONTROL_DT)
    runtime.reset()
    base = sim.index.base_body
    estimate = np.zeros(3)
    human = np.zeros((sim.model.nbody, 6))  # the mouse perturbation read at the last sync
    figures: dict = {}
    largest = 0.0  # N, the largest applied force seen (printed at the end)
    with mujoco.viewer.launch_passive(
        sim.model, sim.data, key_callback=state.on_key, show_left_ui=panels, show_right_ui=panels
    ) as handle:
        flags = handle.user_scn.flags  # synced into the viewer's own scene
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = shadows
        t, next_log, wall = 0.0, 0.0, time.perf_counter()
        last_sync = -np.inf
        while handle.is_running() and (seconds is None or t < seconds):
            with handle.lock():
                rot = sim.rot
                payload_world = np.array([0.0, 0.0, -PAYLOAD_KG * go1.GRAVITY * state.payload])
                applied_base = rot.T @ (human[:, :3].sum(axis=0) + payload_world)  # what ξ̂ estimates
                reading = sim.reading()
                if leash:
                    state.command = guidance(estimate[:2], reading.gyro[2])
                out = runtime.step(reading, state.command)
                estimate = out.force
                sim.data.xfrc_applied[:] = human
                sim.data.xfrc_applied[base, :3] += payload_world
                sim.tick(out.q_des)
                scene = handle.user_scn
                scene.ngeom = 0
                start = sim.data.xpos[base] + ARROW_LIFT
                add_force_arrow(scene, start, rot @ applied_base, ARROW_RGBA)
                add_force_arrow(scene, start, rot @ estimate, ESTIMATE_RGBA)
            handle.set_texts(overlay(state, leash, applied_base, estimate, t))  # takes the lock itself
            if time.perf_counter() - last_sync >= 1.0 / fps:
                handle.sync()  # draws, then replaces xfrc_applied by the mouse perturbation
                with handle.lock():
                    human = sim.data.xfrc_applied.copy()
                last_sync = time.perf_counter()
            t += go1.CONTROL_DT
            figures = {
                "t": t,
                "applied_force_base": applied_base.tolist(),
                "estimate_base": estimate.tolist(),
                "command": state.command.tolist(),
                "payload": state.payload,
            }
            largest = max(largest, float(np.linalg.norm(applied_base)))
            if t >= next_log:
                print(readout(figures), flush=True)
                next_log += log_every_s
            wall += go1.CONTROL_DT  # real time: one 20 ms tick per 20 ms of wall time
            time.sleep(max(0.0, wall - time.perf_counter()))
    print(f"largest applied force {largest:.1f} N over {t:.1f} s", flush=True)
    if screenshot is not None:
        _screenshot(sim, screenshot)
    return {**figures, "largest_applied_n": largest}


def _screenshot(sim: SimGo1, path: Path) -> None:
    """A frame of the final state, rendered as `forceloco play` renders (offscreen, same GL)."""
    from forceloco.render.scene import Go1Renderer, write_png

    with Go1Renderer(width=640, height=480) as renderer:
        write_png(path, renderer.frame(sim.data.qpos))
