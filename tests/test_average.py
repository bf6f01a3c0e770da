"""Weight averaging: the running mean, what acts for an averaging run's checkpoint, the post-hoc
average of saved checkpoints and its reverse (the live weights), and the config's check that
averaging starts after the freeze."""

import json
from pathlib import Path

import pytest
import torch

from forceloco.deploy.export import load_module
from forceloco.errors import UsageError
from forceloco.eval.controller import Controller
from forceloco.train import checkpoint
from forceloco.train.average import WeightAverage, policy_weights
from forceloco.train.config import config_from_dict, preset_config
from forceloco.train.runner import train
from tests.conftest import script_module

SCRIPT = Path(__file__).parents[1] / "scripts" / "average_checkpoints.py"


def test_the_running_mean_averages_acting_weights_only():
    average = WeightAverage()
    for k, value in enumerate((1.0, 2.0, 6.0)):
        average.update(
            {
                "actor.0.weight": torch.full((2, 2), value),
                "critic.0.weight": torch.full((2,), value),
                "normalizers.policy.mean": torch.full((2,), value),
                "steps": torch.tensor(k),
            },
            iteration=10 + k,
        )
    state = average.state_dict()
    assert (state["count"], state["first"], state["last"]) == (3, 10, 12)
    assert torch.equal(state["weights"]["actor.0.weight"], torch.full((2, 2), 3.0))
    assert set(state["weights"]) == {"actor.0.weight"}  # the critic, normalizers and ints stay live
    ckpt = {"model": {"actor.0.weight": torch.zeros(2, 2), "critic.0.weight": torch.zeros(2)}}
    assert policy_weights(ckpt) is ckpt["model"]
    acting = policy_weights({**ckpt, "average": state})
    assert torch.equal(acting["actor.0.weight"], torch.full((2, 2), 3.0))
    assert torch.equal(acting["critic.0.weight"], torch.zeros(2))


def smoke_config(average_from: int):
    """Smoke-sized, 4 iterations, every one saved; normalizers frozen after 2."""
    return preset_config(
        "smoke", iterations=4, save_interval=1, freeze_normalizers_after=2 * 16 * 8, average_from=average_from
    )


@pytest.fixture(scope="module")
def averaging_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("logs") / "avg"
    train(smoke_config(average_from=2), run, progress=False)
    return run


def test_an_averaging_run_acts_with_the_mean_of_its_weights_from_average_from(averaging_run):
    saved = [checkpoint.load(averaging_run / f"model_{k}.pt") for k in (1, 2, 3, 4)]
    assert saved[0]["average"] is None  # before average_from: the live weights act
    final = saved[-1]["average"]
    assert (final["count"], final["first"], final["last"]) == (3, 2, 4)
    name = "actor.0.weight"
    expected = torch.stack([c["model"][name] for c in saved[1:]]).mean(0)
    torch.testing.assert_close(final["weights"][name], expected, rtol=0, atol=1e-6)
    assert not torch.equal(final["weights"][name], saved[-1]["model"][name])
    for policy in (Controller.load(averaging_run).policy, load_module(averaging_run)[0].policy):
        assert torch.equal(policy.state_dict()[name], final["weights"][name])


def test_a_shipped_averaging_checkpoint_holds_the_mean_as_its_model(averaging_run, tmp_path):
    checkpoint.slim(checkpoint.latest(averaging_run), tmp_path / "model.pt")
    shipped, source = checkpoint.load(tmp_path / "model.pt"), checkpoint.load(averaging_run)
    assert shipped["average"]["weights"] == {} and shipped["average"]["count"] == 3
    for name, value in source["average"]["weights"].items():
        assert torch.equal(shipped["model"][name], value), name
    assert torch.equal(shipped["model"]["critic.0.weight"], source["model"]["critic.0.weight"])
    acting = Controller.load(tmp_path).policy.state_dict()["actor.0.weight"]
    assert torch.equal(acting, source["average"]["weights"]["actor.0.weight"])


def test_the_post_hoc_average_of_a_plain_run_is_the_averaging_run(averaging_run, tmp_path):
    """Averaging does not change training: the same run without it has the same live weights,
    and the mean of its saved checkpoints is the averaging run's average, config and all."""
    train(smoke_config(average_from=0), tmp_path / "plain", progress=False)
    script = script_module("average_checkpoints")
    written = script.average_run(tmp_path / "plain", tmp_path / "out", first=2, last=2)
    assert [p.name for p in written] == ["model_3.pt", "model_4.pt"]
    copied, original = checkpoint.load(written[-1]), checkpoint.load(averaging_run)
    assert copied["config"] == original["config"]  # average_from 2 is what the copy says too
    saved = json.loads((tmp_path / "out" / "config.json").read_text())
    assert config_from_dict(saved) == config_from_dict(original["config"])
    for name, value in original["model"].items():
        assert torch.equal(value, copied["model"][name]), name
    post_hoc, running = copied["average"], original["average"]
    assert post_hoc["count"] == running["count"] == 3
    for name, value in running["weights"].items():
        assert torch.equal(post_hoc["weights"][name], value), name
    with pytest.raises(SystemExit, match="normalizers differ"):
        script.average_run(tmp_path / "plain", tmp_path / "early", first=1, last=1)
    # and the reverse: the averaging run's checkpoints with their live weights acting are the
    # plain run's, config and all
    live = script.live_run(averaging_run, tmp_path / "live", last=2)
    assert [p.name for p in live] == ["model_3.pt", "model_4.pt"]
    plain = checkpoint.load(tmp_path / "plain" / "model_4.pt")
    copied = checkpoint.load(live[-1])
    assert copied["average"] is None and copied["config"] == plain["config"]
    saved = json.loads((tmp_path / "live" / "config.json").read_text())
    assert config_from_dict(saved) == config_from_dict(plain["config"])
    name = "actor.0.weight"
    acting = Controller.load(live[-1]).policy.state_dict()[name]
    assert torch.equal(acting, plain["model"][name])
    assert not torch.equal(acting, Controller.load(averaging_run).policy.state_dict()[name])


def test_averaging_before_the_normalizers_freeze_is_refused():
    with pytest.raises(UsageError, match=r"after the normalizers freeze .* iteration ≥ 814"):
        preset_config("cpu", average_from=100)
