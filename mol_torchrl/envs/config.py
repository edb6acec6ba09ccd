"""The physics and episode settings of a quadruped env, with their defaults, in one place.

Examples:
    >>> from mol_torchrl.envs import QuadrupedConfig
    >>> QuadrupedConfig().substeps, QuadrupedConfig(control_period=0.1).substeps
    (4, 20)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mol_torchrl.envs.terrain import TerrainConfig


def substeps_for(control_period: float, timestep: float) -> int:
    """Physics steps per control step; the period must be a positive multiple of the timestep."""
    if not (math.isfinite(control_period) and math.isfinite(timestep)) or timestep <= 0:
        raise ValueError(f"control_period={control_period}, timestep={timestep}: expected finite positive seconds.")
    substeps = round(control_period / timestep)
    if substeps < 1 or abs(substeps * timestep - control_period) > 1e-9:
        raise ValueError(f"control_period={control_period} must be a positive multiple of timestep={timestep}.")
    return substeps


# legged_gym's noise scales per observation group (its noise_scales), in the observation's units;
# Robustness.observation_noise multiplies them
OBSERVATION_NOISE_SCALES = {"lin_vel": 0.1, "ang_vel": 0.2, "projected_gravity": 0.05, "joint_offset": 0.01,
                            "joint_vel": 1.5, "last_action": 0.0}
HEIGHT_SCAN_NOISE_SCALE = 0.1  # m, on each point of TerrainConfig's height scan (legged_gym's height_measurements)


def _range(name: str, value) -> tuple[float, float] | None:
    if value is None:
        return None
    low, high = (float(v) for v in value)
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise ValueError(f"{name}={value}: expected (low, high), finite, low <= high.")
    return low, high


@dataclass(frozen=True)
class Robustness:
    """Sim-to-real options, all off by default (the paper has none), drawn from the env's seeded
    reset generator (so a checkpoint's RNG state restores them):

    Attributes:
        friction: (low, high): every geom's sliding friction scaled by U(low, high), per env at
            each reset (legged_gym's friction_range, Playground's friction randomisation).
        added_mass: (low, high) kg added to the base, per env at each reset (legged_gym's
            added_mass_range).
        push_every: control steps between pushes (0: none): each env's base gets a horizontal
            velocity kick U(-push_velocity, push_velocity) per axis (legged_gym's push_robots).
        push_velocity: the kick's bound (m/s).
        observation_noise: Gaussian noise on the policy's observation, this many times
            ``OBSERVATION_NOISE_SCALES`` (legged_gym's noise level); rewards, falls and metrics
            read the true state.
    """

    friction: tuple[float, float] | None = None
    added_mass: tuple[float, float] | None = None
    push_every: int = 0
    push_velocity: float = 0.0
    observation_noise: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "friction", _range("friction", self.friction))
        object.__setattr__(self, "added_mass", _range("added_mass", self.added_mass))
        if self.friction is not None and self.friction[0] < 0:
            raise ValueError(f"friction={self.friction}: expected scales >= 0.")
        if not isinstance(self.push_every, int) or self.push_every < 0:
            raise ValueError(f"push_every={self.push_every!r}: expected an integer >= 0 (control steps).")
        for name in ("push_velocity", "observation_noise"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}={value}: expected a finite value >= 0.")

    @property
    def enabled(self) -> bool:
        return self != Robustness()


@dataclass(frozen=True)
class QuadrupedConfig:
    """What :class:`~mol_torchrl.envs.QuadrupedEnv`, the gymnasium env and both simulators share.

    Attributes:
        control_period: seconds per control step: 0.02 (default) or the paper's 0.1.
        timestep: physics timestep in seconds, with the model's ``implicitfast`` integrator (the
            largest stable step: ``benchmarks/timestep_stability.py``); ``control_period`` must be
            a multiple of it.
        episode_steps: control steps before truncation.
        action_scale: radians of position target per unit of action around the standing pose
            (None: the robot's; the env resolves it).
        reset_noise: half-width of the uniform reset noise on joint angles (rad) and all velocities.
        fall_tilt_degrees: a tilt of the base's up axis beyond this ends the episode.
        fall_height: a base below this height (m) ends the episode; a base contact always does
            (None: the robot's).
        robustness: the sim-to-real options (:class:`Robustness`; off by default).
        terrain: a :class:`~mol_torchrl.envs.terrain.TerrainConfig`: a generated heightfield of
            tiles in place of the flat floor (cpu backend); None (default): flat ground.
    """

    control_period: float = 0.02
    timestep: float = 0.005
    episode_steps: int = 400
    action_scale: float | None = None  # None: the robot's (robots.py)
    reset_noise: float = 0.05
    fall_tilt_degrees: float = 60.0
    fall_height: float | None = None  # None: the robot's
    robustness: Robustness = Robustness()
    terrain: TerrainConfig | None = None

    def __post_init__(self):
        self.substeps  # noqa: B018 (validates the period against the timestep)
        if self.terrain is not None and not isinstance(self.terrain, TerrainConfig):
            raise ValueError(f"terrain={self.terrain!r}: expected None (flat ground) or a TerrainConfig.")
        if not isinstance(self.episode_steps, int) or self.episode_steps <= 0:
            raise ValueError(f"episode_steps={self.episode_steps} must be a positive integer.")
        if not 0 < self.fall_tilt_degrees <= 180:
            raise ValueError(f"fall_tilt_degrees={self.fall_tilt_degrees} must lie in (0, 180].")
        for name in ("action_scale", "reset_noise", "fall_height"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}={value}: expected a finite value >= 0.")

    @property
    def substeps(self) -> int:
        return substeps_for(self.control_period, self.timestep)
