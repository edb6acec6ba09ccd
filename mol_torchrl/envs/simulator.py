"""Batched quadruped simulation on the CPU: MuJoCo's ``mujoco.batch.Batch``.

:class:`QuadrupedSim` is the physics shared by :class:`~mol_torchrl.envs.QuadrupedEnv` (TorchRL,
N envs) and the gymnasium env (one env). It turns actions into position targets, steps all
simulations at once in MuJoCo's own thread pool, resets some or all of them, detects unstable
ones, and computes the features every consumer reads, from live numpy views of the batch's
``qpos``/``qvel``/``ctrl`` rows. No Python loop runs per env or per substep, and the per-step
arithmetic is plain numpy: on [N, 3] arrays its ops cost about a microsecond each, several times
less than torch's dispatch, and they run every control step.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco.batch import Batch, SimulationError

from mol_torchrl.envs.model import QuadrupedModel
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


def feature_parts(qpos, qvel, rotation, lin_vel, qpos_idx, dof_idx, stand, last_action) -> tuple:
    """The arrays of ``FEATURES`` in order, from numpy arrays or torch tensors alike (both
    backends concatenate these, so the column layout lives here only)."""
    joint_pos = qpos[:, qpos_idx]
    return (
        lin_vel,
        qvel[:, 3:6],
        -rotation[:, 2, :],
        joint_pos - stand,
        qvel[:, dof_idx],
        last_action,
        lin_vel[:, :2],
        qvel[:, 5:6],
        qpos[:, 2:3],
        rotation[:, :, 2],
        joint_pos,
    )


def substeps_for(control_period: float, timestep: float) -> int:
    """Physics steps per control step; the period must be a positive multiple of the timestep."""
    substeps = round(control_period / timestep)
    if substeps < 1 or abs(substeps * timestep - control_period) > 1e-9:
        raise ValueError(f"control_period={control_period} must be a positive multiple of timestep={timestep}.")
    return substeps


def rotation_matrices(quat: np.ndarray) -> np.ndarray:
    """[N, 3, 3] body-to-world rotations from [N, 4] unit quaternions (w, x, y, z)."""
    w, x, y, z = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    r = np.empty((quat.shape[0], 3, 3))
    r[:, 0, 0], r[:, 0, 1], r[:, 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    r[:, 1, 0], r[:, 1, 1], r[:, 1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    r[:, 2, 0], r[:, 2, 1], r[:, 2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return r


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
        self.batch = Batch(model.mj, num_envs, nthread)
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self._sensordata = self.batch.bind("sensordata") if model.base_touch_adr is not None else None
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
            self.batch.step(nstep=self.substeps)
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
        self.batch.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_ACC)  # sensors of the new state

    # ---------------------------------------------------------------- features
    def features_block(self) -> np.ndarray:
        """Every feature of ``FEATURES``, side by side in one new float32 array [N, 76]."""
        m = self.model
        r = rotation_matrices(self.qpos[:, 3:7])
        lin_vel = np.einsum("nji,nj->ni", r, self.qvel[:, 0:3])  # R^T v: world -> body
        parts = feature_parts(self.qpos, self.qvel, r, lin_vel, m.qpos_idx, m.dof_idx, m.stand, self.last_action)
        return np.concatenate(parts, axis=1, dtype=np.float32)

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
        if self._sensordata is None:
            return np.zeros(self.num_envs, dtype=bool)
        return self._sensordata[:, self.model.base_touch_adr] > 0
