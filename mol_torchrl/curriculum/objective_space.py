"""The objective space of Algorithm 1: achieved velocities projected onto a hypersphere whose
inscribed regular simplex's d + 1 vertices are the objectives.

For a command c with achieved mean velocity v and positive reward r (the tracking terms):
  p = normalize(v) to [-1, 1] with the command bounds, then L2-normalised onto the unit sphere;
  objective i = (1 - min(angle(p, o_i), max_a) / max_a) * r,
with o_i the simplex vertices and max_a = arccos(-1/d) the angle between two of them. A point on a
vertex scores r there and 0 on every other vertex; the score ignores |p|. A velocity exactly at
the box's center has no direction: its angle to every vertex is taken as pi/2.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from mol_torchrl.task.command_space import CommandSpace


def simplex_vertices(dim: int) -> torch.Tensor:
    """The ``dim + 1`` vertices [dim + 1, dim] (float64) of a regular simplex inscribed in the unit sphere of R^dim."""
    if dim < 1:
        raise ValueError(f"dim={dim}: expected at least 1.")
    # the standard basis of R^(dim+1) is a regular simplex; centre it and express it in an
    # orthonormal basis of the hyperplane it spans
    centred = torch.eye(dim + 1, dtype=torch.float64) - 1.0 / (dim + 1)
    basis = torch.linalg.svd(centred).Vh[:dim]  # [dim, dim+1], rows span the hyperplane
    vertices = centred @ basis.T
    return vertices / vertices.norm(dim=-1, keepdim=True)


class ObjectiveSpace:
    """Algorithm 1's multi-objective fitness, batched.

    Args:
        dim: dimension of the command space (3 gives 4 objectives).
        space: the command space whose bounds normalise velocities (default +-1 per dimension).

    Examples:
        >>> import torch
        >>> from mol_torchrl.curriculum import ObjectiveSpace
        >>> objectives = ObjectiveSpace(3)
        >>> on_vertex = objectives.vertices[:1].float()            # an achieved velocity along vertex 0
        >>> objectives.fitness(on_vertex, torch.tensor([2.0])).round(decimals=3)
        tensor([[2., 0., 0., 0.]])
    """

    def __init__(self, dim: int = 3, space: CommandSpace | None = None):
        names = tuple(f"c{k}" for k in range(dim))
        self.space = space or CommandSpace(low=(-1.0,) * dim, high=(1.0,) * dim, names=names)
        if self.space.dim != dim:
            raise ValueError(f"dim={dim} but the command space has {self.space.dim} dimensions.")
        self.dim = dim
        self.vertices = simplex_vertices(dim)
        self.max_angle = math.acos(-1.0 / dim) if dim > 1 else math.pi

    @property
    def num_objectives(self) -> int:
        return self.dim + 1

    def project(self, velocity: torch.Tensor) -> torch.Tensor:
        """Achieved velocities [..., dim] -> points on the unit sphere (zero where undefined)."""
        p = self.space.normalize(velocity.double())
        norm = p.norm(dim=-1, keepdim=True)
        return torch.where(norm > 1e-8, p / norm.clamp_min(1e-8), torch.zeros_like(p))

    def angles(self, velocity: torch.Tensor) -> torch.Tensor:
        """Angle [..., dim + 1] between each projected velocity and each vertex."""
        p = self.project(velocity)  # float64: arccos is ill-conditioned near a vertex
        cos = (p @ self.vertices.to(p.device, p.dtype).T).clamp(-1.0, 1.0)
        return torch.arccos(cos).float()  # a zero p gives cos 0: pi/2 to every vertex

    def fitness(self, velocity: torch.Tensor, positive_reward: torch.Tensor) -> torch.Tensor:
        """Objectives [..., dim + 1] (to maximise) from achieved velocities and positive rewards [...] or [..., 1]."""
        reward = positive_reward.float()
        if reward.shape == velocity.shape[:-1]:
            reward = reward.unsqueeze(-1)
        closeness = 1.0 - self.angles(velocity).clamp(max=self.max_angle) / self.max_angle
        return closeness * reward

    def __call__(self, td: TensorDictBase, velocity_key="velocity", reward_key="positive", out_key="objectives"):
        """Write ``out_key`` = fitness(td[velocity_key], td[reward_key]) into ``td`` and return it."""
        td.set(out_key, self.fitness(td.get(velocity_key), td.get(reward_key)))
        return td
