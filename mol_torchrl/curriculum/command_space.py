"""Deprecated (0.1's layout): the command space lives in :mod:`mol_torchrl.task.command_space`."""

import warnings

from mol_torchrl.task.command_space import NAMES, CommandSpace  # noqa: F401

warnings.warn("mol_torchrl.curriculum.command_space is deprecated: import CommandSpace from mol_torchrl.task.",
              DeprecationWarning, stacklevel=2)
