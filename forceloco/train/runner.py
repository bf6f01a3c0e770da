"""The training loop (Algorithm 1): collect T steps from N envs, then one PPO update."""

from __future__ import annotations

import dataclasses
import time
import warnings
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from forceloco.algo.ppo import PPO, native_bf16, precision
from forceloco.algo.storage import RolloutStorage
from forceloco.config import apply_overrides, to_dict
from forceloco.env import Go1Env, layout
from forceloco.errors import UsageError
from forceloco.hardware import machine
from forceloco.nets.actor_critic import ActorCritic
from forceloco.progress import bars
from forceloco.results import code_version, write_json
from forceloco.train import checkpoint
from forceloco.train.average import WeightAverage
from forceloco.train.config import TrainConfig, config_from_dict
from forceloco.train.logger import RunLogger
from forceloco.train.run_folder import RunFolderError, RunLock, StopRequest, TrainingStopped, record_session


def to_inputs(obs: dict[str, np.ndarray], device: torch.device | str = "cpu") -> dict[str, torch.Tensor]:
    """Torch tensors of the env's float32 observation arrays (views on the CPU, no copy)."""
    return {name: torch.from_numpy(value).to(device) for name, value in obs.items()}


def learner_device(env_device: str) -> torch.device:
    """The torch device that matches the physics: CUDA when the env runs on CUDA."""
    device = torch.device(env_device if env_device.startswith("cuda") else "cpu")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise UsageError(f"env.device is {env_device!r} but torch sees no CUDA device")
    return device


