"""Deprecated (0.1's layout): the task's transform and reward live in :mod:`mol_torchrl.task`."""

import warnings

from mol_torchrl.task import (  # noqa: F401
    PENALTIES,
    REWARD_TERMS,
    FixedCommands,
    TrackingRewardConfig,
    UniformCommands,
    VelocityCommand,
    batch_reward_terms,
    kernel_term,
    negative_terms,
    normalized_reward,
    penalties,
    positive_reward,
    positive_terms,
    reward_terms,
    tracking_reward,
)

warnings.warn("mol_torchrl.transforms is deprecated: import from mol_torchrl.task (its velocity_command and "
              "tracking_reward modules).", DeprecationWarning, stacklevel=2)
