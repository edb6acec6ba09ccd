"""Deprecated (0.1's layout): :mod:`mol_torchrl.task.velocity_command` and :mod:`mol_torchrl.task.commands`."""

import warnings

from mol_torchrl.task.commands import FixedCommands, UniformCommands  # noqa: F401
from mol_torchrl.task.velocity_command import VelocityCommand, batch_reward_terms  # noqa: F401

warnings.warn("mol_torchrl.transforms.velocity_command is deprecated: import from mol_torchrl.task "
              "(mol_torchrl.task.velocity_command, mol_torchrl.task.commands).", DeprecationWarning, stacklevel=2)
