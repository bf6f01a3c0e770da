import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import forceloco


@pytest.fixture
def eval_env_factory():
    """Eval-mode envs (no noise, no pushes, no random forces, friction 0.7), one thread each."""

    def make(n: int, seed: int = 0, **overrides):
        overrides.setdefault("nthread", 1)
        return forceloco.make_env(n, seed=seed, mode="eval", **overrides)

    return make


def settle(env, steps: int, average_last: int = 25):
    """Step with zero actions; return the mean (feet, all bodies) contact force sums, (N, 3) each,
    world frame, over the last steps."""
    zero = np.zeros((env.num_envs, 12))
    feet = np.zeros((env.num_envs, 3))
    total = np.zeros((env.num_envs, 3))
    for k in range(steps):
        env.step(zero)
        if k >= steps - average_last:
            feet += env.foot_contact_forces().sum(axis=1)
            total += env.total_contact_force()
    return feet / average_last, total / average_last


def script_module(name: str) -> ModuleType:
    """scripts/<name>.py imported as a module (registered in sys.modules, as its dataclasses need)."""
    spec = importlib.util.spec_from_file_location(name, Path(__file__).parents[1] / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
