"""Single-env gymnasium access to the same task: ``gymnasium.make("mol_torchrl/Quadruped-v0")``.

The physics is :class:`~mol_torchrl.envs.physics.cpu.QuadrupedSim` with one simulation, and the task
is the TorchRL env's own objects: the command space and command sources of
:mod:`mol_torchrl.task`, and its tracking reward (``TrackingRewardConfig``: kind, fall penalty),
so that the gymnasium env and ``TransformedEnv(QuadrupedEnv(1), VelocityCommand(...))`` give the
same observations, rewards and terminations for the same actions (``tests/test_gym.py``). The
observation is the 45 proprioceptive features followed by the episode's command; ``info`` holds
every reward term.

Examples:
    >>> import gymnasium
    >>> import mol_torchrl
    >>> env = gymnasium.make("mol_torchrl/Quadruped-v0", scenario="back")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["command"].shape
    ((48,), (3,))
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> sorted(k for k in info if k != "unstable")[:3]
    ['angle', 'fall', 'height']
"""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np

from mol_torchrl.envs.config import QuadrupedConfig
from mol_torchrl.envs.model import load_quadruped
from mol_torchrl.envs.physics import COLUMNS, QuadrupedSim
from mol_torchrl.envs.quadruped import OBSERVATION_DIM
from mol_torchrl.envs.robots import Robot, robot_and_config
from mol_torchrl.envs.scenarios import Scenario, get_scenario
from mol_torchrl.registration import ENV_ID  # noqa: F401  (registered when mol_torchrl is imported)
from mol_torchrl.task.command_space import CommandSpace
from mol_torchrl.task.commands import CommandSource, UniformCommands
from mol_torchrl.task.tracking_reward import TrackingRewardConfig, reward_terms


class QuadrupedGymEnv(gymnasium.Env):
    """One quadruped following a velocity command, drawn at each reset from a command source.

    Args:
        scenario: as for :class:`~mol_torchrl.envs.QuadrupedEnv`.

    Keyword Args:
        source: the commands of the episodes (default: uniform over ``space``, seeded by
            ``reset(seed=...)`` like the reset noise); ``reset(options={"command": c})`` sets one.
        space: the command space (default +-1 per dimension).
        reward: the tracking reward (default: ``VelocityCommand``'s for ``space``).
        model_path, control_period, timestep, episode_steps, action_scale, reset_noise,
            fall_tilt_degrees, fall_height: as for ``QuadrupedEnv``.
        render_mode: ``"rgb_array"`` or None.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        scenario: str | Scenario = "nominal",
        *,
        source: CommandSource | None = None,
        space: CommandSpace | None = None,
        reward: TrackingRewardConfig | None = None,
        robot: str | Path | Robot = "quadruped",
        model_path: str | Path | None = None,
        control_period: float = QuadrupedConfig.control_period,
        timestep: float = QuadrupedConfig.timestep,
        episode_steps: int = QuadrupedConfig.episode_steps,
        action_scale: float | None = None,
        reset_noise: float = QuadrupedConfig.reset_noise,
        fall_tilt_degrees: float = QuadrupedConfig.fall_tilt_degrees,
        fall_height: float | None = None,
        render_mode: str | None = None,
    ):
        self.scenario = get_scenario(scenario)
        self.robot, self.config = robot_and_config(
            robot, model_path, control_period=control_period, timestep=timestep, episode_steps=episode_steps,
            action_scale=action_scale, reset_noise=reset_noise, fall_tilt_degrees=fall_tilt_degrees,
            fall_height=fall_height)
        r = self.robot
        self.model = load_quadruped(r.model_path, scenario=self.scenario, timestep=timestep, joint_names=r.joint_names,
                                    actuator_names=r.actuator_names, foot_geoms=r.foot_geoms, keyframe=r.keyframe,
                                    servo_gains=r.servo_gains)
        self.sim = QuadrupedSim(self.model, 1, self.scenario, self.config, nthread=1)
        self.space = space or CommandSpace()
        self.source = source
        self.reward_config = reward or TrackingRewardConfig(
            command_scale=tuple(self.space.half_range.tolist()),
            nominal_height=r.nominal_height or self.model.nominal_height)
        self.metadata = {**self.metadata, "render_fps": round(1 / control_period)}
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (OBSERVATION_DIM + self.space.dim,), np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (12,), np.float32)
        self.render_mode = render_mode
        self._renderer = None
        self._commands = source or UniformCommands(self.space)
        self.command = np.zeros(self.space.dim, dtype=np.float32)

    def _obs(self, block: np.ndarray) -> np.ndarray:
        return np.concatenate((block[0, :OBSERVATION_DIM], self.command)).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:  # one seed for the reset noise and, unless a source was given, the commands
            self.sim.set_seed(seed)
            if self.source is None:
                self._commands = UniformCommands(self.space, seed=seed)
        self.sim.reset()
        if options is not None and "command" in options:
            command = self.space.validate(np.asarray(options["command"], dtype=np.float32).reshape(1, -1))
        else:
            command = self.space.validate(self._commands(1))
        self.command = np.asarray(command, dtype=np.float32).reshape(-1)
        return self._obs(self.sim.features_block()), {"command": self.command.copy()}

    def step(self, action):
        action = np.asarray(action, dtype=np.float32).reshape(1, 12)
        if not np.isfinite(action).all():
            raise ValueError(f"action holds NaN or inf: {action[0].tolist()}; expected finite values in [-1, 1].")
        unstable = self.sim.step(action)
        block = self.sim.features_block()
        terminated, truncated = self.sim.episode_end(block, unstable, self.config.episode_steps)
        f = {name: block[:, cols] for name, cols in COLUMNS.items()}
        terms = reward_terms(self.command[None], f["velocity"], f["up"], f["base_height"], f["joint_vel"],
                             self.reward_config, fell=terminated[:, None])
        info = {name: float(value.reshape(-1)[0]) for name, value in terms.items()}
        info["unstable"] = bool(unstable[0])
        return self._obs(block), float(terms["reward"].reshape(-1)[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        import mujoco

        from mol_torchrl.envs.render import offscreen_renderer  # headless: EGL whatever MuJoCo picked

        if self._renderer is None:
            self._renderer = offscreen_renderer(self.model.mj, 240, 320)
        data = self.sim.batch.get_data(0)
        mujoco.mj_forward(self.model.mj, data)
        self._renderer.update_scene(data)
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


