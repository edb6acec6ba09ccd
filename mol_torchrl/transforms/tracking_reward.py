"""Deprecated (0.1's layout): :mod:`mol_torchrl.task.tracking_reward`."""

import warnings

from mol_torchrl.task.tracking_reward import *  # noqa: F403
from mol_torchrl.task.tracking_reward import TrackingRewardConfig, positive_reward, reward_terms  # noqa: F401

warnings.warn("mol_torchrl.transforms.tracking_reward is deprecated: import from mol_torchrl.task "
              "(mol_torchrl.task.tracking_reward).", DeprecationWarning, stacklevel=2)