class Runner:
    """Owns the env, the networks, PPO and the logs of one run folder."""

    def __init__(self, cfg: TrainConfig, run_dir: Path):
        self.cfg = cfg
        self.run_dir = Path(run_dir)
        threads = cfg.torch_threads or torch.get_num_threads()
        torch.set_num_threads(threads)
        torch.manual_seed(cfg.seed)
        self.env = Go1Env(cfg.num_envs, seed=cfg.seed, config=cfg.env)
        self.device = learner_device(cfg.env.device)
        self.policy = ActorCritic(cfg.variant, cfg.init_std, cfg.freeze_normalizers_after).to(self.device)
        self.ppo = PPO(self.policy, cfg.ppo, seed=cfg.seed)
        self.storage = RolloutStorage(
            cfg.steps_per_env,
            cfg.num_envs,
            store_history=self.policy.context.uses_history,
            device=self.device,
        )
        self.iteration = 0
        self.samples = 0  # env steps trained on, including those of a warm-start's runs
        self.wall_s = 0.0  # seconds of training wall time (collect + update), over resumes too
        self.code_version = code_version()  # of the code this process runs
        self.average = WeightAverage()  # of the checkpoints' acting weights from cfg.average_from on
        self.obs = self.env.reset()
        self._returns = np.zeros(cfg.num_envs)
        self._lengths = np.zeros(cfg.num_envs)

    # ------------------------------------------------------------ checkpoints
    def save(self) -> Path:
        path = self.run_dir / f"model_{self.iteration}.pt"
        checkpoint.save(
            path,
            {
                "code_version": self.code_version,
                "variant": self.cfg.variant,
                "iteration": self.iteration,
                "samples": self.samples,
                "wall_s": self.wall_s,
                "config": to_dict(self.cfg),
                "model": self.policy.state_dict(),
                "average": self.average.state_dict() if self.average.count else None,
                "optimizer": self.ppo.optimizer.state_dict(),
                "learning_rate": self.ppo.learning_rate,
                "curriculum": self.env.curriculum.state_dict(),
                "rng": {
                    "env": self.env.random.state(),
                    "torch": torch.get_rng_state(),
                    "ppo": self.ppo.generator.get_state(),
                },
                # the robots mid-episode, so a resumed run continues bit for bit
                "env_state": self.env.state_dict(),
                "episode_progress": {"returns": self._returns.copy(), "lengths": self._lengths.copy()},
            },
        )
        return path

    def warm_start(self, ckpt: dict) -> None:
        """Take over a checkpoint's training state: networks, normalizers, weight average,
        optimizer and learning rate (when the checkpoint has them), curriculum and iteration
        counter. The env and RNG streams stay this run's own, so the number of envs may differ."""
        self.policy.load_state_dict(ckpt["model"])
        if ckpt.get("average"):
            self.average.load_state_dict(ckpt["average"])
        if ckpt.get("optimizer") is not None:
            saved = len(ckpt["optimizer"]["param_groups"])
            if saved != len(self.ppo.optimizer.param_groups):
                raise checkpoint.CheckpointError(
                    f"the checkpoint's optimizer has {saved} parameter group(s), this code uses "
                    f"{len(self.ppo.optimizer.param_groups)} (context learning-rate scale); it cannot "
                    "be resumed, but its networks can start a new run: --init-from on a slim copy"
                )
            self.ppo.optimizer.load_state_dict(ckpt["optimizer"])
            self.ppo.set_learning_rate(ckpt["learning_rate"])
        self.env.curriculum.load_state_dict(ckpt["curriculum"])
        self.iteration = ckpt["iteration"]
        self.samples = checkpoint.samples(ckpt)
        self.wall_s = float(ckpt.get("wall_s", 0.0))

    def restore(self, ckpt: dict) -> None:
        """Continue exactly where a checkpoint of this run stopped: training state, RNG streams
        and the robots mid-episode (the resumed run repeats the uninterrupted one bit for bit)."""
        if ckpt.get("slim"):
            raise checkpoint.CheckpointError(
                "this is a slim (inference-only) checkpoint without optimizer and RNG state; "
                "resume from the run folder's model_<iter>.pt instead"
            )
        self.warm_start(ckpt)
        torch.set_rng_state(ckpt["rng"]["torch"])
        self.ppo.generator.set_state(ckpt["rng"]["ppo"])
        if ckpt.get("env_state") is None:  # written before checkpoints held the robots' state
            warnings.warn(
                "the checkpoint holds no env state: the robots restart from fresh episodes, so the "
                "resumed run will not repeat an uninterrupted one exactly",
                stacklevel=2,
            )
            self.env.random.set_state(ckpt["rng"]["env"])
            self.obs = self.env.reset()
            return
        self.obs = self.env.load_state_dict(ckpt["env_state"])
        self._returns[:] = ckpt["episode_progress"]["returns"]
        self._lengths[:] = ckpt["episode_progress"]["lengths"]

    # ------------------------------------------------------------ the loop
    def collect(self) -> dict[str, float]:
        """Fill the storage with T steps; return rollout statistics."""
        cfg, policy, storage = self.cfg, self.policy, self.storage
        physics_start = self.env.backend.physics_s
        storage.clear()
        finished_returns, finished_lengths = [], []
        term_sums: dict[str, list[np.ndarray]] = {}
        sq_err = np.zeros(layout.TARGETS.size)
        for _ in range(cfg.steps_per_env):
            raw = to_inputs(self.obs, self.device)
            policy.update_normalizers(raw)
            x = policy.normalize(raw)
            with precision(cfg.ppo.bf16, self.device):
                out = policy.act(x)
            self.obs, reward, done, info = self.env.step(out["actions"].cpu().numpy())
            reward_t = torch.from_numpy(reward).to(self.device)
            time_outs = torch.from_numpy(info["time_outs"]).to(self.device)
            # bootstrap time-outs with the value of the state the action was taken in
            reward_t = reward_t + cfg.ppo.gamma * out["value"] * time_outs
            storage.add_step(x, raw, out, reward_t, torch.from_numpy(done).float().to(self.device))
            if "estimates" in out:
                sq_err += ((out["estimates"] - raw["targets"]) ** 2).mean(dim=0).cpu().numpy()
            self._returns += reward
            self._lengths += 1
            ids = info["episode"]["ids"]
            if ids.size:
                finished_returns.append(self._returns[ids].copy())
                finished_lengths.append(self._lengths[ids].copy())
                self._returns[ids] = 0.0
                self._lengths[ids] = 0.0
                for name, value in info["episode"]["sums"].items():
                    term_sums.setdefault(name, []).append(value)
        with torch.no_grad(), precision(cfg.ppo.bf16, self.device):
            last_value = policy.value(policy.normalize(to_inputs(self.obs, self.device))).float()
        storage.compute_returns(last_value, cfg.ppo.gamma, cfg.ppo.lam)

        def mean(chunks: list[np.ndarray], scale: float = 1.0) -> float:
            # NaN when no episode ended in this rollout, so the CSV keeps one column set
            return float(np.concatenate(chunks).mean() * scale) if chunks else float("nan")

        stats = {
            "reward/step": float(storage.data["reward"].mean().item()),
            "curriculum/scale": self.env.curriculum.scale,
            "episode/return": mean(finished_returns),
            "episode/length_s": mean(finished_lengths, self.env.dt),
            "episode/finished": float(sum(len(c) for c in finished_returns)),
            "perf/physics_s": self.env.backend.physics_s - physics_start,
        }
        for name in self.env.rewards.weights:
            stats[f"reward_terms/{name}"] = mean(term_sums.get(name, []))
        if policy.context.estimates_targets:
            rmse = np.sqrt(sq_err / cfg.steps_per_env)
            stats["estimation/velocity_rmse_mps"] = float(np.sqrt((rmse[:3] ** 2).mean()))
            stats["estimation/force_rmse_n"] = float(np.sqrt((rmse[3:] ** 2).mean()))
        return stats

    def iterate(self, logger: RunLogger) -> dict[str, float]:
        """One iteration of Algorithm 1 (collect T steps, one PPO update), logged; returns its stats."""
        t0 = time.perf_counter()
        stats = self.collect()
        t1 = time.perf_counter()
        losses = self.ppo.update(self.storage)
        t2 = time.perf_counter()
        samples = self.cfg.num_envs * self.cfg.steps_per_env
        self.iteration += 1
        self.samples += samples
        self.wall_s += t2 - t0
        stats.update({f"loss/{k}": v for k, v in losses.items() if k != "learning_rate"})
        stats["train/learning_rate"] = losses["learning_rate"]
        stats["train/action_std"] = self.policy.std.mean().item()
        stats["perf/collect_s"] = t1 - t0
        stats["perf/update_s"] = t2 - t1
        stats["perf/samples_per_s"] = samples / (t2 - t0)
        stats["perf/wall_min"] = self.wall_s / 60.0
        logger.log(self.iteration, stats)
        return stats

    def open_logger(self) -> RunLogger:
        """Create the run folder, write its config and open its logs at the current iteration."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        write_json(self.run_dir / "config.json", to_dict(self.cfg))
        return RunLogger(self.run_dir, self.iteration)

    def train(self, progress: bool = True) -> Path:
        """Run until `cfg.iterations`; checkpoint every `save_interval` and at the end, each of
        these from `cfg.average_from` on adding its weights to the average. The run folder is
        locked meanwhile; SIGINT/SIGTERM checkpoint at the end of the current iteration (not
        averaged, so a resumed run repeats the uninterrupted one) and raise TrainingStopped."""
        cfg = self.cfg
        bf16 = cfg.ppo.bf16 and native_bf16(self.device)
        if cfg.ppo.bf16 and not bf16:
            print(
                "bf16 autocast asked, but this CPU has no native bf16 (AMX/AVX512-BF16): the "
                "networks run in fp32",
                flush=True,
            )
        with RunLock(self.run_dir), StopRequest() as stop:
            record_session(
                self.run_dir,
                {
                    "iteration": self.iteration,
                    "code_version": self.code_version,
                    "cpu_model": machine() if self.device.type == "cpu" else str(self.device),
                    "bf16_autocast": bf16,
                    "torch_threads": torch.get_num_threads(),
                },
            )
            logger = self.open_logger()
            drawn = bars(progress)  # else a log: a line per checkpoint instead of a bar
            bar = tqdm(
                total=cfg.iterations,
                initial=self.iteration,
                disable=not drawn,
                unit="it",
                dynamic_ncols=True,
            )
            last = None
            start = (self.iteration, time.perf_counter())
            try:
                while self.iteration < cfg.iterations:
                    stats = self.iterate(logger)
                    bar.update(1)
                    bar.set_postfix(
                        reward=f"{stats.get('episode/return', float('nan')):.2f}",
                        force_rmse=f"{stats.get('estimation/force_rmse_n', float('nan')):.1f}",
                        refresh=False,
                    )
                    saved_now = self.iteration % cfg.save_interval == 0 or self.iteration == cfg.iterations
                    if saved_now:
                        if cfg.average_from and self.iteration >= cfg.average_from:
                            self.average.update(self.policy.state_dict(), self.iteration)
                        last = self.save()
                        if not drawn:
                            print(saved_line(self.iteration, cfg.iterations, start, stats, last), flush=True)
                    if stop.signum is not None:  # SIGINT/SIGTERM: checkpoint here and stop
                        raise TrainingStopped(stop.signum, last if saved_now else self.save())
            finally:
                bar.close()
                logger.close()
            return last if last is not None else self.save()


def saved_line(iteration: int, total: int, start: tuple[int, float], stats: dict, path: Path) -> str:
    """One log line for a saved checkpoint: iteration, seconds per iteration since this
    (re)start `start` = (iteration, perf_counter time), time left at that pace, and the
    mean episode return (NaN before the first episode ends)."""
    per_it = (time.perf_counter() - start[1]) / max(iteration - start[0], 1)
    left_min = round(per_it * (total - iteration) / 60.0)  # whole minutes, then h and min
    return (
        f"iteration {iteration}/{total}: {per_it:.2f} s/it, {left_min // 60} h {left_min % 60:02d} min "
        f"left, return {stats.get('episode/return', float('nan')):.2f}, saved {path}"
    )


def train(cfg: TrainConfig, run_dir: Path, progress: bool = True) -> Path:
    """Start a fresh run in `run_dir` (warm-started from `cfg.init_from`, if set); return the
    last checkpoint's path."""
    if run_dir.exists() and any(run_dir.glob("model_*.pt")):
        raise RunFolderError(
            f"{run_dir} already holds checkpoints; continue it with --resume {run_dir.name} "
            "or choose another --run-name"
        )
    start = None
    if cfg.init_from is not None:  # checked before the envs are built
        start = checkpoint.load(Path(cfg.init_from), variant=cfg.variant)
        if start["iteration"] >= cfg.iterations:
            raise UsageError(
                f"{cfg.init_from} is already at iteration {start['iteration']}; pass --iterations "
                f"above it (the total, counted from the first iteration of its run)"
            )
    runner = Runner(cfg, run_dir)
    if start is not None:
        runner.warm_start(start)
    return runner.train(progress)


