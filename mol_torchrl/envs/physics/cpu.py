"""The CPU physics backend: :class:`QuadrupedSim`, shared by :class:`~mol_torchrl.envs.QuadrupedEnv`
(TorchRL, N envs) and the gymnasium env (one env): MuJoCo's ``mujoco.batch.Batch`` steps all
simulations at once in its own thread pool, and the features every consumer needs come from
MuJoCo's own sensors (added to every model
by :func:`~mol_torchrl.envs.model.load_quadruped`), computed inside the C step at the new state: the
batch is persistent, so ``step(stage=mjSTAGE_VEL)`` costs nothing extra (its next step continues
from those stages; measured equal in speed and bit-identical in trajectory to a plain batch). No
Python loop runs per env or per substep; a step's features are one gather from the live
``sensordata`` view plus three numpy ops (numpy: on [N, 3] arrays its ops cost a few microseconds,
several times less than torch's dispatch).

On a terrain (``model.terrain``) it places each reset simulation on a tile, measures the base's
height above the terrain under it (bilinear on the heightfield's data, in numpy: no ray casts) and,
if asked, the height scan around the base, the same way, for all simulations and points at once.
"""

from __future__ import annotations

import os
import time

import mujoco
import numpy as np
import torch
from mujoco.batch import Batch, SimulationError

from mol_torchrl.envs.config import HEIGHT_SCAN_NOISE_SCALE, OBSERVATION_NOISE_SCALES, QuadrupedConfig
from mol_torchrl.envs.model import FEATURE_SENSORS, QuadrupedModel
from mol_torchrl.envs.physics.base import COLUMNS, FEATURES, Simulator
from mol_torchrl.envs.scenarios import Scenario

# MuJoCo checks qpos, qvel and qacc for NaN, inf or huge values at every substep; when one fails it
# resets that simulation and counts a warning. These three warnings, contiguous, mean instability.
_INSTABILITY = slice(int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQACC) + 1)
assert _INSTABILITY.stop - _INSTABILITY.start == 3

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


