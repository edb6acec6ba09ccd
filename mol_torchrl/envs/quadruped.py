"""QuadrupedEnv: a natively batched TorchRL env of a 12-DoF quadruped on MuJoCo."""

from __future__ import annotations

from pathlib import Path

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Bounded, Composite, Unbounded
from torchrl.envs import EnvBase

from mol_torchrl.array_namespace import to_torch, xp
from mol_torchrl.envs.config import QuadrupedConfig
from mol_torchrl.envs.physics import BACKENDS, COLUMNS, FEATURES, make_simulator
from mol_torchrl.envs.robots import Robot, load_robot, resolve
from mol_torchrl.envs.scenarios import Scenario, get_scenario
from mol_torchrl.envs.terrain import TerrainConfig, generate_terrain

# the policy's observation on flat ground: the first features of QuadrupedSim.features_block()
OBSERVATION_LAYOUT = FEATURES[:6]
OBSERVATION_DIM = sum(size for _, size in OBSERVATION_LAYOUT)

# the output keys and their columns of the feature block: the observation, then the features
# reported under their own key, for rewards, metrics and visualisation
_KEYS = {"observation": slice(0, OBSERVATION_DIM)}
_KEYS.update({key: COLUMNS[key] for key in ("velocity", "base_height", "up", "joint_pos", "joint_vel")})
_KEYS["applied_action"] = COLUMNS["last_action"]
_FLAGS = ("unstable", "terminated", "truncated", "done")


def observation_layout(terrain: TerrainConfig | None = None) -> tuple[tuple[str, int], ...]:
    """(name, size) of the policy's observation, in order: ``OBSERVATION_LAYOUT``, then the height
    scan's points where ``terrain`` asks for it. ``env.observation_layout`` is the env's."""
    if terrain is None or not terrain.height_scan:
        return OBSERVATION_LAYOUT
    return (*OBSERVATION_LAYOUT, ("height_scan", terrain.scan_points))


