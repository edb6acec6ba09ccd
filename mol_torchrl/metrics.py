"""The paper's metrics: mean distance (eq. 3), quadrant mean density (eq. 4), and evaluation of a
deterministic policy on a set of commands.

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


@torch.no_grad()
def evaluate(policy, env: TransformedEnv, commands: torch.Tensor, max_steps: int | None = None) -> TensorDict:
    """Run the deterministic ``policy`` for one episode per command, ``env.batch_size`` at a time.

    Each env holds its command for the whole episode. An episode that ends early (a fall) counts
    zero velocity for its remaining steps: the mean velocity is the sum over the steps it was alive
    divided by the episode length, so falling never looks like tracking.

    Returns a TensorDict [n] with ``command``, ``velocity`` (the achieved mean), ``distance``,
    ``positive`` (mean positive reward per step), ``fell``, and ``mean_distance`` is the mean of
    ``distance`` (eq. 3).
    """
    task = velocity_command_of(env)
    commands = task.space.validate(torch.as_tensor(commands, dtype=torch.float32))
    num_envs = env.batch_size.numel()
    steps = max_steps or env.base_env.episode_steps
    results = []
    for start in range(0, commands.shape[0], num_envs):
        chunk = commands[start : start + num_envs]
        padded = torch.cat((chunk, chunk[-1:].expand(num_envs - chunk.shape[0], -1)))
        # the commands as reset state; after a fall an env may get another, but only the steps
        # before its first end count
        td = env.reset(TensorDict(command=padded.reshape(*env.batch_size, -1), batch_size=env.batch_size))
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
                batch_size=[k],
            )
        )
    out = torch.cat(results)
    out["distance"] = (out["velocity"] - out["command"]).norm(dim=-1)
    return out
