"""The physics backends behind :class:`~mol_torchrl.envs.QuadrupedEnv` and the gymnasium env:
the contract (:mod:`.base`), MuJoCo's ``mujoco.batch`` on the CPU (:mod:`.cpu`) and mujoco-warp
(:mod:`.warp`, imported only when asked for: it needs the warp extra)."""

from __future__ import annotations

import torch

from mol_torchrl.envs.config import QuadrupedConfig
from mol_torchrl.envs.model import QuadrupedModel
from mol_torchrl.envs.physics.base import COLUMNS, FEATURES, Simulator
from mol_torchrl.envs.physics.cpu import QuadrupedSim, available_cores
from mol_torchrl.envs.scenarios import Scenario

BACKENDS = ("cpu", "warp")


def make_simulator(backend: str, model: QuadrupedModel, num_envs: int, scenario: Scenario, config: QuadrupedConfig,
                   *, device: torch.device, seed: int | None = None, nthread: int = 0) -> Simulator:
    """The simulator of ``backend``: ``"cpu"`` (MuJoCo's ``mujoco.batch``) or ``"warp"`` (mujoco-warp on ``device``)."""
    if backend == "warp":
        from mol_torchrl.envs.physics.warp import WarpQuadrupedSim  # needs the warp extra

        return WarpQuadrupedSim(model, num_envs, scenario, config, device=device, seed=seed)
    if backend == "cpu":
        return QuadrupedSim(model, num_envs, scenario, config, nthread=nthread, seed=seed)
    raise ValueError(f"backend={backend!r}; expected one of {BACKENDS}.")


__all__ = ["BACKENDS", "COLUMNS", "FEATURES", "QuadrupedSim", "Simulator", "available_cores", "make_simulator"]
