"""TorchRL transforms: the velocity-command task and the paper's tracking reward."""

from mol_torchrl.transforms.tracking_reward import (
    TrackingRewardConfig,
    negative_terms,
    normalized_reward,
    positive_terms,
    tracking_reward,
)
from mol_torchrl.transforms.velocity_command import (
    EPISODE_STATS,
    REWARD_TERMS,
    FixedCommands,
    UniformCommands,
    VelocityCommand,
)

__all__ = [
    "EPISODE_STATS",
    "REWARD_TERMS",
    "FixedCommands",
    "TrackingRewardConfig",
    "UniformCommands",
    "VelocityCommand",
    "negative_terms",
    "normalized_reward",
    "positive_terms",
    "tracking_reward",
]
