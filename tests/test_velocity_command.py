"""The VelocityCommand transform: specs (single, batched, ParallelEnv), command life cycle,
reward and episode statistics."""

from functools import partial

import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.envs import ParallelEnv, RewardSum, StepCounter, TransformedEnv
from torchrl.envs.utils import check_env_specs

from mol_torchrl.curriculum import CommandSpace
from mol_torchrl.envs import QuadrupedEnv
from mol_torchrl.transforms import (
    REWARD_TERMS,
    FixedCommands,
    TrackingRewardConfig,
    UniformCommands,
    VelocityCommand,
    batch_reward_terms,
    reward_terms,
)


def make_env(num_envs=4, seed=0, **kwargs):
    return TransformedEnv(QuadrupedEnv(num_envs, seed=seed), VelocityCommand(UniformCommands(seed=seed), **kwargs))


@pytest.mark.parametrize("num_envs", [1, 8])
def test_check_env_specs(num_envs):
    check_env_specs(make_env(num_envs))


def test_check_env_specs_inside_a_parallel_env_and_commands_through_the_state():
    # spawn: a fork of a process whose OpenMP pool exists (PPO ran in this process) can hang in the child
    penv = ParallelEnv(2, [partial(make_env, 3, 0), partial(make_env, 3, 1)], mp_start_method="spawn")
    try:
        check_env_specs(penv)
        commands = torch.tensor([[0.5, 0.0, 0.0], [-0.5, 0.2, 0.1]]).unsqueeze(1).expand(2, 3, 3)
        td = penv.reset(TensorDict(command=commands, batch_size=[2, 3]))
        assert torch.equal(td["command"], commands)
        rollout = penv.rollout(5, auto_reset=False, tensordict=td)
        assert torch.equal(rollout["next", "command"], commands.unsqueeze(2).expand(2, 3, 5, 3))
    finally:
        penv.close()


def test_command_is_in_the_observation_and_the_state_specs():
    env = make_env(2)
    assert "command" in env.observation_spec.keys()
    assert "command" in env.state_spec.keys()
    spec = env.observation_spec["command"]
    assert torch.equal(spec.space.low, torch.full((2, 3), -1.0))
    assert torch.equal(spec.space.high, torch.full((2, 3), 1.0))


def test_one_command_per_env_for_a_whole_rollout_and_a_fallen_env_keeps_it():
    """Through a real Collector: robots flail and fall, restart, and keep their command."""
    env = make_env(4, resample="full_reset")
    flail = lambda td: td.set("action", torch.ones(*td.batch_size, 12))  # noqa: E731
    collector = Collector(env, flail, frames_per_batch=4 * 60, total_frames=4 * 120, reset_at_each_iter=True)
    batches = [b.clone() for b in collector]
    collector.shutdown()
    first, second = batches
    assert first["next", "terminated"].any(), "flailing robots should fall"
    for batch in batches:  # [4, 60]: each env's command constant over the batch, resets included
        assert torch.equal(batch["command"], batch["command"][:, :1].expand_as(batch["command"]))
        assert torch.equal(batch["next", "command"], batch["command"])
    # a new batch (full reset) drew new commands
    assert not torch.equal(first["command"][:, 0], second["command"][:, 0])


def test_resample_modes():
    never = make_env(3, resample="never")
    a = never.reset()["command"].clone()
    assert torch.equal(never.reset()["command"], a)  # full resets keep them
    never.transform.set_commands(torch.zeros(3, 3))
    assert torch.equal(never.reset()["command"], torch.zeros(3, 3))

    episode = make_env(3, resample="episode")
    td = episode.reset()
    c0 = td["command"].clone()
    td = td.set("_reset", torch.tensor([[True], [False], [False]]))
    c1 = episode.reset(td)["command"]
    assert not torch.equal(c1[0], c0[0]) and torch.equal(c1[1:], c0[1:])

    with pytest.raises(ValueError, match="resample='sometimes'"):
        make_env(1, resample="sometimes")


