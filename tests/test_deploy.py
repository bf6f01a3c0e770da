"""ONNX export, the torch-free runtime, the single-robot sim and sim-to-sim, leash trials."""

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import onnx
import pytest
import torch

from forceloco import cli
from forceloco.deploy.contract import LayoutError, deploy_layout
from forceloco.deploy.export import DeployModule, ExportError, export, load_module, onnx_bytes
from forceloco.deploy.runtime import InputError, Reading, Runtime
from forceloco.deploy.single_robot import Leash, SimGo1, simulate
from forceloco.env import layout
from forceloco.env.config import CommandConfig
from forceloco.interaction.leash import trained_limits
from forceloco.interaction.tether import HandlePath
from forceloco.nets.actor_critic import ActorCritic
from forceloco.robot import go1

SHIPPED = Path(__file__).resolve().parents[1] / "checkpoints" / "ours"

LIMITS = trained_limits(CommandConfig())  # the shipped training ranges


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    return export(SHIPPED, tmp_path_factory.mktemp("export"))


def shipped_source() -> dict[str, str]:
    """The `source` of results made with the export of SHIPPED: its path as given, its file's SHA-256."""
    return {
        "checkpoint": str(SHIPPED),
        "sha256": hashlib.sha256((SHIPPED / "model.pt").read_bytes()).hexdigest(),
    }


