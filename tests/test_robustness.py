"""Sim-to-real options (envs.config.Robustness): each changes what it says and nothing else, is
seeded, and a run trained with all of them resumes from a checkpoint to the uninterrupted result."""

from pathlib import Path

import numpy as np
import pytest
import torch
from scripts import load

from mol_torchrl.envs import QuadrupedConfig, QuadrupedEnv, Robustness
from mol_torchrl.envs.config import OBSERVATION_NOISE_SCALES
from mol_torchrl.envs.physics import COLUMNS

ppo_mol = load("recipes/ppo_mol.py")

ROOT = Path(__file__).resolve().parents[1]



def zeros(n):
    return lambda td: td.set("action", torch.zeros(n, 12))


def test_friction_is_scaled_per_env_at_reset_within_its_range_and_seeded():
    nominal = QuadrupedEnv(1, seed=0).quadruped.mj.geom_friction[:, 0]
    config = QuadrupedConfig(robustness=Robustness(friction=(0.5, 1.5)))
    envs = [QuadrupedEnv(64, config=config, seed=s) for s in (3, 3, 4)]
    scales = []
    for env in envs:
        env.reset()
        friction = env.sim.batch.expanded("geom_friction")[:, :, 0]
        scale = friction / nominal
        assert np.allclose(scale, scale[:, :1])  # one scale per env, every geom
        assert (scale >= 0.5).all() and (scale <= 1.5).all() and scale[:, 0].std() > 0.2
        scales.append(scale[:, 0])
    assert np.array_equal(scales[0], scales[1]) and not np.array_equal(scales[0], scales[2])  # seeded
    off = QuadrupedEnv(4, seed=3)
    off.reset()
    assert off.sim.batch.expanded("geom_friction") is None  # off: the shared model, untouched


def test_added_mass_is_on_the_base_and_a_heavier_robot_stands_lower():
    light = QuadrupedEnv(8, seed=0, config=QuadrupedConfig(robustness=Robustness(added_mass=(0.0, 0.0))))
    heavy = QuadrupedEnv(8, seed=0, config=QuadrupedConfig(robustness=Robustness(added_mass=(4.0, 4.0))))
    base = heavy.quadruped.base_body_id
    heights = []
    for env in (light, heavy):
        rollout = env.rollout(150, zeros(8), break_when_any_done=False)
        heights.append(float(rollout["next", "base_height"][:, -50:].mean()))
    masses = heavy.sim.batch.expanded("body_mass")
    assert np.allclose(masses[:, base], light.quadruped.mj.body_mass[base] + 4.0)
    assert np.allclose(np.delete(masses, base, axis=1), np.delete(light.sim.batch.expanded("body_mass"), base, 1))
    assert heights[1] < heights[0] - 2e-3, heights  # the servos sag under 4 kg more


def test_pushes_kick_the_base_every_k_steps_and_only_then():
    """A pushed simulation and a plain twin start every step from the same state (copied over),
    so the gap after each step is that step's kick alone: horizontal base velocity, after steps
    10, 20 and 30 only, fresh draws each time, within the bound."""
    pushes = Robustness(push_every=10, push_velocity=0.5)
    pushed = QuadrupedEnv(4, config=QuadrupedConfig(reset_noise=0.0, robustness=pushes), seed=0).sim
    plain = QuadrupedEnv(4, config=QuadrupedConfig(reset_noise=0.0), seed=0).sim
    pushed.reset(), plain.reset()
    action = np.zeros((4, 12))
    kicks = {}
    for step in range(1, 36):
        for name in ("qpos", "qvel"):
            getattr(plain, name)[:] = getattr(pushed, name)
        plain.forward()
        pushed.step(action), plain.step(action)
        gap = pushed.qvel - plain.qvel
        assert np.abs(gap[:, 2:]).max() < 1e-6, step  # nothing but the base's horizontal velocity
        if step % 10:
            assert np.abs(gap[:, :2]).max() < 1e-6, step  # no kick between kicks
        else:
            kicks[step] = gap[:, :2]
    assert sorted(kicks) == [10, 20, 30]
    for kick in kicks.values():
        assert np.abs(kick).max() <= 0.5 + 1e-6 and np.abs(kick).max() > 0.05  # within its per-axis bound
    assert not np.allclose(kicks[10], kicks[20]) and not np.allclose(kicks[20], kicks[30])  # drawn anew


