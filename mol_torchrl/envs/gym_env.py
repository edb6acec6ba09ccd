"""Single-env gymnasium access to the same model and physics: ``gymnasium.make("mol_torchrl/Quadruped-v0")``.

Each episode draws a velocity command uniformly from the command box; the observation is the
45 proprioceptive features followed by that command, and the reward is the paper's tracking
reward (``mol_torchrl.transforms.tracking_reward``). Physics is :class:`QuadrupedSim` with one
simulation, exactly as in :class:`~mol_torchrl.envs.QuadrupedEnv`.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import torch

from mol_torchrl.envs.model import load_quadruped
from mol_torchrl.envs.quadruped import OBSERVATION_DIM
from mol_torchrl.envs.scenarios import Scenario, get_scenario
from mol_torchrl.envs.simulator import COLUMNS, QuadrupedSim, substeps_for
from mol_torchrl.transforms.tracking_reward import TrackingRewardConfig, reward_terms

ENV_ID = "mol_torchrl/Quadruped-v0"


class QuadrupedGymEnv(gymnasium.Env):
    """One quadruped with a uniformly drawn velocity command per episode."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        scenario: str | Scenario = "nominal",
        *,
        model_path: str | Path | None = None,
        control_period: float = 0.02,
        timestep: float = 0.005,
        episode_steps: int = 400,
        action_scale: float = 0.5,
        reset_noise: float = 0.05,
        command_scale: tuple[float, float, float] = (1.0, 1.0, 1.0),
        render_mode: str | None = None,
    ):
        self.scenario = get_scenario(scenario)
        substeps = substeps_for(control_period, timestep)
        self.model = load_quadruped(model_path, scenario=self.scenario, timestep=timestep)
        self.sim = QuadrupedSim(
            self.model, 1, scenario=self.scenario, substeps=substeps, action_scale=action_scale,
            reset_noise=reset_noise, nthread=1,
        )
        self.episode_steps = episode_steps
        self.reward_config = TrackingRewardConfig(command_scale=tuple(command_scale))
        self._command_scale = np.asarray(command_scale, dtype=np.float32)
        self.metadata = {**self.metadata, "render_fps": round(1 / control_period)}
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (OBSERVATION_DIM + 3,), np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (12,), np.float32)
        self.render_mode = render_mode
        self._renderer = None
        self._steps = 0
        self.command = np.zeros(3, dtype=np.float32)

    def _obs(self, block: np.ndarray) -> np.ndarray:
        return np.concatenate((block[0, :OBSERVATION_DIM], self.command)).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.sim.reset(rng=self.np_random)
        if options is not None and "command" in options:
            self.command = np.asarray(options["command"], dtype=np.float32).reshape(3)
        else:
            self.command = self.np_random.uniform(-self._command_scale, self._command_scale).astype(np.float32)
        self._steps = 0
        return self._obs(self.sim.features_block()), {"command": self.command.copy()}

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(1, 12)
        if not np.isfinite(action).all():
            raise ValueError(f"action holds NaN or inf: {action[0].tolist()}; expected finite values in [-1, 1].")
        unstable = bool(self.sim.step(action)[0])
        self._steps += 1
        block = self.sim.features_block()
        f = {name: torch.from_numpy(block[:, cols]) for name, cols in COLUMNS.items()}
        terms = reward_terms(
            torch.from_numpy(self.command[None]), f["velocity"], f["up"], f["base_height"], f["joint_vel"],
            self.reward_config,
        )
        terminated = bool(self.sim.fallen(block)[0]) and not unstable
        truncated = self._steps >= self.episode_steps or unstable
        info = {name: float(value) for name, value in terms.items()}
        info["unstable"] = unstable
        return self._obs(block), float(terms["reward"]), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        import mujoco

        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model.mj, 240, 320)
        data = self.sim.batch.get_data(0)
        mujoco.mj_forward(self.model.mj, data)
        self._renderer.update_scene(data)
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def register_envs() -> None:
    """Register ``mol_torchrl/Quadruped-v0`` with gymnasium (idempotent)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="mol_torchrl.envs.gym_env:QuadrupedGymEnv", max_episode_steps=None)