class QuadrupedEnv(EnvBase):
    """A 12-DoF quadruped, ``num_envs`` simulations stepped at once, batch_size ``[num_envs]``.

    The env simulates and observes; the task (a velocity command and the tracking reward) is
    composed on top of it by a transform (:class:`~mol_torchrl.task.VelocityCommand`), so its own
    ``reward`` is 0. The physics is a :class:`~mol_torchrl.envs.physics.base.Simulator` of the chosen
    backend; the env itself has no backend-specific code.

    Args:
        num_envs: number of simulations (> 0).
        scenario: ``"nominal"``, ``"limited"``, ``"back"``, ``"run"`` or a :class:`Scenario`.

    Keyword Args:
        seed: seed of the reset noise.
        device: where the output tensors live. With ``backend="cpu"`` the physics runs on the CPU
            whatever the device; with ``backend="warp"`` it runs on this device (``"cuda"``, or
            Warp's slow ``"cpu"`` device, for tests).
        backend: ``"cpu"`` (MuJoCo's ``mujoco.batch``, default) or ``"warp"`` (mujoco-warp:
            physics, observations and flags stay on the device as torch tensors; needs the
            ``warp`` extra).
        robot: ``"quadruped"`` (ours, default), ``"go2"`` (Menagerie's Unitree Go2), an MJCF's
            path (see ``model.py`` for the naming contract) or a
            :class:`~mol_torchrl.envs.robots.Robot` (a model with other names): the model and its
            constants (action scale, fall height, ``env.nominal_height`` for the reward).
        config: a :class:`~mol_torchrl.envs.QuadrupedConfig`: control period, timestep, episode
            length, action scale, reset noise, fall rule, the sim-to-real options
            (:class:`~mol_torchrl.envs.config.Robustness`, cpu backend) and the terrain
            (:class:`~mol_torchrl.envs.terrain.TerrainConfig`, cpu backend); default
            ``QuadrupedConfig()``, whose ``action_scale`` and ``fall_height`` are the robot's.
            ``env.config`` holds it resolved.
        nthread: threads of MuJoCo's pool (default: all cores this process may use; cpu backend only).
        **legacy: the keywords of the config and the robot the env took before ``config`` and
            ``robot`` held them (``control_period=0.1``, ``model_path=...``): deprecated, they warn.

    Output keys: ``observation`` [45] (see ``OBSERVATION_LAYOUT``; ``env.observation_dim``), and for
    rewards and metrics ``velocity`` (vx, vy in the body frame, yaw rate), ``base_height`` (above
    the ground), ``up``, ``joint_pos`` (absolute), ``joint_vel``, ``applied_action``, and
    ``unstable`` (the env went numerically unstable and was reset; the step is then truncated).

    On a terrain (``config.terrain``, see :mod:`~mol_torchrl.envs.terrain`; generated once, at
    construction, from ``TerrainConfig.seed`` or else ``seed``; ``set_seed`` reseeds the reset
    noise, not the terrain), every env is its own simulation on the one shared heightfield, and:

    - ``terrain`` [N, 2] float32, (type index, difficulty), is state: at a reset the tensordict
      may carry it, and each env being reset goes to the tile nearest its entry (column
      ``round(type)``, the row nearest the difficulty); without it, to a tile drawn uniformly.
      Either way at a uniform point of the tile's spawn square drawn from the reset generator
      (``rng_state`` covers it), its base at the standing height above the ground under it. The
      output's ``terrain`` is the tile each env was placed on at its last reset (the episode's,
      not updated as the robot walks off it): what a curriculum reads back from rollouts. As
      for any state, TorchRL strips it from the partial resets of rollouts and collectors: there a
      transform's ``_reset_env_preprocess`` writes it (both TorchRL's path and
      :class:`~mol_torchrl.envs.FastResetEnv`'s hand it to ``_reset``).
    - ``base_height`` is the base's height above the terrain under it (bilinear on the
      heightfield), for the reward and the fall rule alike.
    - with ``TerrainConfig.height_scan``, ``height_scan`` [N, points]: the base's height above
      the terrain at each point of a grid around it, turned with its yaw; it is appended to the
      policy's ``observation`` (``env.observation_layout``), so the observation grows by the points.

    Examples:
        >>> import torch
        >>> from torchrl.envs.utils import check_env_specs
        >>> from mol_torchrl.envs import QuadrupedEnv
        >>> env = QuadrupedEnv(4, "limited", seed=0)
        >>> check_env_specs(env)
        >>> rollout = env.rollout(10, break_when_any_done=False)
        >>> rollout["next", "observation"].shape, env.config.substeps
        (torch.Size([4, 10, 45]), 4)
    """

    batch_locked = True

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str | Scenario = "nominal",
        *,
        robot: str | Path | Robot = "quadruped",
        config: QuadrupedConfig | None = None,
        seed: int | None = None,
        device: torch.device | str = "cpu",
        backend: str = "cpu",
        nthread: int | None = None,
        **legacy,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs <= 0:
            raise ValueError(f"num_envs={num_envs!r} must be a positive integer.")
        if backend not in BACKENDS:
            raise ValueError(f"backend={backend!r}; expected one of {BACKENDS}.")
        if torch.device(device).type == "cuda" and not torch.cuda.is_available():
            raise RuntimeError(f"device={str(device)!r}: torch sees no CUDA device; use device='cpu'.")
        # stacklevel 4: past EnvBase's metaclass, to the caller
        self.robot, self.config = resolve(robot, config, "QuadrupedEnv", legacy, stacklevel=4)
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.scenario = get_scenario(scenario)
        self.num_envs = num_envs
        self.control_period, self.episode_steps = self.config.control_period, self.config.episode_steps
        terrain = self.config.terrain
        self.terrain = None if terrain is None else generate_terrain(terrain, seed)
        self.quadruped = load_robot(self.robot, self.scenario, self.config, terrain=self.terrain)
        self.observation_layout = observation_layout(terrain)
        self.observation_dim = sum(size for _, size in self.observation_layout)
        # the base height the task's height penalty measures from: the robot's, else its keyframe's
        self.nominal_height = self.robot.nominal_height or self.quadruped.nominal_height
        self.backend = backend
        self.sim = make_simulator(backend, self.quadruped, num_envs, self.scenario, self.config, device=self.device,
                                  seed=seed, nthread=nthread or 0)  # 0: the simulator's available_cores()
        self._make_specs()

    # ---------------------------------------------------------------- specs
    def _make_specs(self) -> None:
        n = self.num_envs
        vec = lambda k: Unbounded(shape=(n, k), dtype=torch.float32, device=self.device)  # noqa: E731
        self.observation_spec = Composite(
            observation=vec(self.observation_dim),
            velocity=vec(3),
            base_height=vec(1),
            up=vec(3),
            joint_pos=vec(12),
            joint_vel=vec(12),
            applied_action=vec(12),
            unstable=Binary(n=1, shape=(n, 1), dtype=torch.bool, device=self.device),
            shape=(n,),
            device=self.device,
        )
        if self.terrain is not None:
            self.observation_spec["terrain"] = self._terrain_spec()
            self.state_spec = Composite(terrain=self._terrain_spec(), shape=(n,), device=self.device)
            if self.config.terrain.height_scan:
                self.observation_spec["height_scan"] = vec(self.config.terrain.scan_points)
        self.action_spec = Bounded(-1.0, 1.0, shape=(n, 12), dtype=torch.float32, device=self.device)
        self.reward_spec = Unbounded(shape=(n, 1), dtype=torch.float32, device=self.device)
        flag = lambda: Binary(n=1, shape=(n, 1), dtype=torch.bool, device=self.device)  # noqa: E731
        self.done_spec = Composite(done=flag(), terminated=flag(), truncated=flag(), shape=(n,), device=self.device)

    def _terrain_spec(self) -> Bounded:
        """(type index, difficulty) of a tile: [0, types - 1] x [0, 1]."""
        high = torch.tensor([self.terrain.num_types - 1, 1.0]).expand(self.num_envs, 2)
        return Bounded(torch.zeros(self.num_envs, 2), high, shape=(self.num_envs, 2), dtype=torch.float32,
                       device=self.device)

    @property
    def physics_dt(self) -> float:
        return float(self.quadruped.mj.opt.timestep)

    @property
    def unstable_total(self) -> int:
        """Unstable simulations reset since construction."""
        return self.sim.unstable_total

    # ---------------------------------------------------------------- observation
    def _output(self, unstable, terminal: bool) -> TensorDict:
        """The output tensordict of the current state, every observation key a view of one new
        array; with ``terminal``, the reward and the done flags of a step too. The sim's arrays are
        numpy (cpu backend: the flags are numpy ops too, then shared with torch without a copy) or
        device tensors (warp)."""
        raw = self.sim.features_block()
        x = xp(raw)
        if unstable is None:
            unstable = x.zeros_like(raw[:, 0]) > 0
        if terminal:
            terminated, truncated = self.sim.episode_end(raw, unstable, self.episode_steps)
        else:
            terminated = truncated = x.zeros_like(unstable)
        flags = x.stack((unstable, terminated, truncated, terminated | truncated), axis=1)[:, :, None]
        source = {key: to_torch(raw[:, cols]) for key, cols in _KEYS.items()}
        observation = None
        if self.terrain is not None:
            source["terrain"] = to_torch(self.sim.tiles.copy())
            scan = self.sim.height_scan()
            if scan is not None:
                source["height_scan"] = to_torch(scan)
                observation = x.concatenate((raw[:, _KEYS["observation"]], scan), axis=1)
        noise = self.sim.observation_noise()
        if noise is not None:  # the policy's observation only: rewards and falls read the true state
            observation = (raw[:, _KEYS["observation"]] if observation is None else observation) + noise
        if observation is not None:
            source["observation"] = to_torch(observation)
        source.update({key: to_torch(flags[:, k]) for k, key in enumerate(_FLAGS)})
        if terminal:
            source["reward"] = to_torch(x.zeros_like(raw[:, :1]))  # the task's transforms pay the reward
        if source["observation"].device != self.device:
            source = {key: value.to(self.device, non_blocking=True) for key, value in source.items()}
        # every value is built here with the right shape and device: skip TensorDict's checks
        return TensorDict._new_unsafe(source, batch_size=self.batch_size, device=self.device)

    # ---------------------------------------------------------------- reset / step
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = tiles = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(-1)
            if bool(mask.all()):
                mask = None
        if self.terrain is not None and tensordict is not None:
            tiles = tensordict.get("terrain", None)  # the tiles asked for (None: drawn uniformly)
        self.sim.reset(mask, tiles)
        return self._output(None, terminal=False)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action")
        if action.shape != (self.num_envs, 12):
            raise ValueError(f"action has shape {tuple(action.shape)}; expected ({self.num_envs}, 12).")
        # numpy on the CPU: a few microseconds where torch's isfinite + all + bool cost tens
        values = action.detach().numpy() if action.device.type == "cpu" else action
        if not bool(xp(values).isfinite(values).all()):
            bad = torch.nonzero(~torch.isfinite(action).all(1)).reshape(-1).tolist()
            raise ValueError(f"action holds NaN or inf values in envs {bad}; expected finite values in [-1, 1].")
        unstable = self.sim.step(action)
        return self._output(unstable, terminal=True)

    # ---------------------------------------------------------------- the partial-reset fast path
    @property
    def fast_reset_supported(self) -> bool:
        """Whether :class:`~mol_torchrl.envs.FastResetEnv`'s partial reset reproduces TorchRL's: on
        the CPU backend without observation noise, where the rows of the envs not reset are, in a
        fresh output, the very values of the last step's (their state is untouched; noise would
        draw anew for them)."""
        return self.backend == "cpu" and self.config.robustness.observation_noise == 0

    @property
    def physics_seconds(self) -> float:
        """Wall time spent inside the physics step since construction (the CPU backend's)."""
        return self.sim.physics_seconds

    def _set_seed(self, seed: int | None) -> None:
        self.sim.set_seed(seed)

    def rng_state(self) -> dict:
        """The reset-noise generator's state (for checkpoints; JSON-serialisable)."""
        return self.sim.rng_state()

    def set_rng_state(self, state: dict) -> None:
        self.sim.set_rng_state(state)
