"""The paper's metrics: mean distance (eq. 3), quadrant mean density (eq. 4), and evaluation of a
deterministic policy on a set of commands."""

from __future__ import annotations

import torch
from tensordict import TensorDict
from torchrl.envs import EnvBase, ExplorationType, TransformedEnv, set_exploration_type

from mol_torchrl.curriculum.command_space import CommandSpace
from mol_torchrl.transforms.tracking_reward import positive_reward
from mol_torchrl.transforms.velocity_command import VelocityCommand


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


def _velocity_command(env: EnvBase) -> VelocityCommand:
    if isinstance(env, TransformedEnv):
        transforms = env.transform if hasattr(env.transform, "__iter__") else [env.transform]
        for t in transforms:
            if isinstance(t, VelocityCommand):
                return t
    raise ValueError("evaluate needs a TransformedEnv holding a VelocityCommand transform.")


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
    transform = _velocity_command(env)
    commands = transform.space.validate(torch.as_tensor(commands, dtype=torch.float32))
    num_envs = env.batch_size.numel()
    steps = max_steps or env.base_env.episode_steps
    saved = (transform.commands, transform.resample)
    transform.resample = "never"  # each env keeps its command, across falls too
    results = []
    try:
        for start in range(0, commands.shape[0], num_envs):
            chunk = commands[start : start + num_envs]
            padded = torch.cat((chunk, chunk[-1:].expand(num_envs - chunk.shape[0], -1)))
            transform.set_commands(padded.reshape(*env.batch_size, -1))
            with set_exploration_type(ExplorationType.DETERMINISTIC):
                rollout = env.rollout(steps, policy, break_when_any_done=False).reshape(num_envs, steps)
            nxt = rollout["next"]
            done = nxt["done"].float()
            alive = (done.cumsum(1) - done) == 0  # no episode ended before this step
            k = chunk.shape[0]
            results.append(
                TensorDict(
                    command=chunk,
                    velocity=((nxt["velocity"] * alive).sum(1) / steps)[:k].cpu(),
                    positive=((positive_reward(rollout["command"], nxt["velocity"], transform.reward_config) * alive)
                              .sum(1) / steps)[:k].cpu(),
                    fell=(nxt["terminated"] & alive).any(1)[:k].cpu(),
                    batch_size=[k],
                )
            )
    finally:
        transform.commands, transform.resample = saved
    out = torch.cat(results)
    out["distance"] = (out["velocity"] - out["command"]).norm(dim=-1)
    return out
