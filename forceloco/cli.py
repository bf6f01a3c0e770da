"""The `forceloco` command. Subcommands are generated from typed functions with tyro."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Literal

import tyro

from forceloco.bench.command import bench
from forceloco.errors import ForcelocoError, MissingFileError, UsageError
from forceloco.eval.settings import CheckSettings, Settings
from forceloco.render.play import play
from forceloco.results import write_json

CHECK_DEFAULTS, EVAL_DEFAULTS = CheckSettings(), Settings()  # tyro reads the defaults


def _json_output(json: Path | None, resume: bool) -> None:
    """Refuse a --json whose folder is missing (before any measuring) and --resume without it."""
    if json is not None and not json.parent.is_dir():
        raise MissingFileError(f"--json {json}: folder {json.parent} does not exist")
    if resume and json is None:
        raise UsageError("--resume keeps the result written to --json; give --json FILE")


def check(
    checkpoint: Annotated[Path, tyro.conf.arg(help="checkpoint file or run/checkpoint folder")],
    /,
    settings: Annotated[CheckSettings, tyro.conf.arg(name="")] = CHECK_DEFAULTS,
    json: Path | None = None,
    resume: bool = False,
    progress: bool = True,
) -> None:
    """Does a checkpoint walk (E_vel ≤ 0.2, no falls) and estimate force (RMSE ≤ 5 N at ±30 N)?
    Exits 1 when a check fails.

    Args:
        json: also write the figures here.
        resume: keep the --json result where it was measured on the same checkpoint file with
            the same settings, instead of measuring it again.
        progress: show progress bars (on a terminal only).
    """
    from forceloco.eval.check import check as run

    _json_output(json, resume)
    result = run(checkpoint, settings, json_path=json, progress=progress, resume=resume)
    if not all(result["pass"].values()):
        raise SystemExit(1)  # a failed check fails the command, so scripts and CI can gate on it


def curves(
    runs: Annotated[list[str], tyro.conf.arg(help="run folders, optionally LABEL=PATH")],
    /,
    out: Path = Path("training_curves.png"),
    title: str = "",
) -> None:
    """Plot training curves of runs (raw light, Gaussian-smoothed σ = 3 samples solid)."""
    from forceloco.eval.figures import labelled_runs, training_curves

    print(f"wrote {training_curves(labelled_runs(runs), out, title)}")


Protocol = Literal["force", "tracking", "survival", "transient", "payload", "pulls", "payload-walk", "all"]


def evaluate(
    checkpoint: Annotated[
        list[str],
        tyro.conf.UseAppendAction,
        tyro.conf.arg(help="METHOD=PATH (repeat the flag), method one of ours, dr, ia, oracle"),
    ],
    protocol: list[Protocol] = ["all"],  # noqa: B006 (tyro reads the default)
    settings: Annotated[Settings, tyro.conf.arg(name="")] = EVAL_DEFAULTS,
    out: Path = Path("out/eval"),
    resume: bool = False,
) -> None:
    """Run the paper's protocols (§IV-B–§IV-E) and write metrics.csv/json, figures and report.md.

    Args:
        checkpoint: one or more METHOD=PATH (file or run folder).
        protocol: which protocols (all = every one).
        out: output folder.
        resume: keep the parts in --out made from the same checkpoints and settings; run the rest.
    """
    from forceloco.eval.evaluate import ORDER, parse_checkpoints
    from forceloco.eval.evaluate import evaluate as run

    names = list(ORDER) if "all" in protocol else list(protocol)
    run(parse_checkpoints(checkpoint), names, settings, out, resume)
    print(f"wrote {out / 'report.md'}")


def export(
    checkpoint: Annotated[Path, tyro.conf.arg(help="checkpoint file or run/checkpoint folder")],
    out: Path = Path("out/export"),
) -> None:
    """Export a checkpoint to out/model.onnx (normalizers + estimator + actor mean, one file)
    and out/layout.json (observation layout, joint order, gains, limits, source hash)."""
    from forceloco.deploy.export import export as run

    folder = run(checkpoint, out)
    print(f"wrote {folder / 'model.onnx'} and {folder / 'layout.json'}")


def _runtime(checkpoint: Path | None, onnx: Path | None):
    from forceloco.deploy.export import runtime_for

    return runtime_for(checkpoint, onnx)


LeashPath = Literal["straight", "turn180", "circle", "figure8", "stopgo", "behind"]
LeashMap = Literal["guided", "paper"]


def leash(
    checkpoint: Path | None = None,
    onnx: Path | None = None,
    path: LeashPath = "turn180",
    map: LeashMap = "guided",
    seconds: float = 20.0,
    speed: float = 0.7,
    out: Path = Path("out/leash"),
    video: bool = False,
) -> None:
    """Simulated leash guidance: a tether pulls the trunk's back toward a handle walking a
    scripted path; the commands come only from the leash map on the robot's own estimate.

    Writes out/leash.csv, out/leash.png (trajectory, heading vs reference, commands, estimated
    vs true force), out/summary.json and, with --video, out/leash.mp4.

    Args:
        checkpoint: checkpoint file or folder (exported in memory); or give --onnx.
        onnx: an export folder (model.onnx + layout.json).
        path: the handle's path: straight, turn180 (a 180° turn, radius 0.8 m),
            circle (radius 1.2 m), figure8 (two 1.2 m loops),
            stopgo (the handle stops twice for 3 s), behind (it walks round behind).
        map: guided (eq. (9) inside the guidance layer: filter, hysteresis, turn-round,
            facing turn, yaw deadband, turn-rate feed-forward, rate limits) or paper (eq. (9)
            alone, clipped to the trained ranges).
        seconds: trial length, s.
        speed: the handle's walking speed, m/s.
        out: output folder.
        video: also render an MP4 (slow on a CPU: about 10 frames/s).
    """
    from forceloco.deploy.leash_trial import leash_line, leash_trial, write_leash_report
    from forceloco.interaction.guidance import PAPER, GuidanceConfig

    out.mkdir(parents=True, exist_ok=True)  # fails now, not after the trial
    runtime = _runtime(checkpoint, onnx)
    frames: list | None = [] if video else None
    guidance = PAPER if map == "paper" else GuidanceConfig()
    result = leash_trial(runtime, path, seconds, frames=frames, guidance=guidance, speed=speed)
    title = f"leash guidance ({path}, {map} map, {speed:g} m/s), {runtime.spec['source_checkpoint']}"
    summary = write_leash_report(result, out, title, runtime.source)
    if frames:
        from forceloco.render.scene import write_video

        write_video(out / "leash.mp4", frames, fps=25.0)
    print(leash_line(f"{path} ({map})", summary))
    print(f"wrote {out}/leash.csv, leash.png, summary.json" + (", leash.mp4" if frames else ""))


def deploy(
    onnx: Annotated[Path, tyro.conf.arg(help="export folder (model.onnx + layout.json)")],
    sim: bool = False,
    command: tuple[float, float, float] | None = None,
    leash: LeashPath | None = None,
    payload: float = 0.0,
    force: tuple[float, float, float] | None = None,
    sweep: bool = False,
    seconds: float = 20.0,
    json: Path | None = None,
    resume: bool = False,
    robot_ip: str = "192.168.123.10",
    live: bool = False,
    log: Path | None = None,
) -> None:
    """Run an exported model through the torch-free runtime, in simulation or on a Go1.

    --sim: the same scenario in the training physics (dt 0.005 s) and in Menagerie's contact
    settings at dt 0.002 s (PD at 500 Hz); prints tracking and force error of both and the gap.
    Without --sim: the Go1 low-level adapter (needs forceloco[go1]); dry-run unless --live.

    Args:
        sim: simulate instead of driving a robot.
        command: a fixed command v_x (m/s) v_y (m/s) ω_z (rad/s).
        leash: or leash guidance along this handle path (--sim only).
        payload: kg welded under the trunk (--sim only).
        force: with --command, a constant force FX FY FZ (N, base frame) on the trunk (--sim).
        sweep: --sim: walking (1 m/s) and standing under ±10/30/50 N along each base axis
            and with no force, each --seconds long, in both physics; a table and its bars.
        seconds: how long, s.
        json: write the sim-to-sim figures here (with the checkpoint and the settings).
        resume: keep the --json result where it was measured on the same checkpoint file with
            the same settings, instead of measuring it again.
        robot_ip: the Go1's low-level address.
        live: send commands to the robot (default: dry-run, nothing is sent).
        log: dry-run/live command log (CSV: tick, phase, q targets).
    """
    from forceloco.deploy.runtime import Runtime

    runtime = Runtime.load(onnx)
    if payload < 0:
        raise UsageError(f"--payload is a mass in kg and must be ≥ 0, got {payload}")
    _json_output(json, resume)
    if sim:
        from forceloco.deploy.sim_to_sim import scenario, simulated, simulated_table
        from forceloco.eval.records import reusable

        settings = scenario(seconds, command, leash, payload, force, sweep)
        kept = reusable(json, runtime.source, settings) if resume else None
        result = kept or simulated(runtime, settings)
        print(simulated_table(result))
        if json is not None and kept is None:
            write_json(json, result)
            print(f"wrote {json}")
        return
    if leash is not None or payload or force is not None or sweep:
        raise UsageError("--leash, --payload, --force and --sweep are simulation scenarios; add --sim")
    from forceloco.deploy.go1_adapter import AdapterConfig, drive

    if drive(runtime, command, seconds, AdapterConfig(robot_ip=robot_ip, dry_run=not live), log):
        raise SystemExit(1)  # tripped: the damping stop was sent


def viewer(
    checkpoint: Path | None = None,
    onnx: Path | None = None,
    leash: bool = False,
    seconds: float | None = None,
    screenshot: Path | None = None,
) -> None:
    """MuJoCo's interactive viewer with the policy walking in real time (needs a display).

    Arrow keys: forward/back speed and turning; , and . step sideways; backspace stops; P
    toggles a 5 kg payload. Double-click a body, then Ctrl + right-drag to push or pull it: the
    applied force and the policy's estimate are drawn (orange, blue) and shown in N.

    Args:
        checkpoint: checkpoint file or folder (exported in memory), or
        onnx: an export folder (model.onnx + layout.json).
        leash: the estimated force leads the robot through the guidance layer (drag it).
        seconds: close after this long (default: when the window is closed).
        screenshot: write a PNG of the final state.
    """
    from forceloco.render.viewer import run_viewer

    if seconds is not None and seconds <= 0:
        raise UsageError(f"--seconds must be > 0, got {seconds}")
    run_viewer(_runtime(checkpoint, onnx), leash=leash, seconds=seconds, screenshot=screenshot)


def commands(args: list[str]) -> dict:
    """The subcommands for this command line (train's flag defaults come from its --preset or
    --resume)."""
    from forceloco.train.command import command as train_command

    return {
        "play": play,
        "train": train_command(args if args[:1] == ["train"] else []),
        "check": check,
        "evaluate": evaluate,
        "curves": curves,
        "bench": bench,
        "export": export,
        "leash": leash,
        "deploy": deploy,
        "viewer": viewer,
    }


def main(argv: list[str] | None = None) -> None:
    from forceloco.train.run_folder import TrainingStopped

    args = sys.argv[1:] if argv is None else list(argv)
    try:
        tyro.extras.subcommand_cli_from_dict(commands(args), args=args, prog="forceloco")
    except TrainingStopped as stop:
        print(f"forceloco: {stop}", file=sys.stderr)
        raise SystemExit(128 + stop.signum) from None
    except KeyboardInterrupt:
        print("forceloco: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    except BrokenPipeError:  # the reader left early (`forceloco train --help | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no flush error at exit
        raise SystemExit(141) from None  # 128 + SIGPIPE, as a shell tool would
    except ForcelocoError as err:
        print(f"forceloco: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
