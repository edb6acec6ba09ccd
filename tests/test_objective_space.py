"""Algorithm 1's objective space for d = 2, 3, 4."""

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from mol_torchrl.curriculum import ObjectiveSpace, simplex_vertices
from mol_torchrl.task import CommandSpace


@pytest.mark.parametrize("d", [2, 3, 4])
def test_simplex_vertices_are_unit_and_equiangular(d):
    o = simplex_vertices(d).float()
    assert o.shape == (d + 1, d)
    assert torch.allclose(o.norm(dim=-1), torch.ones(d + 1), atol=1e-6)
    cos = o @ o.T
    off = cos[~torch.eye(d + 1, dtype=torch.bool)]
    assert torch.allclose(off, torch.full_like(off, -1.0 / d), atol=1e-6)
    assert torch.allclose(o.sum(0), torch.zeros(d), atol=1e-6)  # centred on the origin
    assert ObjectiveSpace(d).max_angle == pytest.approx(math.acos(-1.0 / d))


@pytest.mark.parametrize("d", [2, 3, 4])
def test_a_point_on_a_vertex_scores_r_there_and_zero_elsewhere(d):
    space = ObjectiveSpace(d)
    r = torch.full((d + 1,), 0.7)
    f = space.fitness(space.vertices.float() * 0.8, r)  # velocity on each vertex's direction (bounds +-1)
    assert torch.allclose(f, 0.7 * torch.eye(d + 1), atol=1e-5)


@pytest.mark.parametrize("d", [2, 3, 4])
def test_score_does_not_depend_on_the_magnitude_of_the_point(d):
    space = ObjectiveSpace(d)
    v = torch.randn(32, d, generator=torch.Generator().manual_seed(d))
    r = torch.rand(32, generator=torch.Generator().manual_seed(1))
    for scale in (0.01, 0.5, 3.0):
        assert torch.allclose(space.fitness(v * scale, r), space.fitness(v, r), atol=1e-5)


def test_velocities_are_normalised_with_the_command_bounds():
    space = ObjectiveSpace(2, CommandSpace(low=(-2.0, -0.5), high=(2.0, 0.5), names=("vx", "vy")))
    o = space.vertices.float()
    velocity = o * torch.tensor([2.0, 0.5])  # vertex directions in command units
    assert torch.allclose(space.fitness(velocity, torch.ones(3)), torch.eye(3), atol=1e-5)


def test_zero_velocity_is_equally_far_from_every_vertex():
    space = ObjectiveSpace(3)
    f = space.fitness(torch.zeros(1, 3), torch.ones(1))
    assert torch.allclose(f, torch.full((1, 4), 1 - (math.pi / 2) / space.max_angle))


def test_tensordict_interface():
    from tensordict import TensorDict

    td = TensorDict(velocity=torch.randn(5, 3), positive=torch.rand(5, 1), batch_size=[5])
    out = ObjectiveSpace()(td)
    assert out["objectives"].shape == (5, 4)


@settings(max_examples=150, deadline=None)
@given(
    d=st.integers(2, 4),
    v=st.lists(st.floats(-5, 5), min_size=4, max_size=4),
    r=st.floats(0, 2),
)
def test_objectives_lie_between_zero_and_the_reward(d, v, r):
    space = ObjectiveSpace(d)
    f = space.fitness(torch.tensor([v[:d]]), torch.tensor([r]))
    assert f.shape == (1, d + 1)
    assert (f >= -1e-6).all() and (f <= r + 1e-5).all()
    # the nearest vertex always lies within max_a of a point, so it scores > 0
    if r > 1e-3 and torch.tensor(v[:d]).norm() > 1e-3:
        assert f.max() > 0


def test_bad_dimensions():
    with pytest.raises(ValueError, match="dim=0"):
        simplex_vertices(0)
    with pytest.raises(ValueError, match="dim=2 but the command space has 3"):
        ObjectiveSpace(2, CommandSpace())