def available_cores() -> int:
    """What "all cores" means for this process: the cores its CPU affinity allows (what taskset, a
    cgroup cpuset or a batch scheduler's allocation leave it), not every core of the machine."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # no affinity on this platform (macOS, Windows)
        return os.cpu_count() or 1


class QuadrupedSim(Simulator):
    """The CPU backend: MuJoCo's ``mujoco.batch.Batch`` on a thread pool, features from sensors.

    Args:
        model, num_envs, scenario, config: see :class:`Simulator`.
        nthread: threads of MuJoCo's pool (0: :func:`available_cores`).
        seed: seed of the reset noise (numpy's generator).
    """

    supports_robustness = True
    supports_terrain = True

    def __init__(self, model: QuadrupedModel, num_envs: int, scenario: Scenario, config: QuadrupedConfig,
                 *, nthread: int = 0, seed: int | None = None):
        super().__init__(model, num_envs, scenario, config)
        # persistent: one MjData per simulation, so that the sensors computed at the end of a step
        # (stage VEL) are where the next step starts from, at no extra cost
        self.batch = Batch(model.mj, num_envs, nthread or available_cores(), persistent=True)
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self.sensordata = self.batch.bind("sensordata")
        self._gather, self._sign, self._offset = _sensor_gather(model)
        self._split = COLUMNS["last_action"].start
        self._warnings = self.batch.warning  # (N, nwarning, [lastinfo, number]), live
        self.rng = np.random.default_rng(seed)
        self._setup_arrays()
        robust = config.robustness
        if robust.friction is not None:  # per-simulation model fields (mujoco.batch's expand)
            self._friction = self.batch.expand("geom_friction")
            self._nominal_friction = model.mj.geom_friction[:, 0].copy()
        if robust.added_mass is not None:
            self._mass = self.batch.expand("body_mass")
            self._nominal_mass = float(model.mj.body_mass[model.base_body_id])
            if robust.added_mass[0] <= -self._nominal_mass:
                raise ValueError(f"added_mass={robust.added_mass}: the base weighs {self._nominal_mass:.2f} kg; "
                                 "expected a low bound above minus that.")
        self.terrain = model.terrain
        scan = 0 if self.terrain is None else self.terrain.config.scan_points
        scales = np.zeros(COLUMNS["last_action"].stop + scan, dtype=np.float32)
        for name, scale in OBSERVATION_NOISE_SCALES.items():
            scales[COLUMNS[name]] = scale * robust.observation_noise
        scales[COLUMNS["last_action"].stop:] = HEIGHT_SCAN_NOISE_SCALE * robust.observation_noise
        self._noise_scales = scales
        if self.terrain is not None:
            self._setup_terrain()

    def _setup_terrain(self) -> None:
        """The tiles' state and the standing pose's footprint: the feet's (x, y) about the base and
        the base's height above the floor, from the keyframe."""
        m = self.model
        self.tiles = np.zeros((self.num_envs, 2), dtype=np.float32)
        self._base_pos = m.feature_adr + np.arange(SENSOR["base_pos"].start, SENSOR["base_pos"].stop)
        data = mujoco.MjData(m.mj)
        mujoco.mj_resetDataKeyframe(m.mj, data, m.keyframe)
        mujoco.mj_kinematics(m.mj, data)
        base = data.xpos[m.base_body_id]
        # the footprint: the base and the feet, in the world frame's axes (a reset keeps the keyframe's heading)
        self._footprint = np.concatenate(([[0.0, 0.0]], data.geom_xpos[m.foot_geom_ids, :2] - base[:2]))
        self._stand_height = float(m.stand_qpos[2])  # above the model's floor at z = 0

    def step(self, action) -> np.ndarray:
        unstable = super().step(action)
        push_every = self.config.robustness.push_every
        if push_every:  # not on a fresh start (a step count of 0: just reset)
            self._push((self.steps % push_every == 0) & (self.steps > 0))
        return unstable

    def _push(self, due: np.ndarray) -> None:
        """Kick the bases of the ``due`` simulations (``Robustness.push_every``)."""
        ids = np.flatnonzero(due)
        if ids.size:
            bound = self.config.robustness.push_velocity
            self.qvel[ids, :2] += self.rng.uniform(-bound, bound, (ids.size, 2))
            self.forward(ids)

    def observation_noise(self) -> np.ndarray | None:
        if self.config.robustness.observation_noise == 0:
            return None
        return (self.rng.standard_normal((self.num_envs, self._noise_scales.size)) * self._noise_scales).astype(
            np.float32)

    def _randomize(self, ids: np.ndarray) -> None:
        """Friction and base mass of the simulations ``ids``, drawn anew (``Robustness``)."""
        robust = self.config.robustness
        if robust.friction is not None:
            self._friction[ids, :, 0] = self._nominal_friction * self.rng.uniform(*robust.friction, (ids.size, 1))
        if robust.added_mass is not None:
            self._mass[ids, self.model.base_body_id] = self._nominal_mass + self.rng.uniform(*robust.added_mass,
                                                                                             ids.size)
            self.batch.set_const(ids)  # the derived inertial constants follow the new mass

    def _array(self, values: np.ndarray) -> np.ndarray:
        return np.array(values)

    def _convert(self, x) -> np.ndarray:
        return x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else np.asarray(x)

    def _advance(self, targets: np.ndarray) -> np.ndarray:
        self.ctrl[:, self.model.act_idx] = targets
        before = self._warnings[:, _INSTABILITY, 1].sum(1)
        tick = time.perf_counter()  # what a step costs above physics is the rest of the loop
        try:
            self.batch.step(nstep=self.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
            failed = None
        except SimulationError as err:  # MuJoCo raised in these simulations only
            failed = err.ids
        self.physics_seconds += time.perf_counter() - tick
        unstable = self._warnings[:, _INSTABILITY, 1].sum(1) != before
        if failed is not None:
            unstable[failed] = True
        return unstable

    def _reset_states(self, mask: np.ndarray | None, tiles=None) -> None:
        ids = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        m, noise = self.model, self.config.reset_noise
        self.batch.reset(ids=ids, keyframe=m.keyframe, stage=mujoco.mjtStage.mjSTAGE_NONE)
        if noise > 0:
            joint_cells = np.ix_(ids, m.qpos_idx)
            joints = self.qpos[joint_cells] + self.rng.uniform(-noise, noise, (ids.size, 12))
            self.qpos[joint_cells] = np.clip(joints, m.joint_low, m.joint_high)  # stay in range
            self.qvel[ids] = self.rng.uniform(-noise, noise, (ids.size, self.qvel.shape[1]))
        if self.terrain is not None:
            self._place(ids, tiles)
        if self.config.robustness.friction is not None or self.config.robustness.added_mass is not None:
            self._randomize(ids)
        self.forward(ids)  # sensors of the new state

    def _place(self, ids: np.ndarray, tiles) -> None:
        """Put the simulations ``ids`` on their tiles: the requested ones (``tiles`` [N, 2], see
        :meth:`reset`), else tiles drawn uniformly; each at a uniform point of its tile's spawn square,
        its base at the standing height above the highest ground under its base and feet."""
        terrain = self.terrain
        if tiles is None:
            col, row = terrain.sample_tiles(self.rng, ids.size)
        else:
            tiles = self._convert(tiles)
            if tiles.shape != (self.num_envs, 2):
                raise ValueError(f"terrain has shape {tuple(tiles.shape)}; expected ({self.num_envs}, 2), (type "
                                 "index, difficulty) per simulation.")
            col, row = terrain.tiles_of(tiles[ids])
        cx, cy = terrain.tile_center(col, row)
        spread = terrain.config.spawn_half_width
        offset = self.rng.uniform(-spread, spread, (ids.size, 2))
        x = self.model.stand_qpos[0] + cx + offset[:, 0]
        y = self.model.stand_qpos[1] + cy + offset[:, 1]
        ground = terrain.height_at(x[:, None] + self._footprint[:, 0], y[:, None] + self._footprint[:, 1]).max(1)
        self.qpos[ids, 0], self.qpos[ids, 1], self.qpos[ids, 2] = x, y, ground + self._stand_height
        self.tiles[ids] = terrain.tile_values(col, row)

    def forward(self, ids: np.ndarray | None = None) -> None:
        """Recompute the derived quantities (sensors included) of the current qpos and qvel, for
        all simulations or ``ids``. Call it after writing ``qpos``/``qvel`` directly: the batch is
        persistent, so its next step would otherwise start from the stages of the old state."""
        self.batch.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_ACC)

    def features_block(self) -> np.ndarray:
        f = self.sensordata[:, self._gather]
        f *= self._sign
        f -= self._offset
        block = np.concatenate((f[:, : self._split], self.last_action, f[:, self._split :]), axis=1, dtype=np.float32)
        if self.terrain is not None:  # the base's height above the terrain under it, not above z = 0
            pos = self.sensordata[:, self._base_pos]
            block[:, COLUMNS["base_height"].start] = pos[:, 2] - self.terrain.height_at(pos[:, 0], pos[:, 1])
        return block

    def height_scan(self) -> np.ndarray | None:
        if self.terrain is None or not self.terrain.config.height_scan:
            return None
        w, x, y, z = self.qpos[:, 3], self.qpos[:, 4], self.qpos[:, 5], self.qpos[:, 6]
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return self.terrain.scan(self.sensordata[:, self._base_pos], yaw)

    def base_contact(self) -> np.ndarray:
        if self.model.base_touch_adr is None:
            return np.zeros(self.num_envs, dtype=bool)
        return self.sensordata[:, self.model.base_touch_adr] > 0

    def set_seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def rng_state(self) -> dict:
        return self.rng.bit_generator.state

    def set_rng_state(self, state: dict) -> None:
        self.rng.bit_generator.state = state
