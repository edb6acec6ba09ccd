"""Quadruped envs: the batched TorchRL env over one simulator contract (CPU and warp backends), its
configuration, scenarios and model. (The gymnasium env, which adds the task, is in mol_torchrl.task.)"""

from mol_torchrl.envs.config import QuadrupedConfig, Robustness, substeps_for
from mol_torchrl.envs.fast_reset import FastResetEnv
from mol_torchrl.envs.model import JOINT_NAMES, LEGS, QuadrupedModel, load_quadruped
from mol_torchrl.envs.physics import QuadrupedSim, Simulator, make_simulator
from mol_torchrl.envs.quadruped import BACKENDS, OBSERVATION_DIM, OBSERVATION_LAYOUT, QuadrupedEnv
from mol_torchrl.envs.robots import ROBOTS, Robot, get_robot
from mol_torchrl.envs.scenarios import SCENARIOS, Scenario, get_scenario

__all__ = [
    "BACKENDS",
    "FastResetEnv",
    "JOINT_NAMES",
    "LEGS",
    "OBSERVATION_DIM",
    "OBSERVATION_LAYOUT",
    "QuadrupedConfig",
    "QuadrupedEnv",
    "QuadrupedModel",
    "QuadrupedSim",
    "Robustness",
    "ROBOTS",
    "Robot",
    "Simulator",
    "SCENARIOS",
    "Scenario",
    "get_robot",
    "get_scenario",
    "load_quadruped",
    "make_simulator",
    "substeps_for",
]