def test_observation_noise_has_legged_gyms_scales_and_spares_the_true_state():
    noise = Robustness(observation_noise=1.0)
    clean = QuadrupedEnv(256, config=QuadrupedConfig(reset_noise=0.0), seed=0).rollout(
        5, zeros(256), break_when_any_done=False)
    noisy = QuadrupedEnv(256, config=QuadrupedConfig(reset_noise=0.0, robustness=noise), seed=0).rollout(
        5, zeros(256), break_when_any_done=False)
    for key in ("velocity", "base_height", "joint_pos"):  # the true state: the physics is untouched
        assert torch.equal(noisy["next", key], clean["next", key]), key
    assert torch.equal(noisy["next", "reward"], clean["next", "reward"])
    noise = (noisy["next", "observation"] - clean["next", "observation"]).reshape(-1, 45)
    for name, scale in OBSERVATION_NOISE_SCALES.items():
        std = float(noise[:, COLUMNS[name]].std())
        assert std == pytest.approx(scale, rel=0.05, abs=1e-6), name


def test_a_run_with_every_option_resumes_to_the_uninterrupted_result(tmp_path):
    options = ["--friction", "0.6,1.4", "--added-mass=-1,2", "--push-every", "15", "--push-velocity", "0.5",
               "--obs-noise", "1.0", "--episode-steps", "20", "--no-figures"]
    plain = ppo_mol.main(["--preset", "smoke", "--episode-steps", "20", "--no-figures",
                          "--out", str(tmp_path / "plain")])
    straight = ppo_mol.main(["--preset", "smoke", *options, "--total-simulations", "64", "--out",
                             str(tmp_path / "straight")])
    ppo_mol.main(["--preset", "smoke", *options, "--out", str(tmp_path / "resumed")])
    resumed = ppo_mol.main(["--out", str(tmp_path / "resumed"), "--resume", "--total-simulations", "64"])
    for key in ("mean_reward_curve", "grid_mean_distance", "population_mean_distance", "eval_curve"):
        assert resumed[key] == straight[key], key
    assert straight["mean_reward_curve"][:6] != plain["mean_reward_curve"]  # the options changed training


def test_a_partial_reset_redraws_only_the_reset_envs_and_leaves_the_others_alone():
    options = Robustness(friction=(0.5, 1.5), added_mass=(-1.0, 3.0))
    twins = [QuadrupedEnv(4, seed=7, config=QuadrupedConfig(robustness=options)) for _ in range(2)]
    for env in twins:
        env.reset()
        for _ in range(5):
            env.sim.step(np.zeros((4, 12)))
    reset, untouched = twins
    before = {name: reset.sim.batch.expanded(name).copy() for name in ("geom_friction", "body_mass")}
    reset.sim.reset(np.array([True, False, False, False]))
    for name, old in before.items():
        new = reset.sim.batch.expanded(name)
        assert not np.array_equal(new[0], old[0]) and np.array_equal(new[1:], old[1:]), name
    for _ in range(10):
        for env in twins:
            env.sim.step(np.zeros((4, 12)))
    assert np.array_equal(reset.sim.qpos[1:], untouched.sim.qpos[1:])  # the others' physics, bit for bit
    with pytest.raises(ValueError, match="the base weighs"):
        QuadrupedEnv(1, config=QuadrupedConfig(robustness=Robustness(added_mass=(-50.0, 0.0))))


def test_unstable_evaluation_episodes_are_counted_per_draw(tmp_path, monkeypatch):
    """An evaluation episode ended by an unstable simulation (reset, its remaining steps at zero
    velocity) is counted in its own draw: with the first final draw's env holding one simulation
    far past its stable timestep, that draw counts its measured episodes so ended (grid, population)
    and the second draw, a fresh env, none; the training envs' count stays theirs."""
    from mol_torchrl.run import measure

    made = []

    def first_draw_unstable(*args, **kwargs):
        env = real(*args, **kwargs)
        if not made:
            env.base_env.sim.batch.expand("opt.timestep")[0] = 0.2  # slot 0 blows up again and again
        made.append(env)
        return env

    real = measure.make_env
    monkeypatch.setattr(measure, "make_env", first_draw_unstable)
    metrics = ppo_mol.main(["--preset", "smoke", "--out", str(tmp_path), "--episode-steps", "10", "--eval-draws", "2",
                            "--no-figures"])
    counts = metrics["evaluation_unstable_resets"]
    assert len(made) == 2 and counts["draws"][0] > 0 and counts["draws"][1] == 0, counts
    # at most one measured episode per batch of the env's slot 0: the grid's and the population's batches
    size = made[0].batch_size.numel()
    assert counts["draws"][0] <= -(-125 // size) + -(-len(metrics["population_commands"]) // size)
    assert counts["curve_env"] == 0 and metrics["unstable_resets"] == 0  # the training curve's and training's envs