def test_set_commands_is_validated():
    env = make_env(2)
    env.reset()
    with pytest.raises(ValueError, match="outside the command space"):
        env.transform.set_commands(torch.tensor([[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="NaN"):
        env.transform.set_commands(torch.tensor([[float("nan"), 0.0, 0.0], [0.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match=r"shape \(3, 3\); expected \(2, 3\)"):
        env.transform.set_commands(torch.zeros(3, 3))
    with pytest.raises(ValueError, match="3 fixed commands cannot cover 2 envs"):
        TransformedEnv(QuadrupedEnv(2), VelocityCommand(FixedCommands(torch.zeros(3, 3)))).reset()


def test_reward_is_the_tracking_reward_of_command_and_state():
    env = make_env(4)
    torch.manual_seed(0)
    rollout = env.rollout(20)
    nxt = rollout["next"]
    terms = reward_terms(nxt["command"], nxt["velocity"], nxt["up"], nxt["base_height"], nxt["joint_vel"],
                         env.transform.reward_config, fell=nxt["terminated"])
    assert torch.allclose(nxt["reward"], terms["reward"], atol=1e-6)  # paid in numpy, recomputed in torch
    batch_terms = batch_reward_terms(rollout, env.transform.reward_config)  # the recipe's one pass per rollout
    for name in (*REWARD_TERMS, "reward"):
        assert torch.equal(batch_terms[name], terms[name]), name
    assert "reward_terms" not in rollout["next"].keys()  # not carried per step


def test_episode_statistics_compose_with_torchrl_transforms():
    """Episode return and length: TorchRL's RewardSum and StepCounter on top of the task."""
    env = TransformedEnv(
        QuadrupedEnv(3, seed=0, episode_steps=25),
        VelocityCommand(FixedCommands(torch.tensor([[0.5, 0, 0], [0, 0, 0], [0, 0, 0.5]]))),
    )
    env.append_transform(RewardSum())
    env.append_transform(StepCounter())
    check_env_specs(env)
    stand = lambda td: td.set("action", torch.zeros(*td.batch_size, 12))  # noqa: E731
    rollout = env.rollout(25, stand, break_when_any_done=False)
    nxt = rollout["next"]
    last = nxt[:, -1]
    assert last["done"].all() and torch.equal(last["step_count"], torch.full((3, 1), 25))
    assert torch.allclose(last["episode_reward"], nxt["reward"].sum(1), atol=1e-5)


def test_custom_command_space():
    space = CommandSpace(low=(-2.0, -0.5, -1.0), high=(2.0, 0.5, 1.0))
    env = TransformedEnv(QuadrupedEnv(16, seed=0), VelocityCommand(UniformCommands(space, seed=0), space))
    check_env_specs(env)
    c = env.reset()["command"]
    assert (c[:, 0].abs() <= 2).all() and (c[:, 1].abs() <= 0.5).all() and c[:, 0].abs().max() > 1.0
    assert env.transform.reward_config.command_scale == (2.0, 0.5, 1.0)


def test_fall_penalty_lands_on_the_steps_that_end_in_a_fall():
    env = TransformedEnv(
        QuadrupedEnv(4, seed=0),
        VelocityCommand(UniformCommands(seed=0), reward=TrackingRewardConfig(kind="exp_kernel", fall_penalty=5.0)),
    )
    flail = lambda td: td.set("action", torch.ones(*td.batch_size, 12))  # noqa: E731
    nxt = env.rollout(80, flail, break_when_any_done=False)["next"]
    fell = nxt["terminated"]
    assert fell.any(), "flailing robots should fall"
    terms = reward_terms(nxt["command"], nxt["velocity"], nxt["up"], nxt["base_height"], nxt["joint_vel"],
                         env.transform.reward_config, fell=fell)
    assert torch.equal(terms["fall"], -5.0 * fell.float())
    assert (nxt["reward"][fell] < 0).all() and (nxt["reward"][~fell] >= 0).all()
