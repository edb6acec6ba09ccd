"""The paper's metrics: mean distance (eq. 3), quadrant mean density (eq. 4), and evaluation of a
deterministic policy on a set of commands (on a terrain, of tasks: commands on tiles).

The test sets: the paper's 5x5x5 grid of 125 commands; on a terrain, the 3x3x3 grid of 27
commands on three difficulty levels (``TERRAIN_LEVELS``: 1/3, 2/3, 1; difficulty 0 is flat
ground, which the 125-grid measures) of each terrain type (27 x 3 x 5 = 405 tasks with the
default five types, the final evaluation), and the cheaper set of the training curve, the 27
commands on the middle level of each type (135 tasks).

Examples:
    >>> import torch
    >>> from mol_torchrl.metrics import command_grid, mean_distance, quadrant_density
    >>> grid = command_grid()
    >>> round(float(mean_distance(grid, torch.zeros_like(grid))), 3)  # standing still on the 125-grid
    1.18
    >>> float(quadrant_density(torch.full((40, 3), 0.3)))             # every command in one octant
    0.125
"""

from __future__ import annotations

import torch
from tensordict import TensorDict
from torchrl.envs import ExplorationType, TransformedEnv, set_exploration_type

from mol_torchrl.task.command_space import CommandSpace
from mol_torchrl.task.tracking_reward import positive_reward
from mol_torchrl.task.velocity_command import velocity_command_of


def mean_distance(expected: torch.Tensor, achieved: torch.Tensor) -> torch.Tensor:
    """Eq. (3): the mean L2 distance between expected commands and achieved mean velocities [n, d]."""
    if expected.shape != achieved.shape or expected.ndim != 2:
        raise ValueError(f"expected {tuple(expected.shape)} and achieved {tuple(achieved.shape)}: need equal [n, d].")
    return (achieved - expected).norm(dim=-1).mean()


def quadrant_density(commands: torch.Tensor, space: CommandSpace | None = None) -> torch.Tensor:
    """Eq. (4): how evenly ``commands`` [n, d] fill the 2^d octants of the command space.

    1 when every octant holds at least n / 2^d commands, 1 / 2^d when all lie in one octant.
    """
    space = space or CommandSpace()
    if commands.ndim != 2 or commands.shape[0] == 0:
        raise ValueError(f"commands have shape {tuple(commands.shape)}; expected a non-empty [n, {space.dim}].")
    expected = commands.shape[0] / space.num_octants
    counts = torch.bincount(space.octant(commands), minlength=space.num_octants).float()
    return (counts.clamp(max=expected) / expected).mean()


def command_grid(space: CommandSpace | None = None, points_per_dim: int = 5) -> torch.Tensor:
    """The paper's test set: the regular 5x5x5 grid of 125 commands spanning the bounds."""
    return (space or CommandSpace()).grid(points_per_dim)


TERRAIN_LEVELS = (1 / 3, 2 / 3, 1.0)  # the difficulties of the terrain test set (exact rows of the default 10)


def terrain_tasks(num_types: int, space: CommandSpace | None = None, levels=TERRAIN_LEVELS,
                  points_per_dim: int = 3) -> TensorDict:
    """The terrain test set [k]: ``command`` [k, 3], the ``points_per_dim``^3 grid, on each of
    ``levels`` (difficulties) of each type, ``terrain`` [k, 2] (type index, difficulty); type-major,
    then level, then command (k = 27 x 3 x 5 = 405 by default)."""
    commands = command_grid(space, points_per_dim)
    tiles = torch.tensor([[t, d] for t in range(num_types) for d in levels], dtype=torch.float32)
    return TensorDict(command=commands.repeat(len(tiles), 1), terrain=tiles.repeat_interleave(len(commands), 0),
                      batch_size=[len(tiles) * len(commands)])


def training_terrain_tasks(num_types: int, space: CommandSpace | None = None) -> TensorDict:
    """The training curve's terrain set: the 27 commands on the middle level of each type."""
    return terrain_tasks(num_types, space, levels=TERRAIN_LEVELS[1:2])


