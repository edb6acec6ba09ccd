"""The objective space of Algorithm 1: achieved velocities projected onto a hypersphere whose
inscribed regular simplex's d + 1 vertices are the objectives.

For a command c with achieved mean velocity v and positive reward r (the tracking terms):
  p = normalize(v) to [-1, 1] with the command bounds, then L2-normalised onto the unit sphere;
  objective i = (1 - min(angle(p, o_i), max_a) / max_a) * r,
with o_i the simplex vertices and max_a = arccos(-1/d) the angle between two of them. A point on a
vertex scores r there and 0 on every other vertex; the score ignores |p|. A velocity exactly at
the box's center has no direction: its angle to every vertex is taken as pi/2.

On a terrain, :class:`TerrainObjectiveSpace` adds one objective, the difficulty mastered (its
docstring says how and why); :func:`objective_space_for` picks the one of a curriculum's space.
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


class TerrainObjectiveSpace(ObjectiveSpace):
    """Algorithm 1's objectives on a terrain: its d + 1 velocity objectives, and one more,
    *difficulty mastered* = ``difficulty x r``, with ``difficulty`` in [0, 1] that of the tile the
    command was walked on and ``r`` the same positive reward (in [0, 2], like the others' scale).

    Why this one: Algorithm 1's objectives say how well a command's direction was tracked; the
    extra one says on how hard a ground. Maximising it pushes the population towards harder tiles
    as far as the policy still tracks its commands there, a trade-off the Pareto fronts keep open:
    a task tracked well on flat ground and one tracked half as well on the hardest tiles are both
    non-dominated. It is continuous (a success threshold would make it flat almost everywhere),
    zero on flat ground (so a flat task scores Algorithm 1's objectives and 0), and its scale is the
    velocity objectives'. The terrain *type* enters no objective: the types are alternatives, none
    better than another; the population spreads over them by the crowding in objective space.

    Args:
        space: the task space (:class:`~mol_torchrl.task.TaskSpace`); its command part normalises
            the velocities.

    Examples:
        >>> import torch
        >>> from mol_torchrl.curriculum import TerrainObjectiveSpace
        >>> from mol_torchrl.task import TaskSpace
        >>> objectives = TerrainObjectiveSpace(TaskSpace())
        >>> on_vertex = objectives.vertices[:1].float()                 # along vertex 0, r = 2, d = 0.5
        >>> objectives.fitness(on_vertex, torch.tensor([2.0]), torch.tensor([0.5])).round(decimals=3)
        tensor([[2., 0., 0., 0., 1.]])
    """

    def __init__(self, space):
        super().__init__(space.command.dim, space.command)

    @property
    def num_objectives(self) -> int:
        return self.dim + 2

    def fitness(self, velocity: torch.Tensor, positive_reward: torch.Tensor,
                difficulty: torch.Tensor | None = None) -> torch.Tensor:
        """Objectives [..., dim + 2]: Algorithm 1's, then ``difficulty x positive_reward``
        (``difficulty`` [...] or [..., 1]; required)."""
        if difficulty is None:
            raise ValueError("TerrainObjectiveSpace.fitness needs the difficulty of each command's tile.")
        velocity_objectives = super().fitness(velocity, positive_reward)
        reward = positive_reward.float().reshape(velocity_objectives.shape[:-1])
        mastered = difficulty.float().reshape(velocity_objectives.shape[:-1]) * reward
        return torch.cat((velocity_objectives, mastered.unsqueeze(-1)), dim=-1)

    def __call__(self, td: TensorDictBase, velocity_key="velocity", reward_key="positive", out_key="objectives",
                 difficulty_key="difficulty"):
        """Write ``out_key`` = fitness(velocity, reward, difficulty) of ``td`` into it and return it."""
        td.set(out_key, self.fitness(td.get(velocity_key), td.get(reward_key), td.get(difficulty_key)))
        return td


def objective_space_for(space: CommandSpace) -> ObjectiveSpace:
    """The objective space of a curriculum's space: Algorithm 1's over a command space, and with
    the difficulty objective over a task space (:class:`TerrainObjectiveSpace`)."""
    if space.command is not space:  # a TaskSpace: a command and a tile
        return TerrainObjectiveSpace(space)
    return ObjectiveSpace(space.dim, space)
