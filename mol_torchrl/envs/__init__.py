"""Quadruped envs: the batched TorchRL env over one simulator contract (CPU and warp backends), its
configuration, scenarios, robots, model and terrain, and the single gymnasium env over the same
physics and task (``QuadrupedGymEnv``, imported on first use: it is the one env module that needs
the task's objects, and ``import mol_torchrl.envs`` stays free of them)."""

from mol_torchrl.envs.config import QuadrupedConfig, Robustness, substeps_for
from mol_torchrl.envs.fast_reset import FastResetEnv
from mol_torchrl.envs.model import JOINT_NAMES, LEGS, QuadrupedModel, load_quadruped
from mol_torchrl.envs.physics import QuadrupedSim, Simulator, make_simulator
from mol_torchrl.envs.quadruped import BACKENDS, OBSERVATION_DIM, OBSERVATION_LAYOUT, QuadrupedEnv, observation_layout
from mol_torchrl.envs.robots import ROBOTS, Robot, get_robot, resolve
from mol_torchrl.envs.scenarios import SCENARIOS, Scenario, get_scenario
from mol_torchrl.envs.terrain import TERRAIN_TYPES, Terrain, TerrainConfig, generate_terrain

__all__ = [
    "BACKENDS",
    "FastResetEnv",
    "JOINT_NAMES",
    "LEGS",
    "OBSERVATION_DIM",
    "OBSERVATION_LAYOUT",
    "QuadrupedConfig",
    "QuadrupedEnv",
    "QuadrupedGymEnv",
    "QuadrupedModel",
    "QuadrupedSim",
    "Robustness",
    "ROBOTS",
    "Robot",
    "Simulator",
    "SCENARIOS",
    "Scenario",
    "TERRAIN_TYPES",
    "Terrain",
    "TerrainConfig",
    "generate_terrain",
    "get_robot",
    "get_scenario",
    "load_quadruped",
    "make_simulator",
    "observation_layout",
    "resolve",
    "substeps_for",
]


def __getattr__(name: str):
    if name == "QuadrupedGymEnv":
        from mol_torchrl.envs.gym_env import QuadrupedGymEnv

        return QuadrupedGymEnv
    raise AttributeError(f"module 'mol_torchrl.envs' has no attribute {name!r}")
