"""TorchRL transforms: the velocity-command task and the paper's tracking reward."""

from mol_torchrl.transforms.tracking_reward import (
    PENALTIES,
    REWARD_TERMS,
    TrackingRewardConfig,
    kernel_term,
    negative_terms,
    normalized_reward,
    penalties,
    positive_reward,
    positive_terms,
    reward_terms,
    tracking_reward,
)
from mol_torchrl.transforms.velocity_command import (
    FixedCommands,
    UniformCommands,
    VelocityCommand,
    batch_reward_terms,
)

__all__ = [
    "PENALTIES",
    "REWARD_TERMS",
    "FixedCommands",
    "TrackingRewardConfig",
    "UniformCommands",
    "VelocityCommand",
    "batch_reward_terms",
    "kernel_term",
    "negative_terms",
    "normalized_reward",
    "penalties",
    "positive_reward",
    "positive_terms",
    "reward_terms",
    "tracking_reward",
]
