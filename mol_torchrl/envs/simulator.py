"""Batched quadruped simulation on the CPU: MuJoCo's ``mujoco.batch.Batch``.

:class:`QuadrupedSim` is the physics shared by :class:`~mol_torchrl.envs.QuadrupedEnv` (TorchRL,
N envs) and the gymnasium env (one env). It turns actions into position targets, steps all
simulations at once in MuJoCo's own thread pool, resets some or all of them, detects unstable
ones, and reads the features every consumer needs from MuJoCo's own sensors (added to every model
by :func:`~mol_torchrl.envs.model.load_quadruped`), computed inside the C step at the new state: the
batch is persistent, so ``step(stage=mjSTAGE_VEL)`` costs nothing extra (its next step continues
from those stages; measured equal in speed and bit-identical in trajectory to a plain batch). No
Python loop runs per env or per substep; a step's features are one gather from the live
``sensordata`` view plus three numpy ops (numpy: on [N, 3] arrays its ops cost a few microseconds,
several times less than torch's dispatch).
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco.batch import Batch, SimulationError

from mol_torchrl.envs.model import FEATURE_SENSORS, QuadrupedModel
from mol_torchrl.envs.scenarios import Scenario

# MuJoCo checks qpos, qvel and qacc for NaN, inf or huge values at every substep; when one fails it
# resets that simulation and counts a warning. These three warnings, contiguous, mean instability.
_INSTABILITY = slice(int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQACC) + 1)
assert _INSTABILITY.stop - _INSTABILITY.start == 3

# the features, in the order of the columns of QuadrupedSim.features_block()
FEATURES = (
    ("lin_vel", 3),  # base linear velocity, body frame (m/s)
    ("ang_vel", 3),  # base angular velocity, body frame (rad/s)
    ("projected_gravity", 3),  # unit gravity vector in the body frame
    ("joint_offset", 12),  # joint angles minus the standing pose (rad)
    ("joint_vel", 12),  # joint velocities (rad/s)
    ("last_action", 12),  # the action applied during the last control step, in [-1, 1]
    ("velocity", 3),  # (vx, vy, yaw rate): what a velocity command asks for
    ("base_height", 1),  # base height above the world origin (m)
    ("up", 3),  # the base's up axis in the world frame
    ("joint_pos", 12),  # absolute joint angles (rad)
)

COLUMNS = {}  # feature name -> its columns in the block
for _name, _size in FEATURES:
    _start = sum(c.stop - c.start for c in COLUMNS.values())
    COLUMNS[_name] = slice(_start, _start + _size)


SENSOR = {}  # FEATURE_SENSORS name -> its offset from the model's feature_adr
for _name, _size in FEATURE_SENSORS:
    _start = sum(c.stop - c.start for c in SENSOR.values())
    SENSOR[_name] = slice(_start, _start + _size)


def _sensor_gather(model: QuadrupedModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sensordata column of each feature column but ``last_action``'s, with the sign and offset
    that make it the feature: ``feature = sign * sensordata[:, column] - offset``."""
    at = lambda name: list(range(SENSOR[name].start, SENSOR[name].stop))  # noqa: E731
    columns = {
        "lin_vel": at("lin_vel"),
        "ang_vel": at("ang_vel"),
        "projected_gravity": at("world_z"),  # with sign -1: gravity points down the world's z
        "joint_offset": at("joint_pos"),  # minus the standing pose
        "joint_vel": at("joint_vel"),
        "velocity": at("lin_vel")[:2] + at("ang_vel")[2:],  # (vx, vy) in the base frame, yaw rate
        "base_height": at("base_pos")[2:],
        "up": at("up"),
        "joint_pos": at("joint_pos"),
    }
    names = [name for name, _ in FEATURES if name != "last_action"]
    gather = model.feature_adr + np.concatenate([columns[n] for n in names])
    sign = np.concatenate([np.full(len(columns[n]), -1.0 if n == "projected_gravity" else 1.0) for n in names])
    offset = np.concatenate([model.stand if n == "joint_offset" else np.zeros(len(columns[n])) for n in names])
    return gather, sign, offset


def substeps_for(control_period: float, timestep: float) -> int:
    """Physics steps per control step; the period must be a positive multiple of the timestep."""
    substeps = round(control_period / timestep)
    if substeps < 1 or abs(substeps * timestep - control_period) > 1e-9:
        raise ValueError(f"control_period={control_period} must be a positive multiple of timestep={timestep}.")
    return substeps


