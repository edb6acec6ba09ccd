"""Quadruped envs: the batched TorchRL env, its scenarios, the model and gymnasium registration."""

from mol_torchrl.envs.model import JOINT_NAMES, LEGS, QuadrupedModel, load_quadruped
from mol_torchrl.envs.quadruped import BACKENDS, OBSERVATION_DIM, OBSERVATION_LAYOUT, QuadrupedEnv
from mol_torchrl.envs.scenarios import SCENARIOS, Scenario, get_scenario
from mol_torchrl.envs.simulator import QuadrupedSim

__all__ = [
    "BACKENDS",
    "JOINT_NAMES",
    "LEGS",
    "OBSERVATION_DIM",
    "OBSERVATION_LAYOUT",
    "QuadrupedEnv",
    "QuadrupedModel",
    "QuadrupedSim",
    "SCENARIOS",
    "Scenario",
    "get_scenario",
    "load_quadruped",
]

from mol_torchrl.envs.gym_env import ENV_ID, QuadrupedGymEnv, register_envs  # noqa: E402

register_envs()
__all__ += ["ENV_ID", "QuadrupedGymEnv", "register_envs"]