def realistic_inputs(module: DeployModule, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random inputs spread like the training data: μ + σ·z under the frozen normalizers."""
    rng = np.random.default_rng(seed)
    norms = module.policy.normalizers
    obs = norms["policy"].mean.numpy() + norms["policy"].std.numpy() * rng.standard_normal((n, 45))
    hist = norms["history"].mean.numpy() + norms["history"].std.numpy() * rng.standard_normal((n, 450))
    return obs.astype(np.float32), hist.astype(np.float32)


def test_export_is_one_self_contained_file_with_its_layout(exported):
    assert sorted(p.name for p in exported.iterdir()) == ["layout.json", "model.onnx"]
    model = onnx.load(str(exported / "model.onnx"), load_external_data=False)
    assert not any(t.data_location == onnx.TensorProto.EXTERNAL for t in model.graph.initializer)
    assert [i.name for i in model.graph.input] == ["obs", "history"]
    assert [o.name for o in model.graph.output] == ["action", "velocity", "force"]
    spec = json.loads((exported / "layout.json").read_text())
    assert spec["variant"] == "ours" and spec["estimates"] is True
    assert spec["joint_order"] == list(go1.JOINT_NAMES)
    assert [s["name"] for s in spec["obs"]["segments"]] == list(layout.POLICY.names)
    assert spec["kp"] == 30.0 and spec["kd"] == 1.0 and spec["action_scale"] == 0.2
    assert spec["command_limits"] == [1.5, 1.0, 1.0]
    digest = hashlib.sha256((SHIPPED / "model.pt").read_bytes()).hexdigest()
    assert spec["checkpoint_sha256"] == load_module(SHIPPED)[1]["checkpoint_sha256"] == digest


def test_onnx_matches_pytorch(exported):
    module, _ = load_module(SHIPPED)
    runtime = Runtime.load(exported)
    obs, hist = realistic_inputs(module, 256)
    got = runtime.infer(obs, hist)
    with torch.no_grad():
        want = [t.numpy() for t in module(torch.from_numpy(obs), torch.from_numpy(hist))]
    for name, ref in zip(("action", "velocity", "force"), want, strict=True):
        # float32 sums in another order through four 512-wide layers differ by ~1e-5 on any
        # output (the 3200 checkpoint: 1.08e-5 on one of 768 values) and by ~1e-5 relative on
        # forces of ~80 N; a wrong export differs by orders of magnitude more
        np.testing.assert_allclose(got[name], ref, rtol=1e-5, atol=5e-5, err_msg=name)


def test_the_training_friction_cone_travels_to_the_sim_to_sim_training_side(tmp_path, monkeypatch):
    """A checkpoint trained on the elliptic cone exports it; the runtime's "training" sim uses it,
    Menagerie's stays elliptic; exports without the field read as pyramidal."""
    from forceloco.deploy import sim_to_sim as s2s
    from forceloco.train import checkpoint

    ckpt = checkpoint.load(checkpoint.resolve(SHIPPED))
    specs = {}
    for cone in ("pyramidal", "elliptic"):  # the shipped checkpoint's own cone is one of them
        ckpt["config"]["env"]["friction_cone"] = cone
        checkpoint.write(tmp_path / f"{cone}.pt", ckpt)
        module, specs[cone] = load_module(tmp_path / f"{cone}.pt")  # the elliptic one is kept
    assert {cone: spec["friction_cone"] for cone, spec in specs.items()} == {c: c for c in specs}
    spec = specs["elliptic"]
    runtime = Runtime(onnx_bytes(module), spec)
    cones = {}

    def recording_sim(contacts, dt, payload_kg, **kwargs):
        sim = SimGo1(contacts, dt, payload_kg, **kwargs)
        cones[contacts] = sim.model.opt.cone
        return sim

    monkeypatch.setattr(s2s, "SimGo1", recording_sim)
    s2s.sim_to_sim(runtime, 2.2, command=np.zeros(3))
    elliptic = mujoco.mjtCone.mjCONE_ELLIPTIC
    assert cones == {"training": elliptic, "menagerie": elliptic}
    assert SimGo1("training", 0.005).model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    del spec["friction_cone"]
    assert Runtime(onnx_bytes(module), spec).friction_cone == "pyramidal"


def test_variants_without_estimate_export_nan_and_oracle_refuses():
    module = DeployModule(ActorCritic("dr"))
    spec = deploy_layout("dr", module.estimates, "random", "", LIMITS)
    runtime = Runtime(onnx_bytes(module), spec)
    out = runtime.infer(*realistic_inputs(module, 3))
    assert np.isfinite(out["action"]).all() and np.isnan(out["force"]).all() and not runtime.estimates
    with pytest.raises(ExportError, match="oracle"):
        DeployModule(ActorCritic("oracle"))


@pytest.mark.parametrize(
    "modules", ["forceloco.deploy.runtime, forceloco.deploy.go1_adapter", "forceloco.cli"]
)
def test_runtime_and_cli_import_neither_torch_nor_mujoco(modules):
    code = f"import sys, {modules}; print('torch' in sys.modules, 'mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False False"


def test_runtime_refuses_a_mismatched_layout(exported, tmp_path):
    spec = json.loads((exported / "layout.json").read_text())
    spec["joint_order"] = list(reversed(spec["joint_order"]))
    (tmp_path / "layout.json").write_text(json.dumps(spec))
    (tmp_path / "model.onnx").write_bytes((exported / "model.onnx").read_bytes())
    with pytest.raises(LayoutError, match="joint_order"):
        Runtime.load(tmp_path)
    with pytest.raises(FileNotFoundError, match="forceloco export"):
        Runtime.load(tmp_path / "missing")


def test_runtime_refuses_a_corrupted_model(exported, tmp_path):
    for name in ("layout.json", "model.onnx"):
        (tmp_path / name).write_bytes((exported / name).read_bytes())
    Runtime.load(tmp_path)
    model = bytearray((tmp_path / "model.onnx").read_bytes())
    model[len(model) // 2] ^= 0xFF
    (tmp_path / "model.onnx").write_bytes(bytes(model))
    with pytest.raises(LayoutError, match="SHA-256"):
        Runtime.load(tmp_path)


class Recorder:
    """A backend that records its inputs and returns zeros."""

    def __init__(self):
        self.calls = []

    def __call__(self, obs, history):
        self.calls.append((obs.copy(), history.copy()))
        n = obs.shape[0]
        return [np.zeros((n, 12), np.float32), np.zeros((n, 3), np.float32), np.ones((n, 3), np.float32)]


def reading(**changes) -> Reading:
    fields = dict(
        joint_pos=go1.Q_NOMINAL.copy(),
        joint_vel=np.zeros(12),
        gyro=np.zeros(3),
        quaternion=np.array([1.0, 0, 0, 0]),
    )
    fields.update(changes)
    return Reading(**fields)


def test_runtime_history_is_newest_first_and_filled_at_start():
    rec = Recorder()
    rt = Runtime(rec, deploy_layout("ours", True, "", "", LIMITS))
    rt.step(reading(gyro=np.array([1.0, 0, 0])), np.zeros(3))
    rt.step(reading(gyro=np.array([2.0, 0, 0])), np.zeros(3))
    first, second = rec.calls[0][1][0], rec.calls[1][1][0]
    np.testing.assert_allclose(first.reshape(10, 45)[:, 0], 1.0)  # filled with o_0
    np.testing.assert_allclose(second.reshape(10, 45)[:, 0], [2.0] + [1.0] * 9)  # newest first
    rt.reset()
    rt.step(reading(gyro=np.array([3.0, 0, 0])), np.zeros(3))
    np.testing.assert_allclose(rec.calls[2][1][0].reshape(10, 45)[:, 0], 3.0)


def test_runtime_observation_matches_the_env(eval_env_factory):
    env = eval_env_factory(1, seed=3)
    env.reset()
    env.set_command(np.array([0.5, -0.2, 0.3]))
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs = env.step(rng.uniform(-1, 1, size=(1, 12)))[0]
    b = env.backend
    rt = Runtime(Recorder(), deploy_layout("ours", True, "", "", LIMITS))
    rt.last_action = env.state.actions[0].copy()
    r = Reading(
        joint_pos=b.joint_pos()[0], joint_vel=b.joint_vel()[0], gyro=b.qvel[0, 3:6], quaternion=b.qpos[0, 3:7]
    )
    np.testing.assert_allclose(rt.observe(r, env.state.command[0]), obs["policy"][0], atol=1e-5)
    g = obs["policy"][0, 3:6]
    rg = Reading(joint_pos=r.joint_pos, joint_vel=r.joint_vel, gyro=r.gyro, gravity=g)
    np.testing.assert_allclose(rt.observe(rg, env.state.command[0]), obs["policy"][0], atol=1e-5)


@pytest.mark.parametrize(
    ("changes", "command", "match"),
    [
        ({"joint_pos": np.zeros(11)}, np.zeros(3), "joint_pos must have shape"),
        ({"joint_vel": np.full(12, np.nan)}, np.zeros(3), "joint_vel is not finite"),
        ({"quaternion": np.array([2.0, 0, 0, 0])}, np.zeros(3), "unit quaternion"),
        ({"gravity": np.array([0, 0, -1.0])}, np.zeros(3), "exactly one"),
        ({}, np.zeros(2), "command must have shape"),
    ],
)
def test_runtime_validates_inputs(changes, command, match):
    rt = Runtime(Recorder(), deploy_layout("ours", True, "", "", LIMITS))
    with pytest.raises(InputError, match=match):
        rt.step(reading(**changes), command)
    with pytest.raises(InputError, match="history must have shape"):
        rt.infer(np.zeros((1, 45), np.float32), np.zeros((1, 449), np.float32))


@pytest.mark.parametrize(("contacts", "dt"), [("training", 0.005), ("menagerie", 0.002)])
def test_sim_contact_forces_balance_a_force_applied_on_the_back(contacts, dt):
    """A known 22 N force at a point on the trunk's back (force + its moment) comes back out of
    the contact balance: Σ contact = −(F + m g), in both physics settings."""
    sim = SimGo1(contacts, dt)
    assert sim.substeps == round(0.02 / dt)
    force = np.array([20.0, -10.0, 0.0])

    def external(s):
        return force, s.base_point(np.array([-0.05, 0.0, 0.06]))

    total = np.zeros(3)
    for k in range(150):
        sim.tick(go1.Q_NOMINAL, external)
        if k >= 125:
            total += sim.data.cfrc_ext[1:, 3:].sum(axis=0) - force
    weight = np.array([0.0, 0.0, -9.81 * sim.model.body_mass.sum()])
    np.testing.assert_allclose(total / 25, -(force + weight), atol=0.02 * 125)
    with pytest.raises(ValueError, match="divide"):
        SimGo1("training", 0.003)


def test_shipped_policy_walks_in_both_physics_through_the_runtime(exported):
    rt = Runtime.load(exported)
    for contacts, dt in (("training", 0.005), ("menagerie", 0.002)):
        res = simulate(rt, SimGo1(contacts, dt), 5.0, command=np.array([0.8, 0.0, 0.0]))
        assert not res["fell"]
        assert res["velocity"][-50:, 0].mean() == pytest.approx(0.8, abs=0.2), contacts


def test_leash_commands_come_from_the_estimate_only(exported):
    from forceloco.interaction import leash_command
    from forceloco.interaction.guidance import PAPER

    rt = Runtime.load(exported)
    leash = Leash(HandlePath("straight"), guidance=PAPER)
    res = simulate(rt, SimGo1("training", 0.005), 6.0, leash=leash)
    # with the guidance layer off, each tick's command is M(previous tick's estimate), clipped
    want = leash_command(res["force_est"][:-1, :2], limits=tuple(rt.spec["command_limits"]))
    np.testing.assert_allclose(res["command"][1:], want)
    assert res["pos"][-1, 0] > 1.0  # it was led forward


@pytest.mark.parametrize("path", ["figure8", "stopgo", "behind"])
def test_guided_leash_runs_every_new_path(exported, path):
    from forceloco.deploy.leash_trial import leash_trial, summarize

    seconds = 8.0 if path == "stopgo" else 4.0  # stopgo: the first stop starts at 6 s
    summary = summarize(leash_trial(Runtime.load(exported), path, seconds))
    assert summary["yaw_sign_changes_per_s"] >= 0.0 and np.isfinite(summary["heading_rmse_deg"])
    assert ("stop_speed_max_mps" in summary) == (path == "stopgo")


def test_leash_cli_writes_report(exported, tmp_path, capsys):
    cli.main(["leash", "--onnx", str(exported), "--path", "circle", "--seconds", "6", "--out", str(tmp_path)])
    assert {"leash.csv", "leash.png", "summary.json"} <= {p.name for p in tmp_path.iterdir()}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert {"heading_rmse_deg", "path_distance_mean_m", "force_rmse_n", "fell"} <= set(summary)
    assert summary["source"] == shipped_source()  # the checkpoint it ran, for tests/test_provenance.py
    header = (tmp_path / "leash.csv").read_text().splitlines()[0].split(",")
    assert {"t", "command_x", "force_est_x", "force_true_x", "handle_x"} <= set(header)
    assert "heading RMSE" in capsys.readouterr().out


def test_leash_cli_walks_the_handle_at_the_given_speed(exported, tmp_path, capsys):
    args = ["leash", "--onnx", str(exported), "--path", "straight", "--seconds", "3", "--out", str(tmp_path)]
    cli.main([*args, "--speed", "0.5"])
    rows = (tmp_path / "leash.csv").read_text().splitlines()
    header = rows[0].split(",")
    t, x = (np.array([float(r.split(",")[header.index(k)]) for r in rows[1:]]) for k in ("t", "handle_x"))
    walking = t >= 1.5  # the handle starts at 1 s
    assert np.polyfit(t[walking], x[walking], 1)[0] == pytest.approx(0.5, rel=1e-6)
    capsys.readouterr()
    with pytest.raises(SystemExit) as stop:
        cli.main([*args, "--speed", "0"])
    assert stop.value.code == 2 and "speed must lie in (0, 1.5] m/s" in capsys.readouterr().err


def test_deploy_sim_cli_reports_the_gap(exported, tmp_path, capsys):
    out = tmp_path / "s2s.json"
    cli.main(
        [
            "deploy",
            "--onnx",
            str(exported),
            "--sim",
            "--command",
            "0.5",
            "0",
            "0",
            "--seconds",
            "4",
            "--payload",
            "3",
            "--json",
            str(out),
        ]
    )
    figures = json.loads(out.read_text())
    assert set(figures) == {"source", "settings", "training", "menagerie", "gap"}
    assert figures["source"] == shipped_source()
    assert figures["settings"] == {
        "seconds": 4.0,
        "command": [0.5, 0.0, 0.0],
        "leash": None,
        "payload_kg": 3.0,
        "force_base": None,
        "sweep": False,
    }
    assert figures["gap"]["e_vel"] == pytest.approx(
        figures["menagerie"]["e_vel"] - figures["training"]["e_vel"]
    )
    assert "menagerie dt 0.002" in capsys.readouterr().out


def test_cli_errors_are_one_line(exported, capsys):
    with pytest.raises(SystemExit):
        cli.main(["deploy", "--onnx", str(exported), "--sim", "--seconds", "1"])
    assert "either --command" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["export", "--checkpoint", "/nonexistent/ckpt.pt", "--out", "/tmp/x"])
    assert "not found" in capsys.readouterr().err
    with pytest.raises(SystemExit) as bad_payload:
        cli.main(["deploy", "--onnx", str(exported), "--sim", "--command", "0", "0", "0", "--payload", "-5"])
    assert bad_payload.value.code == 2 and "must be ≥ 0" in capsys.readouterr().err


def test_deploy_exits_1_when_the_adapter_trips(exported, capsys):
    pytest.importorskip("unitree_legged_sdk")
    # no robot answers on loopback: the adapter trips ("no LowState"), damps, and exits 1
    args = ["deploy", "--onnx", str(exported), "--seconds", "1.2", "--robot-ip", "127.0.0.1"]
    with pytest.raises(SystemExit) as tripped:
        cli.main(args)
    assert tripped.value.code == 1 and "no LowState" in capsys.readouterr().out


def test_bench_deploy_runs(tmp_path):
    out = tmp_path / "deploy.json"
    cli.main(["bench", "deploy", "--steps", "50", "--json", str(out)])
    result = json.loads(out.read_text())
    assert set(result["backends"]) == {"torch eager", "onnxruntime"}
    assert result["backends"]["onnxruntime"]["median_us"] > 0


def test_leash_video(exported, tmp_path):
    cli.main(
        [
            "leash",
            "--onnx",
            str(exported),
            "--path",
            "straight",
            "--seconds",
            "2.5",
            "--out",
            str(tmp_path),
            "--video",
        ]
    )
    import imageio.v2 as imageio

    reader = imageio.get_reader(str(tmp_path / "leash.mp4"))
    assert reader.count_frames() == 63 and reader.get_data(0).shape == (360, 480, 3)  # 25 fps
    reader.close()


def test_a_constant_base_frame_force_is_applied_at_the_com_and_logged_as_truth(exported):
    """A known force in: the trunk gets rot·f at its centre of mass (no torque), and the
    log's true force is f in the base frame on every tick, whatever the robot's attitude."""
    from forceloco.deploy.single_robot import constant_force

    sim = SimGo1("training", 0.005)
    sim.data.qpos[3:7] = [np.cos(0.3), 0.0, 0.0, np.sin(0.3)]  # yawed 0.6 rad
    force = np.array([30.0, -10.0, 5.0])
    world, point = constant_force(force)(sim)
    np.testing.assert_allclose(sim.rot.T @ world, force, atol=1e-12)
    np.testing.assert_allclose(point, sim.data.xipos[sim.index.base_body])
    assert constant_force(np.zeros(3)) is None
    res = simulate(Runtime.load(exported), sim, 1.0, command=np.zeros(3), force_base=force)
    np.testing.assert_allclose(res["force_true"], np.broadcast_to(force, res["force_true"].shape), atol=1e-9)
    with pytest.raises(ValueError, match="three finite numbers"):
        simulate(Runtime.load(exported), sim, 1.0, command=np.zeros(3), force_base=[np.nan, 0, 0])


def test_force_sweep_covers_every_case_and_judges_the_menagerie_bars(exported, monkeypatch):
    from forceloco.deploy import force_sweep

    calls = []

    def fake(runtime, seconds, command, force_base):  # RMSE = |F| / 10 N; walking bias 1 N x
        calls.append((tuple(command), tuple(force_base)))
        walking_no_load = command[0] > 0 and not force_base.any()
        summary = {"force_rmse_n": float(np.abs(force_base).sum()) / 10.0, "e_vel": 0.05, "fell": False}
        summary |= {f"force_bias_{a}_n": (1.0 if a == "x" and walking_no_load else 0.0) for a in "xyz"}
        return {"training": summary, "menagerie": summary, "gap": {}}

    monkeypatch.setattr(force_sweep, "sim_to_sim", lambda rt, s, c, force_base: fake(rt, s, c, force_base))
    result = force_sweep.sweep(Runtime.load(exported), 1.0, progress=False)
    assert len(calls) == len(set(calls)) == 2 * (1 + 3 * 2 * 3)  # 2 motions × (no load + 18)
    summary = result["summary"]["menagerie"]
    assert summary["worst_force_rmse_n"] == 5.0 and summary["walking_bias_n"] == [1.0, 0.0, 0.0]
    assert result["pass"] == {"worst_force_rmse": False, "walking_bias": True, "no_falls": True}
    assert "| walking | −50 N z | 5.00 | 5.00 |" in force_sweep.table(result)


def test_deploy_sim_resume_keeps_a_result_of_the_same_checkpoint_and_settings(
    exported, tmp_path, monkeypatch, capsys
):
    """--resume takes the --json result back (and prints its table) when it names the same
    checkpoint file and settings; other settings, another checkpoint or an older layout are
    measured again."""
    from forceloco.deploy import sim_to_sim

    runs = []

    def fake(runtime, seconds, command, leash, payload_kg, force_base):
        runs.append(seconds)
        summary = {"e_vel": seconds / 100, "force_rmse_n": 1.0, "fell": False}
        return {"training": summary, "menagerie": summary, "gap": {"e_vel": 0.0, "force_rmse_n": 0.0}}

    monkeypatch.setattr(sim_to_sim, "sim_to_sim", fake)
    out = tmp_path / "walk.json"

    def deploy(seconds: str, *extra: str) -> str:
        capsys.readouterr()
        walk = ("deploy", "--onnx", str(exported), "--sim", "--command", "1", "0", "0")
        cli.main([*walk, "--seconds", seconds, "--json", str(out), *extra])
        return capsys.readouterr()

    deploy("3")
    made = out.stat().st_mtime_ns
    kept = deploy("3", "--resume")
    assert runs == [3.0] and out.stat().st_mtime_ns == made
    assert "kept (same checkpoint file and settings)" in kept.err and "0.030" in kept.out
    assert "other settings: measuring it again" in deploy("4", "--resume").err and runs == [3.0, 4.0]
    data = json.loads(out.read_text())
    out.write_text(json.dumps({**data, "source": {**data["source"], "sha256": "0" * 64}}))
    assert "another checkpoint: measuring it again" in deploy("4", "--resume").err
    out.write_text("[]")  # a bare list, as results were written before they named their source
    deploy("4", "--resume")
    assert runs == [3.0, 4.0, 4.0, 4.0] and json.loads(out.read_text())["source"] == shipped_source()
    deploy("4")  # without --resume: measured again
    assert len(runs) == 5
    with pytest.raises(SystemExit) as stop:
        cli.main(["deploy", "--onnx", str(exported), "--sim", "--command", "1", "0", "0", "--resume"])
    assert stop.value.code == 2 and "give --json FILE" in capsys.readouterr().err


def test_deploy_sim_refuses_mixed_scenarios(exported, capsys):
    for args, message in (
        (["--sim", "--sweep", "--command", "1", "0", "0"], "--sweep sets its own"),
        (["--sim", "--leash", "straight", "--force", "10", "0", "0"], "--force goes with --command"),
        (["--force", "10", "0", "0"], "add --sim"),
    ):
        with pytest.raises(SystemExit) as stop:
            cli.main(["deploy", "--onnx", str(exported), *args])
        assert stop.value.code == 2 and message in capsys.readouterr().err


def test_force_ladder_reads_a_known_force_back(tmp_path):
    """scripts/force_ladder.py on the shipped Ours: a 30 N lift in, about 30 N out of the
    estimate, standing and walking, with the checkpoint named in the JSON; the calves' PD
    deflection q − q_des (negative: the load bends the knee past its target) is smaller under
    the lift than under a 30 N push down, by far more than the 0.01 rad noise on q."""
    root = Path(__file__).parents[1]
    out = tmp_path / "ladder.json"
    args = ["checkpoints/ours", "--axis", "z", "--forces", "30", "-30", "--seconds", "4", "--json", str(out)]
    subprocess.run([sys.executable, str(root / "scripts" / "force_ladder.py"), *args], check=True, cwd=root)
    data = json.loads(out.read_text())
    rows = {(r["motion"], r["force_n"]): r for r in data["rows"]}
    assert list(rows) == [("standing", 30.0), ("standing", -30.0), ("walking", 30.0), ("walking", -30.0)]
    for row in data["rows"]:
        assert not row["fell"] and 0.2 < row["base_height_m"] < 0.3
    for motion in ("standing", "walking"):
        assert rows[motion, 30.0]["estimate_mean_n"] == pytest.approx(30.0, abs=3.0)
        lifted, pushed = rows[motion, 30.0]["calf_deflection_rad"], rows[motion, -30.0]["calf_deflection_rad"]
        assert pushed < lifted - 0.05 and lifted < 0.0
    assert data["source"]["checkpoint"] == "checkpoints/ours"
