"""The simulator contract both physics backends implement.

:class:`Simulator` holds what the backends share, written once over numpy arrays and torch
tensors alike: actions to position targets (clip, the scenario's dead zone, the target limits),
the step counter, unstable simulations counted and reset, the fall rule. A backend supplies the
physics (``_advance``), resets (``_reset_states``), the feature block and the base contact, and,
if it supports terrain (``model.terrain``), the placement on tiles and the height scan.
"""

from __future__ import annotations

import abc
import math

import numpy as np
import torch

from mol_torchrl.array_namespace import xp
from mol_torchrl.envs.config import QuadrupedConfig
from mol_torchrl.envs.model import QuadrupedModel
from mol_torchrl.envs.scenarios import Scenario

# the features, in the order of the columns of QuadrupedSim.features_block()
FEATURES = (
    ("lin_vel", 3),  # base linear velocity, body frame (m/s)
    ("ang_vel", 3),  # base angular velocity, body frame (rad/s)
    ("projected_gravity", 3),  # unit gravity vector in the body frame
    ("joint_offset", 12),  # joint angles minus the standing pose (rad)
    ("joint_vel", 12),  # joint velocities (rad/s)
    ("last_action", 12),  # the action applied during the last control step, in [-1, 1]
    ("velocity", 3),  # (vx, vy, yaw rate): what a velocity command asks for
    ("base_height", 1),  # base height above the ground (m): world z on flat ground, above the terrain under it
    ("up", 3),  # the base's up axis in the world frame
    ("joint_pos", 12),  # absolute joint angles (rad)
)

COLUMNS = {}  # feature name -> its columns in the block
for _name, _size in FEATURES:
    _start = sum(c.stop - c.start for c in COLUMNS.values())
    COLUMNS[_name] = slice(_start, _start + _size)



