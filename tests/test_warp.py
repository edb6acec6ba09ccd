"""The mujoco-warp backend, on Warp's CPU device (slow: the first step compiles for about half a
minute, then kernels are cached under ~/.cache/warp). Skipped where the ``warp`` extra is missing."""

import importlib.util

import numpy as np
import pytest
import torch
from scripts import load
from torchrl.envs.utils import check_env_specs

from mol_torchrl.envs import QuadrupedConfig, QuadrupedEnv

pytestmark = [
    pytest.mark.skipif(importlib.util.find_spec("mujoco_warp") is None or importlib.util.find_spec("warp") is None,
                       reason="mujoco-warp is not installed (pip install '.[warp]')"),
    # one worker imports mujoco_warp (seconds) and compiles the kernels for the module's pair of envs
    pytest.mark.xdist_group("warp"),
]

# float32 (warp) against float64 (MuJoCo C) over 50 control steps (1 s, 200 physics steps) of
# gait-like targets, one robot falling: measured max gap 4.7e-6 here; contacts can amplify
# rounding, so the bar leaves a margin of 20x
QPOS_TOLERANCE = 1e-4  # rad or m, max over envs, steps and coordinates


@pytest.fixture(scope="module")
def pair():
    cpu = QuadrupedEnv(4, seed=0)
    warp = QuadrupedEnv(4, seed=0, backend="warp", device="cpu")
    return cpu, warp


def test_same_specs_and_keys(pair):
    cpu, warp = pair
    assert warp.observation_spec == cpu.observation_spec
    assert warp.action_spec == cpu.action_spec and warp.done_spec == cpu.done_spec
    check_env_specs(warp)


def test_qpos_trajectories_match_the_cpu_backend_over_50_control_steps(pair):
    cpu, warp = pair
    td_cpu, td_warp = cpu.reset(), warp.reset()
    # the same initial states: the cpu backend's noisy starts copied into warp's worlds
    warp.sim.qpos.copy_(torch.from_numpy(cpu.sim.qpos))
    warp.sim.qvel.copy_(torch.from_numpy(cpu.sim.qvel))
    warp.sim.forward()
    gen = torch.Generator().manual_seed(0)
    t = torch.arange(50, dtype=torch.float64)[:, None, None] * cpu.control_period
    phase = torch.rand(1, 4, 12, generator=gen, dtype=torch.float64) * 2 * np.pi
    actions = (0.4 * torch.sin(2 * np.pi * 2.0 * t + phase)).float()  # smooth, gait-like targets [50, 4, 12]
    errors = []
    for step in range(50):
        a = actions[step]
        out_cpu, out_warp = cpu.step(td_cpu.set("action", a)), warp.step(td_warp.set("action", a))
        td_cpu, td_warp = out_cpu["next"], out_warp["next"]
        errors.append(np.abs(warp.sim.qpos.double().numpy() - cpu.sim.qpos).max())
        assert torch.equal(td_cpu["done"], td_warp["done"]), f"step {step}: falls differ"
    errors = np.array(errors)
    print(f"max |qpos_warp - qpos_cpu| per 10 steps: {errors.reshape(5, 10).max(1).round(5).tolist()}")
    assert errors.max() < QPOS_TOLERANCE, f"max |qpos_warp - qpos_cpu| = {errors.max():.4f} (step {errors.argmax()})"
    # the robots really moved: the comparison is not of two statues
    assert np.abs(cpu.sim.qpos[:, 7:] - cpu.quadruped.stand).max() > 0.1
    obs_gap = (td_warp["observation"] - td_cpu["observation"]).abs().max()
    assert obs_gap < 1e-2, f"observation gap {obs_gap:.3g}"


def test_partial_reset_and_instability_are_handled_on_the_device(pair):
    _, warp = pair
    td = warp.reset()
    td = warp.step(td.set("action", torch.zeros(4, 12)))["next"]
    before = warp.sim.qpos.clone()
    warp.sim.qvel[2, 0] = float("nan")  # env 2 blows up during the next step
    out = warp.step(td.set("action", torch.zeros(4, 12)))["next"]
    assert out["unstable"].reshape(-1).tolist() == [False, False, True, False]
    assert out["truncated"][2] and not out["terminated"][2]
    assert torch.isfinite(warp.sim.qpos).all() and warp.unstable_total >= 1
    mask = torch.tensor([True, False, False, False])
    kept = warp.sim.qpos[1].clone()
    warp.reset(out.set("_reset", mask[:, None]))
    assert torch.equal(warp.sim.qpos[1], kept)
    stand = torch.as_tensor(warp.quadruped.stand, dtype=torch.float32)
    assert (warp.sim.qpos[0, 7:] - stand).abs().max() <= warp.config.reset_noise + 1e-6
    assert not torch.equal(warp.sim.qpos[0], before[0])