def resume(
    run_dir: Path, iterations: int | None = None, progress: bool = True, env: dict | None = None
) -> Path:
    """Continue the run in `run_dir` from its newest readable checkpoint (optionally to more
    iterations, optionally with further env overrides, applied to the run's and saved with it)."""
    ckpt = newest_valid(run_dir)
    cfg = config_from_dict(ckpt["config"])
    if iterations is not None:
        if iterations <= ckpt["iteration"]:
            raise UsageError(
                f"{run_dir} is already at iteration {ckpt['iteration']}; --iterations is the new total "
                f"and must be above it (it was {cfg.iterations})"
            )
        cfg = dataclasses.replace(cfg, iterations=iterations)
    elif ckpt["iteration"] >= cfg.iterations:
        raise UsageError(
            f"{run_dir} finished its {cfg.iterations} iterations; pass --iterations N (N > "
            f"{ckpt['iteration']}) to train it further"
        )
    if env:
        cfg = dataclasses.replace(cfg, env=apply_overrides(cfg.env, env, where="env."))
    runner = Runner(cfg, run_dir)
    runner.restore(ckpt)
    return runner.train(progress)


def newest_valid(run_dir: Path) -> dict:
    """The newest checkpoint of a run folder that loads; unreadable ones (a file cut short by a
    crash) are skipped with a warning."""
    found = checkpoint.all_checkpoints(run_dir)
    if not found:
        raise checkpoint.CheckpointError(f"no model_<iter>.pt in {run_dir}; is it a forceloco run folder?")
    for path in reversed(found):
        try:
            return checkpoint.load(path)
        except checkpoint.CheckpointError as err:
            warnings.warn(f"skipping {path.name}: {err}", stacklevel=2)
    raise checkpoint.CheckpointError(f"no readable checkpoint in {run_dir} (tried {len(found)})")
