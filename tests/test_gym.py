"""The gymnasium env: the same model, physics and task objects as the TorchRL env (observations,
rewards of every kind with the fall penalty, terminations), one env, gymnasium's checker."""

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from torchrl.envs import TransformedEnv

from mol_torchrl import ENV_ID
from mol_torchrl.envs import OBSERVATION_DIM, QuadrupedConfig, QuadrupedEnv
from mol_torchrl.task import FixedCommands, TrackingRewardConfig, UniformCommands, VelocityCommand


def test_gymnasium_make_and_check_env():
    env = gymnasium.make(ENV_ID)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.shape == (OBSERVATION_DIM + 3,) and obs.dtype == np.float32
    assert np.array_equal(obs[-3:], info["command"])
    obs, reward, terminated, truncated, info = env.step(np.zeros(12, dtype=np.float32))
    assert 0.0 <= reward <= 2.0 and {"angle", "magnitude", "upright", "height", "joint_velocity"} <= set(info)


@pytest.mark.parametrize("kind", ["paper", "exp_kernel"])
def test_gym_and_torchrl_envs_give_the_same_task(kind):
    """Same seed, command, reward config and actions (strong enough to make robots fall): the same
    observations, rewards and termination flags, step for step, through falls and their resets."""
    reward = TrackingRewardConfig(kind=kind, fall_penalty=3.0)
    command = torch.tensor([[0.6, -0.2, 0.4]])
    gym_env = gymnasium.make(ENV_ID, scenario="nominal", source=FixedCommands(command), reward=reward).unwrapped
    task = VelocityCommand(FixedCommands(command), reward=reward)
    torchrl_env = TransformedEnv(QuadrupedEnv(1, "nominal", seed=5), task)
    obs, _ = gym_env.reset(seed=5)
    td = torchrl_env.reset()
    np.testing.assert_array_equal(obs, torch.cat((td["observation"], td["command"]), -1)[0].numpy())
    g, falls = torch.Generator().manual_seed(0), 0
    for _ in range(240):
        action = (torch.rand(1, 12, generator=g) > 0.5).float() * 2 - 1  # bang-bang: falls, and resets
        obs, r, terminated, truncated, _ = gym_env.step(action[0].numpy())
        td["action"] = action
        td, nxt_root = torchrl_env.step_and_maybe_reset(td)
        nxt = td["next"]
        np.testing.assert_array_equal(obs[:OBSERVATION_DIM], nxt["observation"][0].numpy())
        assert r == float(nxt["reward"][0, 0])
        assert (terminated, truncated) == (bool(nxt["terminated"][0, 0]), bool(nxt["truncated"][0, 0]))
        if terminated or truncated:
            falls += terminated
            obs, _ = gym_env.reset()
        td = nxt_root
    assert falls >= 2, "the actions should have made the robot fall (and restart)"


def test_gym_env_seeds_its_commands_like_the_torchrl_source():
    gym_env = gymnasium.make(ENV_ID).unwrapped
    _, info = gym_env.reset(seed=4)
    np.testing.assert_array_equal(info["command"], UniformCommands(seed=4)(1)[0].numpy())
    _, again = gym_env.reset(seed=4)
    np.testing.assert_array_equal(again["command"], info["command"])
    torchrl_env = TransformedEnv(QuadrupedEnv(1, seed=4), VelocityCommand(UniformCommands(seed=4)))
    np.testing.assert_array_equal(torchrl_env.reset()["command"][0].numpy(), info["command"])


def test_gym_env_shares_physics_with_the_batched_env():
    """Same action sequence, same start: the single gym env and env 0 of QuadrupedEnv agree exactly."""
    gym_env = gymnasium.make(ENV_ID, scenario="limited", config=QuadrupedConfig(reset_noise=0.0)).unwrapped
    batched = QuadrupedEnv(1, "limited", config=QuadrupedConfig(reset_noise=0.0))
    obs, _ = gym_env.reset(seed=0, options={"command": [0.5, 0.0, 0.0]})
    td = batched.reset()
    np.testing.assert_array_equal(obs[:OBSERVATION_DIM], td["observation"][0].numpy())
    g = torch.Generator().manual_seed(0)
    for _ in range(25):
        action = torch.rand(1, 12, generator=g) * 2 - 1
        obs, *_ = gym_env.step(action[0].numpy())
        td["action"] = action
        td = batched.step(td)["next"]
        np.testing.assert_array_equal(obs[:OBSERVATION_DIM], td["observation"][0].numpy())


def test_gym_env_episode_ends_by_truncation_at_episode_steps():
    env = gymnasium.make(ENV_ID, config=QuadrupedConfig(episode_steps=20))
    env.reset(seed=0)
    for _ in range(20):
        *_, terminated, truncated, _ = env.step(np.zeros(12, dtype=np.float32))
        assert not terminated
    assert truncated


def test_gym_env_refuses_nan_actions():
    env = gymnasium.make(ENV_ID).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(np.full(12, np.nan, dtype=np.float32))


def test_torchrls_gym_wrapper_builds_the_registered_env_with_a_config():
    """TorchRL's ``GymEnv(ENV_ID, ...)`` (what benchmarks/env_throughput.py's ParallelEnv row runs):
    it passes ``frameskip``, which the env refuses in Python's own words so that TorchRL retries
    without it; the config reaches the env."""
    from torchrl.envs import GymEnv

    from mol_torchrl.envs import QuadrupedConfig

    env = GymEnv(ENV_ID, config=QuadrupedConfig(episode_steps=5))
    assert env._env.unwrapped.config.episode_steps == 5
    rollout = env.rollout(8, break_when_any_done=False)
    assert rollout["next", "observation"].shape == (8, OBSERVATION_DIM + 3)
    assert rollout["next", "truncated"][4].item()  # the 5th step ends the episode