def test_unavailable_device_or_backend_is_refused():
    with pytest.raises(ValueError, match="backend='gpu'"):
        QuadrupedEnv(2, backend="gpu")
    if not torch.cuda.is_available():
        with pytest.raises(RuntimeError, match="no CUDA device"):
            QuadrupedEnv(2, backend="warp", device="cuda")


def test_robustness_options_are_refused_on_the_warp_backend():
    from mol_torchrl.envs import Robustness

    with pytest.raises(ValueError, match="push_every=10.*WarpQuadrupedSim has no robustness options"):
        pushes = QuadrupedConfig(robustness=Robustness(push_every=10, push_velocity=0.5))
        QuadrupedEnv(2, config=pushes, backend="warp", device="cpu")


def test_the_recipe_runs_end_to_end_on_the_warp_backend(tmp_path):

    ppo_mol = load("recipes/ppo_mol.py")

    # 10-step episodes, no evaluations during training: warp on the CPU steps slowly; the final
    # evaluation on the grid still runs on it
    metrics = ppo_mol.main(["--preset", "smoke", "--backend", "warp", "--device", "cpu", "--episode-steps", "10",
                            "--eval-every", "0", "--no-figures", "--out", str(tmp_path)])
    assert metrics["simulations"] == 48 and (tmp_path / "metrics.json").exists()
    assert 0 < metrics["grid_mean_distance"] < 2 * metrics["standing_still_distance"]


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device here")
def test_cuda_backend_matches_the_cpu_backend():
    cpu = QuadrupedEnv(64, seed=0)
    gpu = QuadrupedEnv(64, seed=0, backend="warp", device="cuda")
    td_cpu, td_gpu = cpu.reset(), gpu.reset()
    gpu.sim.qpos.copy_(torch.from_numpy(cpu.sim.qpos))
    gpu.sim.qvel.copy_(torch.from_numpy(cpu.sim.qvel))
    gpu.sim.forward()
    actions = torch.rand(50, 64, 12, generator=torch.Generator().manual_seed(0)) * 0.5 - 0.25
    for step in range(50):
        td_cpu = cpu.step(td_cpu.set("action", actions[step]))["next"]
        td_gpu = gpu.step(td_gpu.set("action", actions[step].cuda()))["next"]
    assert td_gpu["observation"].device.type == "cuda"
    gap = np.abs(gpu.sim.qpos.double().cpu().numpy() - cpu.sim.qpos).max()
    assert gap < QPOS_TOLERANCE * 10, f"max |qpos_cuda - qpos_cpu| = {gap:.3g}"


@pytest.mark.parametrize("scenario", ["limited", "back", "run"])
def test_scenarios_match_the_cpu_backend_under_random_actions(scenario):
    cpu = QuadrupedEnv(4, scenario, seed=1)
    warp = QuadrupedEnv(4, scenario, seed=1, backend="warp", device="cpu")
    td_cpu, td_warp = cpu.reset(), warp.reset()
    warp.sim.qpos.copy_(torch.from_numpy(cpu.sim.qpos))
    warp.sim.qvel.copy_(torch.from_numpy(cpu.sim.qvel))
    warp.sim.forward()
    actions = torch.rand(50, 4, 12, generator=torch.Generator().manual_seed(1)) * 2 - 1
    gap = 0.0
    for step in range(50):
        td_cpu = cpu.step(td_cpu.set("action", actions[step]))["next"]
        td_warp = warp.step(td_warp.set("action", actions[step]))["next"]
        gap = max(gap, float(np.abs(warp.sim.qpos.double().numpy() - cpu.sim.qpos).max()))
        assert torch.equal(td_cpu["done"], td_warp["done"]), f"step {step}: falls differ"
    assert gap < QPOS_TOLERANCE, f"{scenario}: max |qpos_warp - qpos_cpu| = {gap:.3g}"
