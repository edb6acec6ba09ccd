"""The paper's metrics and the evaluation of a policy on a command set."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import step_mdp

from mol_torchrl.envs import QuadrupedConfig, QuadrupedEnv
from mol_torchrl.metrics import command_grid, evaluate, mean_distance, quadrant_density
from mol_torchrl.task import CommandSpace, VelocityCommand


def test_quadrant_density_extremes():
    space = CommandSpace()
    centres = torch.tensor([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)])
    assert float(quadrant_density(centres.repeat(5, 1), space)) == pytest.approx(1.0)
    assert float(quadrant_density(torch.full((40, 3), 0.3), space)) == pytest.approx(1 / 8)
    # half the octants filled twice as much: each filled octant is capped at its share
    half = centres[:4].repeat(10, 1)
    assert float(quadrant_density(half, space)) == pytest.approx(0.5)


def test_mean_distance_by_hand():
    expected = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    achieved = torch.tensor([[0.0, 0.0, 0.0], [0.0, 3.0, 4.0]])
    assert float(mean_distance(expected, achieved)) == pytest.approx((1.0 + 5.0) / 2)
    with pytest.raises(ValueError, match="need equal"):
        mean_distance(expected, achieved[:1])


def test_grid_holds_125_distinct_commands_spanning_the_bounds():
    grid = command_grid()
    assert grid.shape == (125, 3)
    assert torch.unique(grid, dim=0).shape[0] == 125
    assert torch.equal(grid.min(0).values, torch.full((3,), -1.0))
    assert torch.equal(grid.max(0).values, torch.full((3,), 1.0))
    assert torch.equal(torch.unique(grid[:, 0]), torch.tensor([-1.0, -0.5, 0.0, 0.5, 1.0]))


def test_standing_policy_on_the_grid_gives_the_standing_still_distance():
    """125 commands in two chunks of 64 envs (the last padded), 2 s episodes (tests/test_env.py
    checks that the standing pose stays up for a whole 8 s one)."""
    env = TransformedEnv(QuadrupedEnv(64, config=QuadrupedConfig(episode_steps=100), seed=0), VelocityCommand())
    stand = lambda td: td.set("action", torch.zeros(*td.batch_size, 12))  # noqa: E731
    grid = command_grid()
    result = evaluate(stand, env, grid)
    assert result.shape == (125,)
    assert torch.equal(result["command"], grid)
    assert not result["fell"].any()
    assert result["velocity"].abs().max() < 0.02  # it stands still
    # so its mean distance is the grid's mean norm, about 1.18
    assert float(result["distance"].mean()) == pytest.approx(float(grid.norm(dim=-1).mean()), abs=0.01)


def test_evaluate_counts_zero_velocity_after_a_fall():
    """The documented rule: an episode that ends early adds its velocities up to and including the
    falling step, and nothing after, divided by the full episode length. The expected value comes
    from a step-by-step rollout of our own on a twin env (same seed, same commands)."""
    steps, commands = 40, torch.tensor([[0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])

    def flail_or_stand(td):  # env 0 flails (full actions: it falls), env 1 stands still (it does not)
        action = torch.zeros(*td.batch_size, 12)
        action[0] = 1.0
        return td.set("action", action)

    config = QuadrupedConfig(episode_steps=steps)
    make = lambda: TransformedEnv(QuadrupedEnv(2, config=config, seed=0), VelocityCommand())  # noqa: E731
    result = evaluate(flail_or_stand, make(), commands)

    twin = make()
    td = twin.reset(TensorDict(command=commands.clone(), batch_size=[2]))
    velocity, done, terminated = [], [], []
    for _ in range(steps):  # no reset after a fall, as evaluate's rollout
        td = twin.step(flail_or_stand(td))
        velocity.append(td["next", "velocity"].clone())
        done.append(td["next", "done"].reshape(2).clone())
        terminated.append(td["next", "terminated"].reshape(2).clone())
        td = step_mdp(td)
    velocity, done, terminated = torch.stack(velocity, 1), torch.stack(done, 1), torch.stack(terminated, 1)
    fall = int(done[0].nonzero()[0])  # the first step env 0's episode ended at: a fall, well before the end
    assert terminated[0, fall] and fall < steps - 1
    assert not terminated[1].any() and done[1].nonzero().flatten().tolist() == [steps - 1]  # env 1: truncated
    expected = torch.stack([velocity[0, : fall + 1].sum(0) / steps, velocity[1].sum(0) / steps])
    # the steps after the fall moved the robot: counting them would give another mean
    assert velocity[0, fall + 1 :].sum(0).abs().max() > 1e-3

    assert result["fell"].reshape(-1).tolist() == [True, False]
    torch.testing.assert_close(result["velocity"], expected, atol=1e-5, rtol=0)
    torch.testing.assert_close(result["distance"], (expected - commands).norm(dim=-1), atol=1e-5, rtol=0)
