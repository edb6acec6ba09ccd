"""recipes/export.py: a smoke-trained policy exported to ONNX and TorchScript acts as the torch policy
does on real observations, and recipes/sim2sim_example.py, driving the ONNX model in a plain MuJoCo
loop, sees what the TorchRL env sees. Needs the ``export`` extra (onnxruntime); skipped without it."""

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch
from scripts import load
from tensordict import TensorDict
from torchrl.checkpoint import Checkpoint, CheckpointRotation
from torchrl.envs import ExplorationType, set_exploration_type
from torchrl.envs.utils import step_mdp

from mol_torchrl.envs import OBSERVATION_DIM, OBSERVATION_LAYOUT
from mol_torchrl.ppo import collection_policy, make_actor_critic
from mol_torchrl.run import RunDir, make_env

ort = pytest.importorskip("onnxruntime")
ROOT = Path(__file__).resolve().parents[1]
export = load("recipes/export.py")
ppo_mol = load("recipes/ppo_mol.py")
pytestmark = pytest.mark.xdist_group("export")  # one worker trains and exports the module's run


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A smoke run (10-step episodes), exported in both formats to RUN/export."""
    out = tmp_path_factory.mktemp("run")
    ppo_mol.main(["--preset", "smoke", "--episode-steps", "10", "--no-figures", "--out", str(out)])
    export.main(["--checkpoint", str(out)])
    return out


def trained(run: Path, num_envs: int, seed: int):
    """The run's env and its trained actor's deterministic collection path."""
    cfg = RunDir(run).config(resume=False)
    env = make_env(cfg, num_envs, seed=seed)
    actor, _, _ = make_actor_critic(env.action_spec, OBSERVATION_DIM, std=cfg.ppo.std, init_std=cfg.ppo.init_std)
    Checkpoint(policy=actor).load(CheckpointRotation(run / "checkpoints", keep_last=2).latest(), components=["policy"])
    return env, collection_policy(actor)


def torch_actions(policy, observation: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        td = TensorDict(observation=observation, command=command, batch_size=observation.shape[:1])
        return policy(td)["action"]


def test_exported_models_act_as_the_policy_on_real_observations(run):
    env, policy = trained(run, num_envs=8, seed=1)
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        rollout = env.rollout(30, policy, break_when_any_done=False)  # the trained policy's own states
    obs, command = rollout["observation"].reshape(-1, OBSERVATION_DIM), rollout["command"].reshape(-1, 3)
    assert obs.std(0).min() > 0  # real, varied observations (every feature moves, last_action too)
    expected = torch_actions(policy, obs, command)
    session = ort.InferenceSession(str(run / "export" / "policy.onnx"), providers=["CPUExecutionProvider"])
    scripted = torch.jit.load(str(run / "export" / "policy.pt"))
    for size in (1, 7, len(obs)):  # the batch axis is dynamic in both
        o, c = obs[:size], command[:size]
        (onnx_action,) = session.run(["action"], {"observation": o.numpy(), "command": c.numpy()})
        with torch.no_grad():
            script_action = scripted(o, c)
        assert onnx_action.shape == script_action.shape == (size, 12)
        np.testing.assert_allclose(onnx_action, expected[:size].numpy(), rtol=0, atol=1e-5)
        torch.testing.assert_close(script_action, expected[:size], rtol=0, atol=1e-5)


def test_the_json_and_model_describe_the_env(run):
    meta = json.loads((run / "export" / "policy.json").read_text())
    env, _ = trained(run, num_envs=1, seed=0)
    quadruped = env.base_env.quadruped
    assert meta["files"] == {"onnx": "policy.onnx", "torchscript": "policy.pt"}
    assert [(f["name"], f["size"]) for f in meta["observation_layout"]] == list(OBSERVATION_LAYOUT)
    assert meta["observation_layout"][-1]["start"] + meta["observation_layout"][-1]["size"] == OBSERVATION_DIM
    assert meta["joint_names"] == list(quadruped.joint_names) and meta["stand"] == quadruped.stand.tolist()
    assert meta["action_scale"] == 0.5 and meta["control_period"] == 0.02 and meta["substeps"] == 4
    assert meta["command"]["low"] == [-1.0] * 3 and meta["command"]["high"] == [1.0] * 3
    for name in ("model_xml", "model_mjb"):  # the env's compiled model, its feature sensors included
        path = str(run / "export" / meta[name])
        model = mujoco.MjModel.from_xml_path(path) if name == "model_xml" else mujoco.MjModel.from_binary_path(path)
        assert model.nsensordata == quadruped.mj.nsensordata and model.opt.timestep == quadruped.mj.opt.timestep
        assert model.sensor("mol_lin_vel").id >= 0


def test_a_checkpoint_path_and_one_format(run, tmp_path):
    latest = CheckpointRotation(run / "checkpoints", keep_last=2).latest()
    meta = export.main(["--checkpoint", str(latest), "--format", "torchscript", "--out", str(tmp_path)])
    assert meta["files"] == {"torchscript": "policy.pt"} and not (tmp_path / "policy.onnx").exists()
    with pytest.raises(SystemExit):
        export.main(["--checkpoint", str(tmp_path)])  # no run there


def test_the_sim2sim_example_sees_what_the_env_sees(run, tmp_path):
    """The example from the env's own reset state (reset noise included): its 51 observations equal the
    env's, stepped with the example's 50 actions, and those actions are the torch policy's."""
    env, policy = trained(run, num_envs=1, seed=3)
    td = env.reset(TensorDict(command=torch.tensor([[0.0, 0.0, 0.0]]), batch_size=[1]))
    sim = env.base_env.sim
    np.savez(tmp_path / "init.npz", qpos=sim.qpos[0], qvel=sim.qvel[0])
    subprocess.run([sys.executable, str(ROOT / "recipes" / "sim2sim_example.py"), str(run / "export"),
                    "--command", "0", "0", "0", "--steps", "50", "--init", str(tmp_path / "init.npz"),
                    "--record", str(tmp_path / "record.npz")], check=True, timeout=120)
    record = np.load(tmp_path / "record.npz")
    observations = [td["observation"][0]]
    for action in record["actions"]:
        td = env.step(td.set("action", torch.from_numpy(action)[None]))
        observations.append(td["next", "observation"][0])
        td = step_mdp(td)
    np.testing.assert_allclose(record["observations"], torch.stack(observations).numpy(), rtol=0, atol=1e-4)
    actions = torch_actions(policy, torch.from_numpy(record["observations"][:-1]), torch.zeros(50, 3))
    np.testing.assert_allclose(record["actions"], actions.numpy(), rtol=0, atol=1e-5)
