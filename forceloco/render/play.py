"""Roll out a policy in one env and render it: the `forceloco play` command."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

import forceloco
from forceloco.env.spatial import quat_to_rotmat, to_world
from forceloco.errors import MissingFileError, UsageError
from forceloco.robot import go1

#: obs → (actions (N, 12), estimates (N, 6) [m/s; N] or None)
Policy = Callable[[dict[str, np.ndarray]], tuple[np.ndarray, np.ndarray | None]]


def random_policy(seed: int) -> Policy:
    """Uniform random actions in [−1, 1] (q_des within ±0.2 rad of q_nominal)."""
    rng = np.random.default_rng(seed)
    return lambda obs: (rng.uniform(-1.0, 1.0, size=(obs["policy"].shape[0], go1.NUM_JOINTS)), None)


def load_policy(name: str, seed: int) -> tuple[Policy, go1.FrictionCone]:
    """ "random", or a checkpoint file or run folder (its latest checkpoint); with the friction
    cone to play it on (a checkpoint's own)."""
    if name == "random":
        return random_policy(seed), go1.FRICTION_CONE
    if not Path(name).exists():
        raise MissingFileError(f"--policy {name!r} is neither 'random' nor an existing checkpoint path")
    from forceloco.eval.controller import Controller  # torch, only when a checkpoint is played

    controller = Controller.load(Path(name))
    return controller, controller.friction_cone


def play(
    policy: str = "random",
    seconds: float = 5.0,
    video: Path | None = None,
    png: Path | None = None,
    seed: int = 0,
    force: tuple[float, float, float] | None = None,
    force_resample_s: float = 2.5,
    fps: float = 25.0,
    width: int = 480,
    height: int = 360,
) -> None:
    """Render a rollout of one Go1 with the applied external force drawn as an orange arrow
    (and the controller's estimate, if it has one, as a blue arrow).

    Args:
        policy: "random" (uniform actions) or a checkpoint file / run folder.
        seconds: rollout length, s.
        video: MP4 to write.
        png: PNG still of the last frame.
        seed: seeds the env and the policy.
        force: pin this base-frame force (N) instead of random forces.
        force_resample_s: period of the random force (U(0, 70) N on the sphere), s.
        fps: video frame rate (≤ 50, the control rate).
        width: image width, px.
        height: image height, px.
    """
    from forceloco.render.scene import Go1Renderer, write_png, write_video

    if video is None and png is None:
        raise UsageError("nothing to write: give --video PATH.mp4 and/or --png PATH.png")
    if seconds < go1.CONTROL_DT:
        raise UsageError(f"--seconds must cover at least one {go1.CONTROL_DT} s step, got {seconds}")
    if not 0 < fps <= 1 / go1.CONTROL_DT:
        raise UsageError(f"--fps must be in (0, {1 / go1.CONTROL_DT:.0f}], got {fps}")
    act, cone = load_policy(policy, seed)
    env = forceloco.make_env(
        1,
        seed=seed,
        mode="eval",
        nthread=1,
        friction_cone=cone,
        disturbances={"forces": True, "force_resample_s": force_resample_s},
    )
    obs = env.reset()
    if force is not None:
        env.set_force(np.asarray(force, dtype=float))
    every = max(1, round(1 / (fps * go1.CONTROL_DT)))
    frames = []
    with Go1Renderer(width, height) as renderer:
        for k in range(round(seconds / go1.CONTROL_DT)):
            actions, estimates = act(obs)
            obs, _, _, _ = env.step(actions)
            if k % every == 0:
                rot = quat_to_rotmat(env.backend.qpos[:, 3:7])
                force_world = to_world(rot, env.applied_force())[0]
                estimate_world = None if estimates is None else to_world(rot, estimates[:, 3:])[0]
                frames.append(renderer.frame(env.backend.qpos[0], force_world, estimate_world))
    if video is not None:
        write_video(Path(video), frames, fps=1 / (every * go1.CONTROL_DT))
        print(f"wrote {video} ({len(frames)} frames)")
    if png is not None:
        write_png(Path(png), frames[-1])
        print(f"wrote {png}")
