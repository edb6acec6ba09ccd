"""gymnasium registration of ``mol_torchrl/Quadruped-v0`` (lazy: the env module loads at ``make``)."""

from __future__ import annotations

import gymnasium

ENV_ID = "mol_torchrl/Quadruped-v0"


def register_envs() -> None:
    """Register ``mol_torchrl/Quadruped-v0`` with gymnasium (idempotent)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="mol_torchrl.envs.gym_env:QuadrupedGymEnv", max_episode_steps=None)
