"""The space of tasks on a terrain: a velocity command and the tile it is walked on.

A task is ``(vx, vy, wz, terrain_type, difficulty)``: the command space's box with two more
dimensions, so that every curriculum's operators (uniform sampling, crossover, Gaussian mutation
relative to the half range, reflection into the bounds) work on the [n, 5] decision vectors as
they do on [n, 3] commands:

- ``terrain_type`` is continuous in ``[0, len(types) - 1]``; the env rounds it to a column
  (``round(type)``: :meth:`~mol_torchrl.envs.terrain.Terrain.tiles_of`), so that a mutation
  moves a task to a neighbouring column as it moves a command to a neighbouring speed;
- ``difficulty`` is continuous in ``[0, 1]``; the env takes the row nearest it (row ``r`` of
  ``rows`` has difficulty ``r / (rows - 1)``).

A population over this space holds ``command`` [n, 3] and ``terrain`` [n, 2] (type, difficulty)
side by side (:meth:`TaskSpace.split`, :meth:`TaskSpace.join`): what reads commands (the command
transform, metrics, the viewer) reads ``command`` as on flat ground, and
:class:`~mol_torchrl.task.TerrainTask` hands ``terrain`` to the env at each reset.

Examples:
    >>> import torch
    >>> from mol_torchrl.task import TaskSpace
    >>> space = TaskSpace(rows=10)
    >>> space.names, space.population_keys
    (('vx', 'vy', 'wz', 'terrain_type', 'difficulty'), ('command', 'terrain'))
    >>> parts = space.split(torch.tensor([[0.5, 0.0, 0.0, 3.5, 0.25]]))
    >>> parts["command"].tolist(), parts["terrain"].tolist()
    ([[0.5, 0.0, 0.0]], [[3.5, 0.25]])
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

from mol_torchrl.envs.terrain import TERRAIN_TYPES, TerrainConfig
from mol_torchrl.task.command_space import CommandSpace

TERRAIN_NAMES = ("terrain_type", "difficulty")


class TaskSpace(CommandSpace):
    """A command space extended by a terrain tile: ``(*command, terrain_type, difficulty)``.

    Args:
        command: the velocity-command part (default: ``CommandSpace()``, +-1 per dimension).
        types: the terrain's columns, in order (``TerrainConfig.types``); at least two (with one,
            use flat-ground tasks and ``TerrainConfig`` alone).
        rows: the terrain's difficulty levels (``TerrainConfig.rows``), for the baselines that
            draw whole tiles.
    """

    population_keys = ("command", "terrain")

    def __init__(self, command: CommandSpace | None = None, types: Sequence[str] = TERRAIN_TYPES, rows: int = 10):
        command = command or CommandSpace()
        types = tuple(types)
        if len(types) < 2:
            raise ValueError(f"types={types!r}: a task space needs at least two terrain types (its type "
                             "dimension spans [0, types - 1]).")
        if isinstance(rows, bool) or not isinstance(rows, int) or rows < 2:
            raise ValueError(f"rows={rows!r}: expected an integer >= 2 (difficulty levels 0 to 1).")
        super().__init__(low=(*command.low.tolist(), 0.0, 0.0), high=(*command.high.tolist(), len(types) - 1.0, 1.0),
                         names=(*command.names, *TERRAIN_NAMES))
        self._command, self.types, self.rows = command, types, rows

    @classmethod
    def of_terrain(cls, terrain: TerrainConfig, command: CommandSpace | None = None) -> TaskSpace:
        """The tasks of a terrain: its types and rows."""
        return cls(command, terrain.types, terrain.rows)

    @property
    def command(self) -> CommandSpace:
        return self._command

    @property
    def num_types(self) -> int:
        return len(self.types)

    def split(self, vectors: torch.Tensor) -> dict[str, torch.Tensor]:
        """Tasks [n, d + 2] as ``command`` [n, d] and ``terrain`` [n, 2] (views)."""
        d = self._command.dim
        return {"command": vectors[..., :d], "terrain": vectors[..., d:]}

    def join(self, population) -> torch.Tensor:
        """The tasks [n, d + 2] of a population: ``command`` and ``terrain`` side by side."""
        return torch.cat((population.get("command"), population.get("terrain")), dim=-1)

    def tile_difficulty(self, row) -> torch.Tensor:
        """The difficulty of row ``row`` (a tensor of rows)."""
        return torch.as_tensor(row, dtype=torch.float32) / (self.rows - 1)

    def __repr__(self) -> str:
        return f"TaskSpace(command={self._command!r}, types={self.types}, rows={self.rows})"
