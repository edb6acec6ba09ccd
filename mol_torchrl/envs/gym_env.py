"""Single-env gymnasium access to the same task: ``gymnasium.make("mol_torchrl/Quadruped-v0")``.

The physics is :class:`~mol_torchrl.envs.physics.cpu.QuadrupedSim` with one simulation, and the task
is the TorchRL env's own objects: the command space and command sources of
:mod:`mol_torchrl.task`, and its tracking reward (``TrackingRewardConfig``: kind, fall penalty),
so that the gymnasium env and ``TransformedEnv(QuadrupedEnv(1), VelocityCommand(...))`` give the
same observations, rewards and terminations for the same actions (``tests/test_gym.py``). The
observation is the 45 proprioceptive features (and the height scan, on a terrain that asks for
it) followed by the episode's command; ``info`` holds every reward term.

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
from mol_torchrl.envs.physics import COLUMNS, QuadrupedSim
from mol_torchrl.envs.quadruped import OBSERVATION_DIM, observation_layout
from mol_torchrl.envs.robots import Robot, load_robot, resolve
from mol_torchrl.envs.scenarios import Scenario, get_scenario
from mol_torchrl.envs.terrain import generate_terrain
from mol_torchrl.registration import ENV_ID  # noqa: F401  (registered when mol_torchrl is imported)
from mol_torchrl.task.command_space import CommandSpace
from mol_torchrl.task.commands import CommandSource, UniformCommands
from mol_torchrl.task.tracking_reward import TrackingRewardConfig, reward_terms


class QuadrupedGymEnv(gymnasium.Env):
    """One quadruped following a velocity command, drawn at each reset from a command source.

    Args:
        scenario: as for :class:`~mol_torchrl.envs.QuadrupedEnv`.

    Keyword Args:
        robot, config: as for :class:`~mol_torchrl.envs.QuadrupedEnv` (the same signature; the
            config's robustness options are the batched env's only). On a terrain
            (``config.terrain``), made at construction from ``TerrainConfig.seed`` (else seed 0: the
            env has no seed before its first reset), ``reset(options={"terrain": (type, d)})``
            asks for a tile, else one is drawn; ``info["terrain"]`` is the tile.
        source: the commands of the episodes (default: uniform over ``space``, seeded by
            ``reset(seed=...)`` like the reset noise); ``reset(options={"command": c})`` sets one.
        space: the command space (default +-1 per dimension).
        reward: the tracking reward (default: ``VelocityCommand``'s for ``space``).
        render_mode: ``"rgb_array"`` or None.
        **legacy: the deprecated keywords of ``QuadrupedEnv`` (``control_period=...``), which warn.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        scenario: str | Scenario = "nominal",
        *,
        robot: str | Path | Robot = "quadruped",
        config: QuadrupedConfig | None = None,
        source: CommandSource | None = None,
        space: CommandSpace | None = None,
        reward: TrackingRewardConfig | None = None,
        render_mode: str | None = None,
        **legacy,
    ):
        self.scenario = get_scenario(scenario)
        self.robot, self.config = resolve(robot, config, "QuadrupedGymEnv", legacy)
        terrain = self.config.terrain
        self.terrain = None if terrain is None else generate_terrain(terrain, 0)
        self.model = load_robot(self.robot, self.scenario, self.config, terrain=self.terrain)
        self.observation_dim = sum(size for _, size in observation_layout(terrain))
        r = self.robot
        self.sim = QuadrupedSim(self.model, 1, self.scenario, self.config, nthread=1)
        self.space = space or CommandSpace()
        self.source = source
        self.reward_config = reward or TrackingRewardConfig(
            command_scale=tuple(self.space.half_range.tolist()),
            nominal_height=r.nominal_height or self.model.nominal_height)
        self.metadata = {**self.metadata, "render_fps": round(1 / self.config.control_period)}
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (self.observation_dim + self.space.dim,),
                                                      np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (12,), np.float32)
        self.render_mode = render_mode
        self._renderer = None
        self._commands = source or UniformCommands(self.space)
        self.command = np.zeros(self.space.dim, dtype=np.float32)

    def _obs(self, block: np.ndarray) -> np.ndarray:
        scan = self.sim.height_scan()
        parts = (block[0, :OBSERVATION_DIM], self.command) if scan is None else (block[0, :OBSERVATION_DIM], scan[0],
                                                                                 self.command)
        return np.concatenate(parts).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:  # one seed for the reset noise and, unless a source was given, the commands
            self.sim.set_seed(seed)
            if self.source is None:
                self._commands = UniformCommands(self.space, seed=seed)
        tiles = None
        if self.terrain is not None and options is not None and "terrain" in options:
            tiles = np.asarray(options["terrain"], dtype=np.float64).reshape(1, 2)
        self.sim.reset(None, tiles)
        if options is not None and "command" in options:
            command = self.space.validate(np.asarray(options["command"], dtype=np.float32).reshape(1, -1))
        else:
            command = self.space.validate(self._commands(1))
        self.command = np.asarray(command, dtype=np.float32).reshape(-1)
        info = {"command": self.command.copy()}
        if self.terrain is not None:
            info["terrain"] = self.sim.tiles[0].copy()
        return self._obs(self.sim.features_block()), info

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


