"""Does a sustained push topple a standing robot more at some headings than at others?

Robots on the evaluation env (friction 0.7, standing command) meet one constant base-frame
force; their falls are binned by the initial yaw off the nearest world axis, because MuJoCo's
pyramidal friction cone holds μN along the world axes but μN/√2 at 45° to them
(docs/physics.md#friction-cone). Every 0.5 s it also records the robots still up: their share,
their mean estimate (v m/s, ξ N, base frame) and their true v, which shows a slow drift before
late falls. Prints a table (and with --timeline that record) and writes JSON.

python scripts/push_by_yaw.py checkpoints/ours --force 80 0 0 [--friction-cone pyramidal] \
    [--onset-s 1] [--friction 0.85] [--true-estimates [lin_vel] [force]] [--robots 512] \
    [--seconds 15] [--timeline] [--json out.json]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import get_args

import numpy as np

import forceloco
from forceloco.env import layout
from forceloco.env.spatial import quat_to_rotmat, yaw
from forceloco.eval import rollout
from forceloco.eval.controller import Controller
from forceloco.results import write_json
from forceloco.robot import go1
from forceloco.train import checkpoint

BIN_DEG = 9.0  # five bins from 0° (along a world axis) to 45° (diagonal)
SETTLED_S = 1.0  # the estimate is averaged from this long after the onset
TIMELINE_S = 0.5  # spacing of the timeline's rows


class Recording:
    """A controller that keeps each step's estimate (N, 6: v m/s, ξ N) and the true base
    velocity it is read from (N, 3, m/s), base frame."""

    def __init__(self, controller: Controller) -> None:
        self.controller, self.estimates, self.velocities = controller, [], []

    def __call__(self, obs):
        actions, estimates = self.controller(obs)
        if estimates is not None:
            self.estimates.append(estimates.astype(float))
        self.velocities.append(obs["critic"][:, layout.CRITIC.slice("lin_vel")].astype(float))
        return actions, estimates


def timeline(recording: Recording, fall_step: np.ndarray, every: int) -> list[dict]:
    """Every `every` steps: the share of robots not yet fallen, their mean true v and (where the
    controller estimates) their mean estimated v and ξ, base frame."""
    rows = []
    for t in range(0, len(recording.velocities), every):
        up = (fall_step < 0) | (fall_step > t)
        row = {"t_s": t * go1.CONTROL_DT, "up": float(up.mean()), "velocity_mps": None}
        row |= {"estimated_velocity_mps": None, "estimated_force_n": None}
        if up.any():
            row["velocity_mps"] = recording.velocities[t][up].mean(axis=0).tolist()
            if recording.estimates:
                row["estimated_velocity_mps"] = recording.estimates[t][up, :3].mean(axis=0).tolist()
                row["estimated_force_n"] = recording.estimates[t][up, 3:].mean(axis=0).tolist()
        rows.append(row)
    return rows


def quartiles(values: np.ndarray) -> list[float] | None:
    """Min, quartiles and max of `values`; None when empty."""
    return np.percentile(values, [0, 25, 50, 75, 100]).tolist() if len(values) else None


def given(names: list[str] | None) -> tuple[str, ...]:
    """What `--true-estimates` asks for: nothing when absent, both v and ξ when bare."""
    return () if names is None else tuple(names or layout.TARGETS.names)


def label(true_estimates: Sequence[str]) -> str:
    """ " (true lin_vel, force)" for the estimates the actor was given, "" for none."""
    return f" (true {', '.join(true_estimates)})" if true_estimates else ""


def push_parser(doc: str, force: list[float], robots: int, seconds: float) -> argparse.ArgumentParser:
    """The options every sustained-push diagnostic shares (this script's and
    falls_by_command.py's), with their defaults: force (base frame, N), robots, seconds."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--force", type=float, nargs=3, default=force, help="base frame, N")
    parser.add_argument("--robots", type=int, default=robots)
    parser.add_argument("--seconds", type=float, default=seconds)
    parser.add_argument(
        "--friction-cone", choices=get_args(go1.FrictionCone), default=None, help="default: its training cone"
    )
    parser.add_argument(
        "--true-estimates",
        nargs="*",
        choices=layout.TARGETS.names,
        default=None,
        help="the actor gets the simulator's value of these estimates (none named: both v and ξ)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=None)
    return parser


def off_axis_deg(quat: np.ndarray) -> np.ndarray:
    """(N,) degrees between each base heading (wxyz quaternions) and its nearest world axis, 0–45."""
    heading = yaw(quat_to_rotmat(quat))
    return np.degrees(np.abs((heading + np.pi / 4) % (np.pi / 2) - np.pi / 4))


def push_by_yaw(
    ckpt: Path,
    force: np.ndarray,
    robots: int,
    seconds: float,
    onset_s: float,
    cone: str | None,
    friction: float | None,
    seed: int,
    true_estimates: Sequence[str] = (),
) -> dict:
    """`cone`: None for the one the checkpoint trained on; `true_estimates`: as `Controller`'s."""
    controller = Controller.load(ckpt, true_estimates=true_estimates)
    cone = cone or controller.friction_cone
    env = forceloco.make_env(robots, seed=seed, mode="eval", friction_cone=cone)
    env.reset()
    if friction is not None:
        env.set_friction(friction)
    off_axis = off_axis_deg(env.backend.qpos[:, 3:7])
    onset = round(onset_s / go1.CONTROL_DT)
    env.set_command(np.zeros(3))
    env.set_force(force if onset == 0 else np.zeros(3))

    def switch_on(t: int, env) -> None:
        if onset and t == onset:
            env.set_force(force)

    recording = Recording(controller)
    res = rollout.run(env, recording, round(seconds / go1.CONTROL_DT), schedule=switch_on)
    fell, step = res.fell[0], res.fall_step[0]
    settled = onset + round(SETTLED_S / go1.CONTROL_DT)
    estimate = None  # the survivors' mean estimate once settled: what the actor believes
    if recording.estimates and (~fell).any() and settled < len(recording.estimates):
        estimate = np.stack(recording.estimates)[settled:, ~fell, 3:].mean(axis=(0, 1)).tolist()
    after_onset = (step[fell] - onset) * go1.CONTROL_DT
    bins = []
    for low in np.arange(0.0, 45.0, BIN_DEG):
        members = (off_axis >= low) & (off_axis < low + BIN_DEG)
        rate = float(fell[members].mean()) if members.any() else None
        bins.append(
            {"off_axis_deg": [float(low), float(low + BIN_DEG)], "robots": int(members.sum()), "fell": rate}
        )
    return {
        "source": checkpoint.source(ckpt),  # the file measured and its SHA-256
        "force_base_n": force.tolist(),
        "friction_cone": cone,
        "true_estimates": list(true_estimates),
        "friction": float(env.backend.friction()[0]),
        "onset_s": onset_s,
        "seconds": seconds,
        "seed": seed,
        "robots": robots,
        "fell": float(fell.mean()),
        "survivors_estimate_n": estimate,
        "fall_after_onset_s": quartiles(after_onset),
        "by_off_axis_yaw": bins,
        "timeline": timeline(recording, step, round(TIMELINE_S / go1.CONTROL_DT)),
    }


def print_timeline(rows: list[dict]) -> None:
    """The timeline as a Markdown table: x components of v (true, estimated) and ξ̂."""
    print("| t (s) | up | v_x (m/s) | estimated v_x (m/s) | estimated ξ_x (N) |")
    print("|---|---|---|---|---|")
    for r in rows:
        cells = [r["velocity_mps"], r["estimated_velocity_mps"], r["estimated_force_n"]]
        shown = ["–" if c is None else f"{c[0]:.2f}" for c in cells[:2]]
        shown.append("–" if cells[2] is None else f"{cells[2][0]:.1f}")
        print(f"| {r['t_s']:.1f} | {100 * r['up']:.0f} % | " + " | ".join(shown) + " |")


def main() -> None:
    parser = push_parser(__doc__, force=[80.0, 0.0, 0.0], robots=512, seconds=15.0)
    parser.add_argument(
        "--onset-s", type=float, default=0.0, help="force on from this time, s (0: from the drop)"
    )
    parser.add_argument("--friction", type=float, default=None, help="instead of the evaluation's 0.7")
    parser.add_argument("--timeline", action="store_true", help="print the robots still up every 0.5 s")
    a = parser.parse_args()
    result = push_by_yaw(
        a.checkpoint,
        np.array(a.force),
        a.robots,
        a.seconds,
        a.onset_s,
        a.friction_cone,
        a.friction,
        a.seed,
        given(a.true_estimates),
    )
    print(
        f"{result['source']['checkpoint']}{label(result['true_estimates'])}: "
        f"{a.force} N base frame "
        f"from {a.onset_s:g} s, {result['friction_cone']} cone, friction {result['friction']:g}, "
        f"{a.robots} robots × {a.seconds:g} s: {100 * result['fell']:.1f} % fell"
    )
    for b in result["by_off_axis_yaw"]:
        low, high = b["off_axis_deg"]
        rate = "–" if b["fell"] is None else f"{100 * b['fell']:5.1f} %"
        print(f"  yaw {low:2.0f}–{high:2.0f}° off a world axis: {b['robots']:4d} robots, {rate} fell")
    if result["survivors_estimate_n"] is not None:
        cells = ", ".join(f"{v:.1f}" for v in result["survivors_estimate_n"])
        print(f"  the survivors' estimate from {SETTLED_S:g} s after the onset: ({cells}) N")
    if result["fall_after_onset_s"]:
        print(
            "  falls after the onset, s (min, quartiles, max):",
            np.round(result["fall_after_onset_s"], 2).tolist(),
        )
    if a.timeline:
        print_timeline(result["timeline"])
    if a.json:
        write_json(a.json, result, indent=1)


if __name__ == "__main__":
    main()
