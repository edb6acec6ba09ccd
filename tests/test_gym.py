"""The gymnasium registration: same model and physics, one env, passes gymnasium's checker."""

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import mol_torchrl.envs  # noqa: F401  (registers the env)
from mol_torchrl.envs import ENV_ID, OBSERVATION_DIM, QuadrupedEnv


def test_gymnasium_make_and_check_env():
    env = gymnasium.make(ENV_ID)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.shape == (OBSERVATION_DIM + 3,) and obs.dtype == np.float32
    assert np.array_equal(obs[-3:], info["command"])
    obs, reward, terminated, truncated, info = env.step(np.zeros(12, dtype=np.float32))
    assert 0.0 <= reward <= 2.0 and {"angle", "magnitude", "upright", "height", "joint_velocity"} <= set(info)


def test_gym_env_shares_physics_with_the_batched_env():
    """Same action sequence, same start: the single gym env and env 0 of QuadrupedEnv agree exactly."""
    gym_env = gymnasium.make(ENV_ID, scenario="limited", reset_noise=0.0).unwrapped
    batched = QuadrupedEnv(1, "limited", reset_noise=0.0)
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
    env = gymnasium.make(ENV_ID, episode_steps=20)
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