class Simulator(abc.ABC):
    """N simulations of one quadruped model, stepped together: the contract of both backends.

    Arrays live in the backend's namespace: numpy on the CPU, torch tensors on the warp
    backend's device; :meth:`step` and :meth:`reset` take torch tensors (or numpy) and convert.

    Args:
        model: the resolved model (see :func:`~mol_torchrl.envs.model.load_quadruped`); the
            scenario's joint confinements are already in it.
        num_envs: number of simulations.
        scenario: the scenario, whose action dead zone is applied here.
        config: substeps, action scale, reset noise, the fall rule and the robustness options.
    """

    # a backend that implements ``config.robustness`` (pushes, friction and mass at reset,
    # observation noise) says so; any other refuses a config that asks for them
    supports_robustness = False
    # likewise for a terrain (model.terrain): placement on its tiles at reset, heights above it
    supports_terrain = False
    tiles = None  # with a terrain: [N, 2] (type index, difficulty) of each simulation's tile since its last reset

    def __init__(self, model: QuadrupedModel, num_envs: int, scenario: Scenario, config: QuadrupedConfig):
        if config.action_scale is None or config.fall_height is None:
            raise ValueError(f"config action_scale={config.action_scale}, fall_height={config.fall_height}: a "
                             "simulator needs the robot's values; resolve the config first "
                             "(mol_torchrl.envs.resolve(robot, config), as the envs do).")
        if config.robustness.enabled and not self.supports_robustness:
            raise ValueError(f"robustness={config.robustness}: {type(self).__name__} has no robustness options "
                             "yet; use backend='cpu'.")
        if model.terrain is not None and not self.supports_terrain:
            raise ValueError(f"terrain={model.terrain.config}: {type(self).__name__} has no terrain yet; use "
                             "backend='cpu' (or QuadrupedConfig(terrain=None), flat ground).")
        self.model, self.num_envs, self.scenario, self.config = model, num_envs, scenario, config
        self.substeps = config.substeps
        self._min_up_z = math.cos(math.radians(config.fall_tilt_degrees))
        self.unstable_total = 0  # unstable simulations reset since construction
        self.physics_seconds = 0.0  # wall time inside the physics step since construction (the CPU backend's)

    def _setup_arrays(self) -> None:
        """The model's constants and the per-simulation state, in this backend's namespace."""
        m = self.model
        self._stand, self._ctrl_low, self._ctrl_high = (self._array(a) for a in (m.stand, m.ctrl_low, m.ctrl_high))
        self.last_action = self._array(np.zeros((self.num_envs, 12)))
        self.steps = self._array(np.zeros(self.num_envs, dtype=np.int64))  # control steps since each reset

    # ---------------------------------------------------------------- what a backend supplies
    @abc.abstractmethod
    def _array(self, values: np.ndarray):
        """``values`` in this backend's namespace (and dtype: float32 on warp)."""

    @abc.abstractmethod
    def _convert(self, x):
        """A torch tensor or numpy array (an action, a reset mask) into this backend's namespace."""

    @abc.abstractmethod
    def _advance(self, targets):
        """Set the position targets [N, 12] and step one control period; the mask [N] of the
        simulations that went unstable (not yet reset)."""

    @abc.abstractmethod
    def _reset_states(self, mask, tiles=None) -> None:
        """Standing keyframe plus reset noise where ``mask`` is true (with a terrain: placed on the
        ``tiles`` requested, see :meth:`reset`), then the sensors of the new state."""

    @abc.abstractmethod
    def features_block(self):
        """Every feature of ``FEATURES``, side by side in one new float32 array [N, 76]."""

    @abc.abstractmethod
    def base_contact(self):
        """Bool [N]: the base touches something (from the ``base_touch`` sensor, if the model has it)."""

    @abc.abstractmethod
    def set_seed(self, seed: int | None) -> None:
        """Seed the reset noise."""

    @abc.abstractmethod
    def rng_state(self) -> dict:
        """The reset noise generator's state (JSON-serialisable, for checkpoints)."""

    @abc.abstractmethod
    def set_rng_state(self, state: dict) -> None:
        """Restore :meth:`rng_state`."""

    # ---------------------------------------------------------------- shared
    def applied_action(self, action):
        """What the robot gets from ``action``: clipped to [-1, 1], then the scenario's dead zone."""
        x = xp(action)
        action = x.clip(action, -1.0, 1.0)
        deadzone = self.scenario.action_deadzone
        if deadzone > 0:
            action = x.where(abs(action) < deadzone, 0.0, action)
        return action

    def step(self, action) -> np.ndarray | torch.Tensor:
        """Apply ``action`` [N, 12] for one control period. Returns the bool mask [N] of the
        simulations that went unstable; those are already reset to a fresh start."""
        self.last_action = self.applied_action(self._convert(action))
        targets = xp(self.last_action).clip(self._stand + self.config.action_scale * self.last_action,
                                            self._ctrl_low, self._ctrl_high)
        unstable = self._advance(targets)
        self.steps += 1
        count = int(unstable.sum())
        if count:
            self.unstable_total += count
            self.reset(unstable, self.tiles)  # on a terrain: back on the tile it was on
        return unstable

    def observation_noise(self):
        """Noise [N, OBSERVATION_DIM] for the policy's observation (``Robustness.observation_noise``),
        or None when off (always, on a backend without ``supports_robustness``)."""
        return None

    def height_scan(self):
        """[N, scan points] the base's height above the terrain around it (``TerrainConfig.height_scan``),
        or None when off."""
        return None

    def reset(self, mask=None, tiles=None) -> None:
        """Reset the simulations where ``mask`` is true (all when None) to the standing keyframe,
        with uniform noise of half-width ``reset_noise`` on joint angles and on every velocity. With
        a terrain, each goes onto a tile: ``tiles`` [N, 2] (type index, difficulty) asks for the
        nearest tile (rows outside ``mask`` unread); None: a tile drawn uniformly."""
        mask = self._convert(mask).reshape(self.num_envs) if mask is not None else None
        if mask is not None and not bool(mask.any()):
            return
        self._reset_states(mask, tiles)
        where = slice(None) if mask is None else mask
        self.last_action[where] = 0.0
        self.steps[where] = 0

    def fallen(self, block):
        """Bool [N]: which robots of a :meth:`features_block` have fallen (tilt, height, base contact)."""
        up_z, height = block[:, COLUMNS["up"].stop - 1], block[:, COLUMNS["base_height"].start]
        return (up_z < self._min_up_z) | (height < self.config.fall_height) | self.base_contact()

    def episode_end(self, block, unstable, episode_steps: int) -> tuple:
        """The done rule, for every env on these simulations: (terminated, truncated) bool [N]. A
        fall terminates; the episode's last step truncates, and so does an instability (that
        simulation was reset: its fall, if any, is not the policy's)."""
        terminated = self.fallen(block) & ~unstable
        truncated = (self.steps >= episode_steps) | unstable
        return terminated, truncated

    def features(self) -> dict:
        """The features by name, as views of one :meth:`features_block`."""
        block = self.features_block()
        return {name: block[:, cols] for name, cols in COLUMNS.items()}