class QuadrupedSim:
    """N simulations of one quadruped model, stepped together.

    Args:
        model: the resolved model (see :func:`~mol_torchrl.envs.model.load_quadruped`); the
            scenario's joint confinements are already in it.
        num_envs: number of simulations.
        scenario: the scenario, whose action dead zone is applied here.
        substeps: physics steps per control step.
        action_scale: radians of position target per unit of action.
        reset_noise: half-width of the uniform noise added at reset to joint angles (rad) and to
            all velocities (m/s, rad/s).
        fall_tilt_degrees: a base tilted further than this from upright has fallen.
        fall_height: a base lower than this (m) has fallen; a base touching anything has too.
        nthread: threads of MuJoCo's pool (0: all cores).
    """

    def __init__(
        self,
        model: QuadrupedModel,
        num_envs: int,
        *,
        scenario: Scenario,
        substeps: int,
        action_scale: float,
        reset_noise: float,
        fall_tilt_degrees: float = 60.0,
        fall_height: float = 0.12,
        nthread: int = 0,
    ):
        self.model = model
        self.num_envs = num_envs
        self.scenario = scenario
        self.substeps = substeps
        self.action_scale = action_scale
        self.reset_noise = reset_noise
        if not 0 < fall_tilt_degrees <= 180:
            raise ValueError(f"fall_tilt_degrees={fall_tilt_degrees} must lie in (0, 180].")
        self._min_up_z = float(np.cos(np.radians(fall_tilt_degrees)))
        self.fall_height = fall_height
        # persistent: one MjData per simulation, so that the sensors computed at the end of a step
        # (stage VEL) are where the next step starts from, at no extra cost
        self.batch = Batch(model.mj, num_envs, nthread, persistent=True)
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self.sensordata = self.batch.bind("sensordata")
        self._gather, self._sign, self._offset = _sensor_gather(model)
        self._split = COLUMNS["last_action"].start
        self._warnings = self.batch.warning  # (N, nwarning, [lastinfo, number]), live
        self.last_action = np.zeros((num_envs, 12))
        self.unstable_total = 0  # unstable simulations reset since construction

    # ---------------------------------------------------------------- actions and stepping
    def applied_action(self, action: np.ndarray) -> np.ndarray:
        """What the robot gets from ``action``: clipped to [-1, 1], then the scenario's dead zone."""
        action = np.clip(action, -1.0, 1.0)
        deadzone = self.scenario.action_deadzone
        if deadzone > 0:
            action = np.where(np.abs(action) < deadzone, 0.0, action)
        return action

    def step(self, action: np.ndarray) -> np.ndarray:
        """Apply ``action`` [N, 12] for one control period. Returns the bool mask [N] of the
        simulations that went unstable; those are already reset to a fresh start."""
        m = self.model
        self.last_action = self.applied_action(action)
        self.ctrl[:, m.act_idx] = np.clip(m.stand + self.action_scale * self.last_action, m.ctrl_low, m.ctrl_high)
        before = self._warnings[:, _INSTABILITY, 1].sum(1)
        try:
            self.batch.step(nstep=self.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
            failed = None
        except SimulationError as err:  # MuJoCo raised in these simulations only
            failed = err.ids
        unstable = self._warnings[:, _INSTABILITY, 1].sum(1) != before
        if failed is not None:
            unstable[failed] = True
        if unstable.any():
            self.unstable_total += int(unstable.sum())
            self.reset(unstable)
        return unstable

    # ---------------------------------------------------------------- resets
    def reset(self, mask: np.ndarray | None = None, rng: np.random.Generator | None = None) -> None:
        """Reset the simulations where ``mask`` is true (all when None) to the standing keyframe,
        with uniform noise of half-width ``reset_noise`` on joint angles and on every velocity."""
        ids = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        if ids.size == 0:
            return
        m = self.model
        self.batch.reset(ids=ids, keyframe=m.keyframe, stage=mujoco.mjtStage.mjSTAGE_NONE)
        if self.reset_noise > 0:
            rng = rng if rng is not None else np.random.default_rng()
            noise = rng.uniform(-self.reset_noise, self.reset_noise, (ids.size, 12))
            joints = self.qpos[np.ix_(ids, m.qpos_idx)] + noise
            self.qpos[np.ix_(ids, m.qpos_idx)] = np.clip(joints, m.joint_low, m.joint_high)  # stay in range
            self.qvel[ids] = rng.uniform(-self.reset_noise, self.reset_noise, (ids.size, self.qvel.shape[1]))
        self.last_action[ids] = 0.0
        self.forward(ids)  # sensors of the new state

    def forward(self, ids: np.ndarray | None = None) -> None:
        """Recompute the derived quantities (sensors included) of the current qpos and qvel, for
        all simulations or ``ids``. Call it after writing ``qpos``/``qvel`` directly: the batch is
        persistent, so its next step would otherwise start from the stages of the old state."""
        self.batch.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_ACC)

    # ---------------------------------------------------------------- features
    def features_block(self) -> np.ndarray:
        """Every feature of ``FEATURES``, side by side in one new float32 array [N, 76]."""
        f = self.sensordata[:, self._gather]
        f *= self._sign
        f -= self._offset
        return np.concatenate((f[:, : self._split], self.last_action, f[:, self._split :]), axis=1, dtype=np.float32)

    def fallen(self, block: np.ndarray) -> np.ndarray:
        """Bool [N]: which robots of a :meth:`features_block` have fallen (tilt, height, base contact)."""
        up_z, height = block[:, COLUMNS["up"].stop - 1], block[:, COLUMNS["base_height"].start]
        return (up_z < self._min_up_z) | (height < self.fall_height) | self.base_contact()

    def features(self) -> dict[str, np.ndarray]:
        """The features by name, as views of one :meth:`features_block`."""
        block = self.features_block()
        return {name: block[:, cols] for name, cols in COLUMNS.items()}

    def base_contact(self) -> np.ndarray:
        """Bool [N]: the base touches something (from the ``base_touch`` sensor, if the model has it)."""
        if self.model.base_touch_adr is None:
            return np.zeros(self.num_envs, dtype=bool)
        return self.sensordata[:, self.model.base_touch_adr] > 0
