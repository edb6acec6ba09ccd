"""Command sources: where :class:`~mol_torchrl.task.VelocityCommand` takes an env's command from at
a reset that does not carry one.

A source is a callable ``source(num_envs) -> [num_envs, d]`` commands; the transform validates
them against its command space. Row ``i`` goes to env ``i`` (for the envs being reset).

Examples:
    >>> import torch
    >>> from mol_torchrl.task import CommandSpace, FixedCommands, UniformCommands
    >>> UniformCommands(CommandSpace(), seed=0)(4).shape
    torch.Size([4, 3])
    >>> FixedCommands(torch.tensor([[0.5, 0.0, 0.0], [0.0, 0.0, 1.0]]))(2)
    tensor([[0.5000, 0.0000, 0.0000],
            [0.0000, 0.0000, 1.0000]])
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from mol_torchrl.task.command_space import CommandSpace

CommandSource = Callable[[int], torch.Tensor]  # num_envs -> [num_envs, d] commands


class UniformCommands:
    """Uniform draws over a command space, from a generator of its own (seeded: reproducible)."""

    def __init__(self, space: CommandSpace | None = None, seed: int | None = None):
        self.space = space or CommandSpace()
        self.generator = torch.Generator()
        if seed is not None:
            self.generator.manual_seed(seed)

    def __call__(self, num_envs: int) -> torch.Tensor:
        return self.space.sample(num_envs, generator=self.generator)

    def state_dict(self) -> dict:
        return {"generator": self.generator.get_state()}

    def load_state_dict(self, state: dict) -> None:
        self.generator.set_state(state["generator"])


class FixedCommands:
    """The same commands at every reset, one per env: a curriculum's population, a test grid (or
    any fixed rows: :class:`~mol_torchrl.task.TerrainTask` takes a population's tiles from one)."""

    def __init__(self, commands: torch.Tensor):
        self.commands = torch.as_tensor(commands, dtype=torch.float32)
        if self.commands.ndim != 2:
            raise ValueError(f"commands have shape {tuple(self.commands.shape)}; expected [num_envs, d].")

    def __call__(self, num_envs: int) -> torch.Tensor:
        if self.commands.shape[0] != num_envs:
            raise ValueError(f"{self.commands.shape[0]} fixed commands cannot cover {num_envs} envs.")
        return self.commands.clone()