def distance_by_tile(results: TensorDict) -> list[dict]:
    """The mean distance and the falls of an :func:`evaluate` on tasks, per tile walked on
    (``terrain``: type index, difficulty), in the order tiles first appear."""
    tiles = results["terrain"]
    out = []
    for tile in torch.unique_consecutive(tiles, dim=0):
        rows = (tiles == tile).all(-1)
        out.append({"type_index": int(tile[0]), "difficulty": round(float(tile[1]), 4),
                    "mean_distance": float(results["distance"][rows].mean()), "falls": int(results["fell"][rows].sum()),
                    "tasks": int(rows.sum())})
    return out


@torch.no_grad()
def evaluate(policy, env: TransformedEnv, commands: torch.Tensor, max_steps: int | None = None,
             terrain: torch.Tensor | None = None) -> TensorDict:
    """Run the deterministic ``policy`` for one episode per command, ``env.batch_size`` at a time.

    Each env holds its command for the whole episode; given ``terrain`` [n, 2] (an env on a
    terrain), each walks on its command's tile (type index, difficulty), and the result holds the
    tile it was placed on (``terrain``). An episode that ends early (a fall) counts
    zero velocity for its remaining steps: the mean velocity is the sum over the steps it was alive
    divided by the episode length, so falling never looks like tracking.

    Returns a TensorDict [n] with ``command``, ``velocity`` (the achieved mean), ``distance``,
    ``positive`` (mean positive reward per step), ``fell``, ``unstable`` (the episode ended by an
    unstable simulation, reset: its remaining steps count zero velocity, as a fall's), and
    ``mean_distance`` is the mean of ``distance`` (eq. 3).
    """
    task = velocity_command_of(env)
    commands = task.space.validate(torch.as_tensor(commands, dtype=torch.float32))
    tiles = None if terrain is None else torch.as_tensor(terrain, dtype=torch.float32).reshape(-1, 2)
    if tiles is not None and tiles.shape[0] != commands.shape[0]:
        raise ValueError(f"{tiles.shape[0]} tiles for {commands.shape[0]} commands: expected one tile a command.")
    num_envs = env.batch_size.numel()
    steps = max_steps or env.base_env.episode_steps
    results = []
    for start in range(0, commands.shape[0], num_envs):
        chunk = commands[start : start + num_envs]
        padded = torch.cat((chunk, chunk[-1:].expand(num_envs - chunk.shape[0], -1)))
        # the commands as reset state; after a fall an env may get another, but only the steps
        # before its first end count
        reset = TensorDict(command=padded.reshape(*env.batch_size, -1), batch_size=env.batch_size)
        if tiles is not None:  # the tiles as reset state too (after a fall, where the steps no longer count, any)
            chunk_tiles = tiles[start : start + num_envs]
            chunk_tiles = torch.cat((chunk_tiles, chunk_tiles[-1:].expand(num_envs - chunk_tiles.shape[0], -1)))
            reset.set("terrain", chunk_tiles.reshape(*env.batch_size, 2))
        td = env.reset(reset)
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            rollout = env.rollout(steps, policy, break_when_any_done=False, auto_reset=False, tensordict=td)
        rollout = rollout.reshape(num_envs, steps)
        nxt = rollout["next"]
        done = nxt["done"].float()
        alive = (done.cumsum(1) - done) == 0  # no episode ended before this step
        positive = positive_reward(rollout["command"], nxt["velocity"], task.reward_config)
        k = chunk.shape[0]
        results.append(
            TensorDict(
                command=chunk,
                velocity=((nxt["velocity"] * alive).sum(1) / steps)[:k].cpu(),
                positive=((positive * alive).sum(1) / steps)[:k].cpu(),
                fell=(nxt["terminated"] & alive).any(1)[:k].cpu(),
                unstable=(nxt.get("unstable", torch.zeros_like(nxt["terminated"])) & alive).any(1)[:k].cpu(),
                **({} if tiles is None else {"terrain": rollout["terrain"][:, 0][:k].cpu()}),
                batch_size=[k],
            )
        )
    out = torch.cat(results)
    out["distance"] = (out["velocity"] - out["command"]).norm(dim=-1)
    return out
