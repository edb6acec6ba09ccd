"""The task: the command space, the command transform (commands as tensordict state, drawn from a
command source at reset) and the tracking reward."""

from mol_torchrl.task.command_space import CommandSpace
from mol_torchrl.task.commands import CommandSource, FixedCommands, UniformCommands
from mol_torchrl.task.gym_env import QuadrupedGymEnv  # noqa: E402  (after the task objects it uses)
from mol_torchrl.task.tracking_reward import (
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
from mol_torchrl.task.velocity_command import VelocityCommand, batch_reward_terms, velocity_command_of

__all__ = [
    "PENALTIES",
    "REWARD_TERMS",
    "QuadrupedGymEnv",
    "CommandSource",
    "CommandSpace",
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
    "velocity_command_of",
]
