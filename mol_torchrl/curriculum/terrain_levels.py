"""legged_gym's terrain curriculum (``terrain-levels``), the "game-inspired" one of Rudin et al.
2022 ("Learning to Walk in Minutes Using Massively Parallel Deep Reinforcement Learning"), as a
baseline over tasks.

Followed from ``leggedrobotics/legged_gym``, ``legged_gym/envs/base/legged_robot.py``:

- ``_get_env_origins``: env ``i`` walks on one terrain type for good, column
  ``floor(i / (n / types))``, and starts at a level drawn uniformly in ``0 .. max_init_terrain_level``
  (its default 5; ``initial_max_level`` here, clipped to the last row);
- ``_update_terrain_curriculum``, at an env's reset: ``distance`` = how far the robot ended from
  its tile's centre; it moves up a level if ``distance > tile_size / 2``, down if
  ``distance < |c_xy| x episode length (s) x 0.5`` (it walked less than half of what its
  command asked over the episode) and it did not move up; a level below 0 stays 0, and a robot
  that passes the last level goes to a level drawn uniformly among all.
- commands: uniform over the command space, as the Random baseline draws them (legged_gym
  resamples them uniformly at each reset).

Two departures, both from the ask/tell over generations: a level moves once per generation, not
once per episode (a generation's R rollouts simulate one task per env, and a robot that falls
restarts with its task), and the distance is that of the env's last episode to end by the end of
the generation's last rollout (its fall, or its last step): what
:class:`~mol_torchrl.task.TerrainTask` measures at each reset, told as ``walked`` by the
curriculum collector. An env with no episode ended yet (``walked`` NaN) keeps its level. Like
Random, it keeps an archive of every task told, from which NSGA-II survival picks
``population()``.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.archive import CommandArchive
from mol_torchrl.curriculum.base import Curriculum, td_or_none, to_state
from mol_torchrl.curriculum.objective_space import objective_space_for
from mol_torchrl.curriculum.terrain_uniform import check_task_space
from mol_torchrl.task.task_space import TaskSpace

INITIAL_MAX_LEVEL = 5  # legged_gym's terrain.max_init_terrain_level
MOVES = ("promoted", "demoted", "passed")  # what update_levels counts


def update_levels(levels: torch.Tensor, walked: torch.Tensor, command_xy: torch.Tensor, rows: int,
                  tile_size: float, episode_seconds: float, generator: torch.Generator) -> tuple[torch.Tensor, dict]:
    """legged_gym's level update: the new levels [n] from the levels [n], each env's distance from
    its tile's centre at its episode's end ``walked`` [n] and its command's (vx, vy) ``command_xy``
    [n, 2]; and how many moved up, moved down, and passed the last level (sent to a random one).
    One draw of ``n`` random levels from ``generator`` whatever the outcome (reproducible)."""
    move_up = walked > tile_size / 2
    move_down = (walked < command_xy.norm(dim=-1) * episode_seconds * 0.5) & ~move_up
    moved = levels + move_up.long() - move_down.long()
    anywhere = torch.randint(rows, levels.shape, generator=generator)
    passed = moved >= rows
    new = torch.where(passed, anywhere, moved.clamp(min=0))
    return new, dict(zip(MOVES, (int(move_up.sum()), int(move_down.sum()), int(passed.sum()))))


class TerrainLevelsCurriculum(Curriculum):
    """legged_gym's terrain levels: a fixed type and a moving level per env; uniform commands.

    Args:
        space: the task space (:class:`~mol_torchrl.task.TaskSpace`): its types and rows.
        population_size, num_objectives, seed, device: see :class:`~mol_torchrl.curriculum.Curriculum`
            (``num_objectives`` default: the terrain objective space's, the command's dimension + 2).
        tile_size: side of a tile (m; ``TerrainConfig.tile_size``): moving up takes half of it.
        episode_seconds: an episode's length (s; episode steps x control period), for the
            distance a command asks for.
        initial_max_level: levels start uniform in ``0 .. initial_max_level`` (clipped to the last row).

    Examples:
        >>> import torch
        >>> from mol_torchrl.curriculum import TerrainLevelsCurriculum
        >>> from mol_torchrl.task import TaskSpace
        >>> c = TerrainLevelsCurriculum(TaskSpace(rows=10), population_size=10, seed=0)
        >>> c.ask()["terrain"][:, 0].tolist()  # legged_gym's columns: two envs a type
        [0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0]
        >>> bool((c.levels <= 5).all())
        True
    """

    def __init__(self, space: TaskSpace, population_size: int = 50, *, num_objectives: int | None = None,
                 tile_size: float = 8.0, episode_seconds: float = 8.0, initial_max_level: int = INITIAL_MAX_LEVEL,
                 seed: int | None = None, device: torch.device | str = "cpu"):
        space = check_task_space(space, "terrain-levels")
        num_objectives = num_objectives or objective_space_for(space).num_objectives
        super().__init__(space, population_size, num_objectives=num_objectives, seed=seed, device=device)
        for name, value in (("tile_size", tile_size), ("episode_seconds", episode_seconds)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r}: expected a finite number > 0.")
        if isinstance(initial_max_level, bool) or not isinstance(initial_max_level, int) or initial_max_level < 0:
            raise ValueError(f"initial_max_level={initial_max_level!r}: expected an integer >= 0.")
        self.tile_size, self.episode_seconds = float(tile_size), float(episode_seconds)
        n = population_size
        self.types = torch.div(torch.arange(n) * space.num_types, n, rounding_mode="floor")
        self.levels = torch.randint(min(initial_max_level, space.rows - 1) + 1, (n,), generator=self.generator)
        self.last_moves: dict[str, int] = {}
        self.archive = CommandArchive(self.device, space.population_keys)

    def _ask(self) -> torch.Tensor:
        commands = self.space.command.sample(self.population_size, generator=self.generator)
        tiles = torch.stack((self.types.float(), self.space.tile_difficulty(self.levels)), dim=1)
        return torch.cat((commands, tiles), dim=1)

    def _annotate(self, asked: TensorDict) -> None:
        asked["level"] = self.levels.to(self.device)

    def _tell(self, told: TensorDict) -> None:
        if "walked" not in told.keys():
            raise ValueError("terrain-levels' tell() needs 'walked' [n]: each env's distance from its tile's centre "
                             "at its last episode's end (the curriculum collector's, from a TerrainTask).")
        self.archive.add(told)
        self.levels, self.last_moves = update_levels(
            self.levels, told["walked"].float().cpu().reshape(-1), told["command"][:, :2].float().cpu(),
            self.space.rows, self.tile_size, self.episode_seconds, self.generator)

    def diagnostics(self) -> dict[str, float]:
        """The mean level (legged_gym's logged ``terrain_level``) and, once told, how many envs the
        last generation moved up, down, and past the last level."""
        out = {"terrain_level_mean": float(self.levels.float().mean())}
        out.update({f"terrain_{k}": float(v) for k, v in self.last_moves.items()})
        return out

    def population(self) -> TensorDict:
        return self.archive.select(self.population_size) if len(self.archive) else self.ask()

    def _state(self) -> dict:
        moves = torch.tensor([self.last_moves[k] for k in MOVES]) if self.last_moves else torch.zeros(0)
        return {"levels": self.levels.clone(), "last_moves": moves, "archive": to_state(self.archive.data)}

    def _load_state(self, state: dict) -> None:
        self.levels = state["levels"].clone()
        self.last_moves = dict(zip(MOVES, (int(v) for v in state["last_moves"])))
        self.archive.data = td_or_none(state["archive"], self.device)
