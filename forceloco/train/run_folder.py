"""What keeps a run folder sound: one training process at a time (a lock), a clean stop on
SIGINT/SIGTERM at the next iteration boundary, safe run names, and a record of the machines
and code each (re)start trained on."""

from __future__ import annotations

import csv
import fcntl
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path
from types import FrameType

from forceloco.errors import MissingFileError, UsageError
from forceloco.signals import stop_signals_handled

LOCK_FILE = ".lock"
SESSIONS_FILE = "sessions.csv"
SESSION_COLUMNS = ("started_utc", "iteration", "code_version", "cpu_model", "bf16_autocast", "torch_threads")


class RunFolderError(UsageError):
    """A run folder is in use, or its name would leave the log root."""


def run_folder(log_root: Path, name: str) -> Path:
    """`log_root / name`, refusing names that are empty, hidden or contain a path separator."""
    if not name or name.startswith(".") or "/" in name or "\\" in name or name != name.strip():
        raise RunFolderError(
            f"run name {name!r} must be a plain folder name (no '/', no leading '.'), e.g. ours_cpu_s1"
        )
    return log_root / name


def existing_run(log_root: Path, name_or_path: str) -> Path:
    """The run folder to resume: a path to a folder, or a run name under `log_root`."""
    run_dir = Path(name_or_path) if Path(name_or_path).is_dir() else log_root / name_or_path
    if not run_dir.is_dir():
        runs = ", ".join(sorted(p.name for p in Path(log_root).glob("*") if p.is_dir())) or "none"
        raise MissingFileError(
            f"no run folder {name_or_path!r} to resume: neither a folder nor a run under {log_root}; "
            f"runs in {log_root}: {runs}"
        )
    return run_dir


class RunLock:
    """Exclusive lock on a run folder for the lifetime of a training process (released by the
    OS if the process dies); a second `train`/`--resume` on the same folder fails at once."""

    def __init__(self, run_dir: Path):
        self.path = Path(run_dir) / LOCK_FILE
        self._fd: int | None = None

    def __enter__(self) -> RunLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise RunFolderError(
                f"{self.path.parent} is in use by another training process (pid {holder}); "
                "wait for it to finish, stop it, or choose another --run-name"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing releases the flock
            self._fd = None


class TrainingStopped(Exception):
    """Training stopped on SIGINT/SIGTERM after writing `checkpoint`."""

    def __init__(self, signum: int, checkpoint: Path):
        self.signum, self.checkpoint = signum, checkpoint
        name = signal.Signals(signum).name
        super().__init__(
            f"stopped by {name} at iteration boundary; wrote {checkpoint}; "
            f"continue with --resume {checkpoint.parent}"
        )


class StopRequest:
    """While active, SIGINT and SIGTERM only set `signum`; the training loop checks it after
    each iteration, writes a checkpoint and stops. A second signal stops at once."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._handled = stop_signals_handled(self._handle)

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is not None:  # asked twice: stop now
            raise KeyboardInterrupt
        self.signum = signum

    def __enter__(self) -> StopRequest:
        self._handled.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self._handled.__exit__(*exc)


def record_session(run_dir: Path, row: dict[str, object]) -> None:
    """Append one (re)start of training to the run's sessions.csv (SESSION_COLUMNS; the
    time is filled in here): a run resumed on other machines says which trained which part."""
    path = Path(run_dir) / SESSIONS_FILE
    new = not path.exists()
    with path.open("a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=SESSION_COLUMNS)
        if new:
            writer.writeheader()
        writer.writerow({"started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **row})


def read_sessions(run_dir: Path) -> list[dict[str, str]]:
    """The rows of a run's sessions.csv (none for runs from before it existed)."""
    path = Path(run_dir) / SESSIONS_FILE
    return list(csv.DictReader(path.open())) if path.exists() else []


def precision_of(session: dict[str, str]) -> str:
    """What the networks trained in during one sessions.csv row: "bf16 autocast" or "fp32"."""
    return "bf16 autocast" if session["bf16_autocast"] == "True" else "fp32"


def spans(sessions: list[dict[str, str]], describe: Callable[[dict[str, str]], str], what: str) -> str:
    """`describe` of the sessions.csv rows, span by span of iterations where it stays the same:
    "X throughout", "X from iteration 0, Y from iteration 2400", …; `what` names the thing
    for rows that do not start at iteration 0 ("precision not recorded before iteration 475")."""
    changes: list[tuple[str, str]] = []  # (first iteration, description), one per change
    for row in sessions:
        kind = describe(row)
        if not changes or changes[-1][1] != kind:
            changes.append((row["iteration"], kind))
    if not changes:
        return f"{what} not recorded"
    if changes == [("0", changes[0][1])]:
        return f"{changes[0][1]} throughout"
    unknown = [] if changes[0][0] == "0" else [f"{what} not recorded before iteration {changes[0][0]}"]
    return ", ".join(unknown + [f"{kind} from iteration {first}" for first, kind in changes])


def numerics(sessions: list[dict[str, str]]) -> str:
    """The precision the networks trained in, span by span (a run resumed on another CPU may
    switch between bf16 autocast and fp32): "fp32 throughout", "bf16 autocast from iteration 0,
    fp32 from iteration 2400", …"""
    return spans(sessions, precision_of, "precision")


def machine_of(session: dict[str, str]) -> str:
    """Where one sessions.csv row trained: "AMD EPYC (AVX-512), 2 torch threads" (the CPU
    model and vector extension, or the CUDA device's name)."""
    return f"{session['cpu_model'] or 'CPU model unknown'}, {session['torch_threads']} torch threads"


def machines(sessions: list[dict[str, str]]) -> str:
    """The machines a run trained on, span by span, as `numerics` states its precision."""
    return spans(sessions, machine_of, "machine")
