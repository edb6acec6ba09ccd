"""CommandSpace: bounds, validation, sampling, octants."""

import pytest
import torch

from mol_torchrl.task import CommandSpace


def test_defaults_and_sampling():
    space = CommandSpace()
    assert space.dim == 3 and space.names == ("vx", "vy", "wz")
    s = space.sample(1000, generator=torch.Generator().manual_seed(0))
    assert s.shape == (1000, 3) and (s.abs() <= 1).all() and s.min() < -0.95 and s.max() > 0.95
    seeded = lambda: space.sample(5, torch.Generator().manual_seed(3))  # noqa: E731
    assert torch.equal(seeded(), seeded())


def test_octants():
    space = CommandSpace()
    c = torch.tensor([[-0.5, -0.5, -0.5], [0.5, -0.5, -0.5], [-0.5, 0.5, -0.5], [0.5, 0.5, 0.5], [0.0, 0.0, 0.0]])
    assert space.octant(c).tolist() == [0, 1, 2, 7, 7]
    assert space.num_octants == 8


def test_normalize_and_clip():
    space = CommandSpace(low=(0.0, -2.0, -1.0), high=(2.0, 2.0, 1.0))
    assert torch.allclose(space.normalize(torch.tensor([1.0, 2.0, -1.0])), torch.tensor([0.0, 1.0, -1.0]))
    assert torch.equal(space.clip(torch.tensor([3.0, -3.0, 0.5])), torch.tensor([2.0, -2.0, 0.5]))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(low=(1.0, -1.0, -1.0), high=(-1.0, 1.0, 1.0)), "'vx': low=1.0 must be below high=-1.0"),
        (dict(low=(-1.0, 0.5, -1.0), high=(1.0, 0.5, 1.0)), "'vy': low=0.5 must be below high=0.5"),
        (dict(low=(-1.0, -1.0), high=(1.0, 1.0, 1.0)), "one entry per dimension"),
        (dict(low=(-float("inf"), -1.0, -1.0)), "must be finite"),
    ],
)
def test_bad_bounds(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CommandSpace(**kwargs)


def test_validate():
    space = CommandSpace()
    ok = torch.zeros(4, 3)
    assert space.validate(ok) is ok
    with pytest.raises(ValueError, match=r"shape \(4, 2\); expected \(\.\.\., 3\)"):
        space.validate(torch.zeros(4, 2))
    with pytest.raises(ValueError, match="NaN or inf"):
        space.validate(torch.tensor([[0.0, float("nan"), 0.0]]))
    with pytest.raises(ValueError, match="outside the command space"):
        space.validate(torch.tensor([[0.0, 1.5, 0.0]]))
    with pytest.raises(ValueError, match="n=0"):
        space.sample(0)
