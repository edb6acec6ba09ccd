"""The VelocityCommand transform: specs (single, batched, ParallelEnv), command life cycle,
reward and episode statistics."""

from functools import partial

import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.envs import ParallelEnv, RewardSum, StepCounter, TransformedEnv
from torchrl.envs.utils import check_env_specs

from mol_torchrl.envs import QuadrupedConfig, QuadrupedEnv
from mol_torchrl.task import (
    REWARD_TERMS,
    CommandSpace,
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


@pytest.mark.parallel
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


def test_through_a_collector_a_fallen_env_restarts_with_its_sources_command():
    """Robots flail and fall inside a real Collector. With fixed commands (a curriculum's
    population) every env keeps its own for the whole batch, falls included; with uniform ones a
    fallen env draws a new command and the others keep theirs. Each batch starts from the source."""
    flail = lambda td: td.set("action", torch.ones(*td.batch_size, 12))  # noqa: E731
    fixed = torch.tensor([[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5], [-0.5, 0.0, 0.0]])
    for source in (FixedCommands(fixed), UniformCommands(seed=0)):
        env = TransformedEnv(QuadrupedEnv(4, seed=0), VelocityCommand(source))
        collector = Collector(env, flail, frames_per_batch=4 * 60, total_frames=4 * 120, reset_at_each_iter=True)
        batches = [b.clone() for b in collector]
        collector.shutdown()
        for batch in batches:  # [4, 60]
            fell = batch["next", "done"].squeeze(-1)
            assert fell.any(), "flailing robots should fall"
            assert torch.equal(batch["next", "command"], batch["command"])  # constant within a step
            changed = (batch["command"][:, 1:] != batch["command"][:, :-1]).any(-1)
            if isinstance(source, FixedCommands):
                assert not changed.any() and torch.equal(batch["command"][:, 0], fixed)
            else:  # a command changes exactly where the env's episode ended the step before
                assert torch.equal(changed, fell[:, :-1]) and changed.any()
        if isinstance(source, UniformCommands):
            assert not torch.equal(batches[0]["command"][:, 0], batches[1]["command"][:, 0])


def test_a_reset_takes_the_commands_it_carries_else_the_sources():
    env = make_env(3)
    drawn = env.reset()["command"]
    assert torch.equal(drawn, UniformCommands(seed=0)(3))  # the source's first draw
    given = torch.tensor([[0.5, 0.0, 0.0], [0.0, -0.5, 0.0], [0.0, 0.0, 1.0]])
    td = env.reset(TensorDict(command=given, batch_size=[3]))
    assert torch.equal(td["command"], given)  # state at reset, TorchRL's way
    rollout = env.rollout(5, auto_reset=False, tensordict=td)
    assert torch.equal(rollout["next", "command"], given.unsqueeze(1).expand(3, 5, 3))
    # a partial reset inside a rollout (TorchRL strips the state): the reset envs take the source's
    td = td.set("_reset", torch.tensor([[True], [False], [True]]))
    after = env.reset(td, select_reset_only=True)["command"]
    assert torch.equal(after[1], given[1]) and not torch.equal(after[[0, 2]], given[[0, 2]])
    # a new source, for the next resets (what the curriculum's collector does each generation)
    env.transform.set_source(FixedCommands(torch.zeros(3, 3)))
    assert torch.equal(env.reset()["command"], torch.zeros(3, 3))


def test_commands_are_validated_wherever_they_come_from():
    env = make_env(2)
    for bad, message in [([[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]], "outside the command space"),
                         ([[float("nan"), 0.0, 0.0], [0.0, 0.0, 0.0]], "NaN")]:
        with pytest.raises(ValueError, match=message):
            env.reset(TensorDict(command=torch.tensor(bad), batch_size=[2]))
        with pytest.raises(ValueError, match=message):  # fixed commands: checked once, when set
            env.transform.set_source(FixedCommands(torch.tensor(bad)))
        env.transform.set_source(lambda n, bad=bad: torch.tensor(bad))  # any other source: at every draw
        with pytest.raises(ValueError, match=message):
            env.reset()
    with pytest.raises(ValueError, match="3 fixed commands cannot cover 2 envs"):
        TransformedEnv(QuadrupedEnv(2), VelocityCommand(FixedCommands(torch.zeros(3, 3)))).reset()
    with pytest.raises(TypeError, match="expected a command source"):
        VelocityCommand("uniform")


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
        QuadrupedEnv(3, seed=0, config=QuadrupedConfig(episode_steps=25)),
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
