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
import warnings
from dataclasses import dataclass
from pathlib import Path

from mol_torchrl.envs.config import QuadrupedConfig
from mol_torchrl.envs.model import ASSETS, DEFAULT_MODEL, load_quadruped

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
    raise ValueError(f"robot={str(robot)!r}: expected one of {', '.join(sorted(ROBOTS))} "
                     "or the path of an MJCF (.xml).")


# the constructor keywords of the envs before ``config=`` and ``robot=`` held them (deprecated)
LEGACY_CONFIG_KEYWORDS = ("control_period", "timestep", "episode_steps", "action_scale", "reset_noise",
                          "fall_tilt_degrees", "fall_height", "robustness")
LEGACY_ROBOT_KEYWORDS = ("model_path", "joint_names", "actuator_names", "foot_geoms", "keyframe")


def resolve(robot: str | Path | Robot, config: QuadrupedConfig | None, owner: str = "QuadrupedEnv",
            legacy: dict | None = None, stacklevel: int = 3) -> tuple[Robot, QuadrupedConfig]:
    """The robot (:func:`get_robot`) and ``config`` (default: ``QuadrupedConfig()``) with the
    robot's own constants where the config leaves them None (``action_scale``, ``fall_height``).

    ``legacy``: the keywords the envs took before (``control_period=0.1``, ``model_path=...``),
    folded into the config and the robot with a ``DeprecationWarning`` naming the new spelling."""
    robot, config = get_robot(robot), config or QuadrupedConfig()
    if legacy:
        unknown = sorted(set(legacy) - set(LEGACY_CONFIG_KEYWORDS) - set(LEGACY_ROBOT_KEYWORDS))
        if unknown:
            # Python's own wording, which callers match (TorchRL's GymEnv retries without ``frameskip``)
            raise TypeError(f"{owner}() got an unexpected keyword argument {unknown[0]!r}"
                            + (f" (and {unknown[1:]})" if len(unknown) > 1 else ""))
        given = {k: v for k, v in legacy.items() if v is not None}
        into_config = {k: v for k, v in given.items() if k in LEGACY_CONFIG_KEYWORDS}
        into_robot = {k: v for k, v in given.items() if k in LEGACY_ROBOT_KEYWORDS}
        if given:
            warnings.warn(f"{owner}({', '.join(f'{k}=...' for k in given)}) is deprecated: pass "
                          "config=QuadrupedConfig(...) for the settings and robot=... for the model (model_path=P "
                          "with the robot's constants: robot=dataclasses.replace(get_robot(name), model_path=P); "
                          "robot=P alone is a bare MJCF with the default constants and its keyframe's height); the "
                          "keywords may go after 0.2.0.", DeprecationWarning, stacklevel=stacklevel)
        config = dataclasses.replace(config, **into_config)
        if "model_path" in into_robot:
            into_robot["model_path"] = Path(into_robot["model_path"])
        robot = dataclasses.replace(robot, **{k: tuple(v) if k.endswith("names") or k == "foot_geoms" else v
                                              for k, v in into_robot.items()})
    return robot, dataclasses.replace(
        config, action_scale=robot.action_scale if config.action_scale is None else config.action_scale,
        fall_height=robot.fall_height if config.fall_height is None else config.fall_height)


def load_robot(robot: Robot, scenario, config: QuadrupedConfig, terrain=None):
    """The :class:`~mol_torchrl.envs.model.QuadrupedModel` of ``robot`` in ``scenario`` at the
    config's timestep (what both envs simulate), on ``terrain`` (a generated
    :class:`~mol_torchrl.envs.terrain.Terrain`) if given, else on the model's flat floor."""
    return load_quadruped(robot.model_path, scenario=scenario, timestep=config.timestep, joint_names=robot.joint_names,
                          actuator_names=robot.actuator_names, foot_geoms=robot.foot_geoms, keyframe=robot.keyframe,
                          servo_gains=robot.servo_gains, terrain=terrain)
