"""The task: the command space, the command transform (commands as tensordict state, drawn from a
command source at reset) and the tracking reward; on a terrain, the task space (command and tile)
and the terrain transform (the tile of each env, chosen at reset as the command is)."""

from mol_torchrl.task.command_space import CommandSpace
from mol_torchrl.task.commands import CommandSource, FixedCommands, UniformCommands
from mol_torchrl.task.task_space import TaskSpace
from mol_torchrl.task.terrain_task import TerrainTask, terrain_task_of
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
    "CommandSource",
    "CommandSpace",
    "FixedCommands",
    "TaskSpace",
    "TerrainTask",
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
    "terrain_task_of",
    "velocity_command_of",
]


def __getattr__(name: str):
    if name == "QuadrupedGymEnv":  # moved in 0.2
        import warnings

        from mol_torchrl.envs.gym_env import QuadrupedGymEnv

        warnings.warn("mol_torchrl.task.QuadrupedGymEnv is deprecated: import it from mol_torchrl.envs.",
                      DeprecationWarning, stacklevel=2)
        return QuadrupedGymEnv
    raise AttributeError(f"module 'mol_torchrl.task' has no attribute {name!r}")
