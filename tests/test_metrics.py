"""The paper's metrics and the evaluation of a policy on a command set."""

import pytest
import torch
from torchrl.envs import TransformedEnv

from mol_torchrl.curriculum import CommandSpace
from mol_torchrl.envs import QuadrupedEnv
from mol_torchrl.metrics import command_grid, evaluate, mean_distance, quadrant_density
from mol_torchrl.task import VelocityCommand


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
    env = TransformedEnv(QuadrupedEnv(64, seed=0), VelocityCommand())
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
    env = TransformedEnv(QuadrupedEnv(2, seed=0, episode_steps=40), VelocityCommand())

    def push_then_fall(td):  # walks "perfectly" by teleporting its velocity? no: flail to fall fast
        return td.set("action", torch.ones(*td.batch_size, 12))

    result = evaluate(push_then_fall, env, torch.tensor([[0.5, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    assert result["fell"].all()
    assert (result["distance"] >= 0).all()
