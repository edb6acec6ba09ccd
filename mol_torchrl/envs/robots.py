"""The robots the env knows by name, each a model with the constants that belong to it.

A :class:`Robot` is a 12-DoF MJCF, the names that map it onto the env's canonical joint order
(``envs/model.py``), and its robot-specific constants: the action scale, the fall height and the
height the tracking reward holds the base at. ``"quadruped"`` is the project's own model;
``"go2"`` is MuJoCo Menagerie's Unitree Go2, shipped trimmed of its visual meshes
(``assets/go2/go2.xml`` says what changed), its torque motors turned into position servos at
load with MuJoCo Playground's Go1 joystick gains (kp 35 N m/rad, kv 0.5 N m s/rad). Any other
MJCF by path: :func:`get_robot` gives it the canonical names, the default action scale (0.5) and
fall height (0.12 m), and the reward's height from the model (the keyframe's base height).

Examples:
    >>> from mol_torchrl.envs.robots import get_robot
    >>> go2 = get_robot("go2")
    >>> go2.servo_gains, go2.action_scale, go2.keyframe
    ((35.0, 0.5), 0.25, 'home')
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from mol_torchrl.envs.config import QuadrupedConfig
from mol_torchrl.envs.model import ASSETS, DEFAULT_MODEL

_GO2_LEGS, _GO2_PARTS = ("FL", "FR", "RL", "RR"), ("hip", "thigh", "calf")  # Go2's names, canonical order


@dataclass(frozen=True)
class Robot:
    """A 12-DoF quadruped MJCF and its constants.

    Attributes:
        model_path: the MJCF.
        joint_names, actuator_names, foot_geoms: the model's names in canonical order
            (FL, FR, HL, HR x hip abduction, hip flexion, knee); ``None``: the canonical names.
        keyframe: the standing keyframe.
        servo_gains: (kp, kv) turning torque motors into position servos; ``None``: the model's
            actuators are position servos already (or it is refused).
        action_scale: radians of position target per unit of action around the standing pose.
        fall_height: a base below this height (m) ends the episode.
        nominal_height: the base height (m) the reward's height penalty measures from; ``None``:
            the keyframe's.
    """

    name: str
    model_path: Path
    joint_names: tuple[str, ...] | None = None
    actuator_names: tuple[str, ...] | None = None
    foot_geoms: tuple[str, ...] | None = None
    keyframe: str = "stand"
    servo_gains: tuple[float, float] | None = None
    action_scale: float = 0.5
    fall_height: float = 0.12
    nominal_height: float | None = None


ROBOTS = {
    # base 0.30 m in the keyframe, 0.28 m once settled on its feet (the reward's height since the start)
    "quadruped": Robot("quadruped", DEFAULT_MODEL, nominal_height=0.28),
    # Menagerie's Go2 (15.2 kg), keyframe base at 0.27 m; under the stand targets and these gains it settles
    # at 0.233 m (tests/test_robots.py), the reward's height; action scale 0.25 rad as legged_gym's Go2
    "go2": Robot(
        "go2",
        ASSETS / "go2" / "go2.xml",
        joint_names=tuple(f"{leg}_{part}_joint" for leg in _GO2_LEGS for part in _GO2_PARTS),
        actuator_names=tuple(f"{leg}_{part}" for leg in _GO2_LEGS for part in _GO2_PARTS),
        foot_geoms=_GO2_LEGS,
        keyframe="home",
        servo_gains=(35.0, 0.5),
        action_scale=0.25,
        fall_height=0.12,
        nominal_height=0.233,
    ),
}


def get_robot(robot: str | Path | Robot) -> Robot:
    """A :class:`Robot` by name (``ROBOTS``), a path to an MJCF that follows the naming contract,
    or a :class:`Robot` itself."""
    if isinstance(robot, Robot):
        return robot
    if str(robot) in ROBOTS:
        return ROBOTS[str(robot)]
    path = Path(robot)
    if path.suffix.lower() in (".xml", ".mjcf") or path.is_file():
        return Robot(path.stem, path)
    raise ValueError(f"robot={str(robot)!r}: expected one of {sorted(ROBOTS)} or the path of an MJCF (.xml).")


def robot_and_config(robot: str | Path | Robot, model_path: str | Path | None = None, *,
                     action_scale: float | None = None, fall_height: float | None = None,
                     **fields) -> tuple[Robot, QuadrupedConfig]:
    """The robot (:func:`get_robot`; ``model_path``, if given, replaces its model file but keeps its
    names and constants) and the :class:`QuadrupedConfig` of ``fields``, whose robot-specific
    constants left as None (``action_scale``, ``fall_height``) are the robot's."""
    robot = get_robot(robot)
    if model_path is not None:
        robot = dataclasses.replace(robot, model_path=Path(model_path))
    config = QuadrupedConfig(action_scale=robot.action_scale if action_scale is None else action_scale,
                             fall_height=robot.fall_height if fall_height is None else fall_height,
                             **{k: v for k, v in fields.items() if v is not None})
    return robot, config
