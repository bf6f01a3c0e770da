"""What an evaluation runs: robots, lengths, seed and physics of `forceloco check` and of the
paper's protocols. Plain frozen dataclasses with no heavy imports: the CLI generates its
flags from them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from forceloco.config import require
from forceloco.robot.go1 import FrictionCone

Backend = Literal["mujoco", "warp"]
#: `forceloco check`'s force RMSE leaves out the first SETTLE_S seconds (the estimate settling)
SETTLE_S = 2.0


def _at_least_one(**counts: int) -> None:
    for name, count in counts.items():
        require(count >= 1, f"--{name.replace('_', '-')} must be at least 1, got {count}")


def _positive(**lengths: float) -> None:
    for name, seconds in lengths.items():
        require(seconds > 0, f"--{name.replace('_', '-')} must be > 0 s, got {seconds}")


def _friction(friction: float | None) -> None:
    require(friction is None or friction > 0, f"--friction must be > 0, got {friction}")


def friction_cone(given: FrictionCone | None, trained: dict[str, FrictionCone]) -> FrictionCone:
    """The cone an evaluation runs on: `given`, else the one every checkpoint trained on
    (`trained`: method → cone)."""
    if given is not None:
        return given
    cones = sorted(set(trained.values()))
    require(
        len(cones) == 1,
        "the checkpoints trained on different friction cones ("
        + ", ".join(f"{m}: {c}" for m, c in trained.items())
        + "); choose the one to evaluate on with --friction-cone {pyramidal,elliptic}",
    )
    return cones[0]


@dataclass(frozen=True)
class CheckSettings:
    """`forceloco check`: a walking test over the full command ranges and a force test."""

    robots: int = 64  # robots in the walking test
    seconds: float = 30.0  # walking test length, s
    force_robots: int = 16  # robots per force condition (±30 N along base x, y, z)
    force_seconds: float = 6.0  # force test length, s (RMSE after the first SETTLE_S)
    seed: int = 0  # evaluation seed
    #: diagnostic (ours): feed the actor the simulator's v and ξ instead of the estimated
    #: ones, to tell estimation errors from policy errors
    true_estimates: bool = False
    #: diagnostic: the walking test's feet-and-floor friction coefficient instead of 0.7
    friction: float | None = None
    backend: Backend = "mujoco"  # physics of the test envs (warp: MuJoCo Warp on `device`)
    device: str = "cpu"  # with backend warp: cpu or cuda
    #: friction cone of the test envs' feet-floor contacts (docs/physics.md#friction-cone);
    #: None: the one the checkpoint trained on
    friction_cone: FrictionCone | None = None

    def __post_init__(self) -> None:
        _at_least_one(robots=self.robots, force_robots=self.force_robots)
        _positive(seconds=self.seconds)
        require(  # also rules out force_seconds <= 0
            self.force_seconds > SETTLE_S,
            f"--force-seconds must exceed the {SETTLE_S:g} s the force RMSE leaves out to settle, "
            f"got {self.force_seconds}",
        )
        _friction(self.friction)


@dataclass(frozen=True)
class Settings:
    """The paper's protocols (§IV-B–§IV-E): robots per condition and rollout length."""

    robots: int = 8  # robots per sweep condition (paper: 4096)
    survival_robots: int = 32  # robots per survival case (paper: 1024)
    seconds: float = 30.0  # rollout length of the sweeps and the survival test, s
    seed: int = 0  # evaluation seed
    progress: bool = True  # show progress bars (on a terminal only: forceloco.progress)
    #: physics of the evaluation envs (warp: MuJoCo Warp on `device`; the 8.5 kg payload
    #: trial always runs on the CPU batch backend)
    backend: Backend = "mujoco"
    device: str = "cpu"  # with backend warp: cpu or cuda
    #: friction cone of every protocol's feet-floor contacts (docs/physics.md#friction-cone);
    #: None: the one the checkpoints trained on (`evaluate` resolves it; the protocol functions
    #: take resolved settings)
    friction_cone: FrictionCone | None = None
    #: diagnostic: the feet-and-floor friction coefficient of every protocol instead of 0.7
    friction: float | None = None

    def __post_init__(self) -> None:
        _at_least_one(robots=self.robots, survival_robots=self.survival_robots)
        _positive(seconds=self.seconds)
        _friction(self.friction)
