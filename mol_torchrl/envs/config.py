"""The physics and episode settings of a quadruped env, with their defaults, in one place.

Examples:
    >>> from mol_torchrl.envs import QuadrupedConfig
    >>> QuadrupedConfig().substeps, QuadrupedConfig(control_period=0.1).substeps
    (4, 20)
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def substeps_for(control_period: float, timestep: float) -> int:
    """Physics steps per control step; the period must be a positive multiple of the timestep."""
    if not (math.isfinite(control_period) and math.isfinite(timestep)) or timestep <= 0:
        raise ValueError(f"control_period={control_period}, timestep={timestep}: expected finite positive seconds.")
    substeps = round(control_period / timestep)
    if substeps < 1 or abs(substeps * timestep - control_period) > 1e-9:
        raise ValueError(f"control_period={control_period} must be a positive multiple of timestep={timestep}.")
    return substeps


@dataclass(frozen=True)
class QuadrupedConfig:
    """What :class:`~mol_torchrl.envs.QuadrupedEnv`, the gymnasium env and both simulators share.

    Attributes:
        control_period: seconds per control step: 0.02 (default) or the paper's 0.1.
        timestep: physics timestep in seconds, with the model's ``implicitfast`` integrator (the
            largest stable step: ``benchmarks/timestep_stability.py``); ``control_period`` must be
            a multiple of it.
        episode_steps: control steps before truncation.
        action_scale: radians of position target per unit of action around the standing pose.
        reset_noise: half-width of the uniform reset noise on joint angles (rad) and all velocities.
        fall_tilt_degrees: a tilt of the base's up axis beyond this ends the episode.
        fall_height: a base below this height (m) ends the episode; a base contact always does.
    """

    control_period: float = 0.02
    timestep: float = 0.005
    episode_steps: int = 400
    action_scale: float = 0.5
    reset_noise: float = 0.05
    fall_tilt_degrees: float = 60.0
    fall_height: float = 0.12

    def __post_init__(self):
        self.substeps  # noqa: B018 (validates the period against the timestep)
        if not isinstance(self.episode_steps, int) or self.episode_steps <= 0:
            raise ValueError(f"episode_steps={self.episode_steps} must be a positive integer.")
        if not 0 < self.fall_tilt_degrees <= 180:
            raise ValueError(f"fall_tilt_degrees={self.fall_tilt_degrees} must lie in (0, 180].")
        for name in ("action_scale", "reset_noise", "fall_height"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}={value}: expected a finite value >= 0.")

    @property
    def substeps(self) -> int:
        return substeps_for(self.control_period, self.timestep)
