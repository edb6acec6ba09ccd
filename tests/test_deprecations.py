"""Every public name that moved still imports from its old place, with a DeprecationWarning naming
the new one (CHANGELOG.md: the deprecation policy), and is the very object of the new place."""

import importlib
import sys

import pytest

MOVED_MODULES = [  # old module, a name it held, the new module of that name
    ("mol_torchrl.transforms", "VelocityCommand", "mol_torchrl.task"),
    ("mol_torchrl.transforms", "TrackingRewardConfig", "mol_torchrl.task"),
    ("mol_torchrl.transforms", "UniformCommands", "mol_torchrl.task"),
    ("mol_torchrl.transforms.velocity_command", "FixedCommands", "mol_torchrl.task"),
    ("mol_torchrl.transforms.tracking_reward", "reward_terms", "mol_torchrl.task"),
    ("mol_torchrl.curriculum.collector", "CurriculumCollector", "mol_torchrl.collectors"),
    ("mol_torchrl.curriculum.collector", "rollout_fitness", "mol_torchrl.collectors"),
    ("mol_torchrl.curriculum.command_space", "CommandSpace", "mol_torchrl.task"),
    ("mol_torchrl.task.gym_env", "QuadrupedGymEnv", "mol_torchrl.envs"),
    ("mol_torchrl.envs.simulator", "QuadrupedSim", "mol_torchrl.envs.physics"),
    ("mol_torchrl.analysis", "report", "mol_torchrl.reporting.comparison"),
]
NAMED = {"mol_torchrl.reporting.comparison": "mol_torchrl.reporting"}  # the warning names the package
MOVED_NAMES = [  # a package, a name it no longer holds itself, the new module
    ("mol_torchrl.curriculum", "CommandSpace", "mol_torchrl.task"),
    ("mol_torchrl.task", "QuadrupedGymEnv", "mol_torchrl.envs"),
]


@pytest.mark.parametrize("old, name, new", MOVED_MODULES, ids=[f"{o}.{n}" for o, n, _ in MOVED_MODULES])
def test_a_moved_module_still_imports_and_warns(old, name, new):
    sys.modules.pop(old, None)  # its warning is at import
    with pytest.warns(DeprecationWarning, match=NAMED.get(new, new).replace(".", r"\.")):
        module = importlib.import_module(old)
    assert getattr(module, name) is getattr(importlib.import_module(new), name)


@pytest.mark.parametrize("package, name, new", MOVED_NAMES, ids=[f"{p}.{n}" for p, n, _ in MOVED_NAMES])
def test_a_moved_name_still_imports_and_warns(package, name, new):
    with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
        value = getattr(importlib.import_module(package), name)
    assert value is getattr(importlib.import_module(new), name)
    with pytest.raises(AttributeError, match="has no attribute 'nothing'"):
        importlib.import_module(package).nothing  # noqa: B018
