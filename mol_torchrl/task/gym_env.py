"""Deprecated: the gymnasium env lives in :mod:`mol_torchrl.envs.gym_env` (since 0.2)."""

import warnings

from mol_torchrl.envs.gym_env import QuadrupedGymEnv  # noqa: F401

warnings.warn("mol_torchrl.task.gym_env is deprecated: import QuadrupedGymEnv from mol_torchrl.envs "
              "(mol_torchrl.envs.gym_env).", DeprecationWarning, stacklevel=2)
