"""The uniform-terrain baseline (``terrain-uniform``): Random's commands on tiles drawn uniformly.

Each generation, every command is uniform over the command space (as the Random baseline draws
it) and every tile uniform over the terrain's tiles: a type index uniform over the columns, a
row uniform over the difficulty levels, so that each (type, level) is drawn equally often (a
uniform draw over the task space's continuous box would give the end columns and rows, which
take only half a unit of it, half the share). legged_gym without its terrain curriculum
(``legged_gym/envs/base/legged_robot.py``, ``_get_env_origins`` with ``terrain.curriculum`` off)
draws each env's level uniformly over the rows once and keeps its type column; here every
generation draws both anew, as Random draws commands. Like Random, it keeps an archive of every
task told, from which NSGA-II survival picks ``population()``.
"""

from __future__ import annotations

import torch

from mol_torchrl.curriculum.objective_space import objective_space_for
from mol_torchrl.curriculum.uniform import RandomCurriculum
from mol_torchrl.task.task_space import TaskSpace


def check_task_space(space, name: str) -> TaskSpace:
    """``space`` if it is a :class:`TaskSpace` (a terrain baseline draws tiles); refused otherwise."""
    if not isinstance(space, TaskSpace):
        raise ValueError(f"{name} draws terrain tiles: it needs a TaskSpace (a terrain's tasks), not {space!r}.")
    return space


class TerrainUniformCurriculum(RandomCurriculum):
    """Uniform commands on uniform tiles; ``population()`` is NSGA-II survival over all tasks told.

    Args:
        space: the task space (:class:`~mol_torchrl.task.TaskSpace`).
        population_size, num_objectives, seed, device: see :class:`~mol_torchrl.curriculum.Curriculum`
            (``num_objectives`` default: the terrain objective space's, the command's dimension + 2).

    Examples:
        >>> from mol_torchrl.curriculum import TerrainUniformCurriculum
        >>> from mol_torchrl.task import TaskSpace
        >>> population = TerrainUniformCurriculum(TaskSpace(rows=3), population_size=4, seed=0).ask()
        >>> population["command"].shape, population["terrain"].shape
        (torch.Size([4, 3]), torch.Size([4, 2]))
    """

    def __init__(self, space: TaskSpace, population_size: int = 50, *, num_objectives: int | None = None, **kwargs):
        space = check_task_space(space, "terrain-uniform")
        num_objectives = num_objectives or objective_space_for(space).num_objectives
        super().__init__(space, population_size, num_objectives=num_objectives, **kwargs)

    def _ask(self) -> torch.Tensor:
        n, space = self.population_size, self.space
        commands = space.command.sample(n, generator=self.generator)
        types = torch.randint(space.num_types, (n,), generator=self.generator)
        rows = torch.randint(space.rows, (n,), generator=self.generator)
        return torch.cat((commands, types[:, None].float(), space.tile_difficulty(rows)[:, None]), dim=1)
