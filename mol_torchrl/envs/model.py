"""Loading a 12-DoF quadruped MJCF and resolving the names QuadrupedEnv relies on.

The naming contract (our ``assets/quadruped.xml`` follows it): legs ``FL, FR, HL, HR``; per leg
the joints ``{leg}_hip_abduction``, ``{leg}_hip_flexion``, ``{leg}_knee``, each driven by a
position actuator of the same name; feet geoms ``{leg}_foot``; a free-floating base body; a
standing keyframe. Another model (a Unitree Go2 from MuJoCo Menagerie, say) either follows it or
passes its own names through ``joint_names`` / ``actuator_names`` / ``foot_geoms``.

Every model gets the sensors the env observes (``FEATURE_SENSORS``), appended after its own: a
site at the base's origin carries a velocimeter, a gyro and the world's z axis in the base frame,
then the 12 joints' positions and velocities, the base's up axis and position. MuJoCo computes
them inside its C step, and ``mujoco.batch`` exposes them as one live ``sensordata`` view, so the
features of a step are one gather instead of a quaternion algebra in numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from mol_torchrl.envs.scenarios import Scenario
from mol_torchrl.envs.terrain import Terrain

ASSETS = Path(__file__).parent / "assets"
DEFAULT_MODEL = ASSETS / "quadruped.xml"
LEGS = ("FL", "FR", "HL", "HR")
PARTS = ("hip_abduction", "hip_flexion", "knee")
JOINT_NAMES = tuple(f"{leg}_{part}" for leg in LEGS for part in PARTS)
FOOT_GEOMS = tuple(f"{leg}_foot" for leg in LEGS)
LOCK_DAMPING = 400.0  # N m s / rad on a confined joint: a brake
LOCK_ARMATURE = 1.0  # kg m^2 of reflected inertia on a confined joint


@dataclass
class QuadrupedModel:
    """An MjModel with the indices the env needs, in the canonical joint order.

    ``qpos_idx``/``dof_idx``/``act_idx`` map the canonical order (``JOINT_NAMES``) to the
    model's qpos, qvel and ctrl columns; ``stand`` holds the standing joint angles and
    ``ctrl_low``/``ctrl_high`` the position-target limits, both in canonical order.
    """

    mj: mujoco.MjModel
    joint_names: tuple[str, ...]
    qpos_idx: np.ndarray
    dof_idx: np.ndarray
    act_idx: np.ndarray
    foot_geom_ids: np.ndarray
    base_body_id: int
    stand_qpos: np.ndarray  # full qpos of the standing keyframe
    stand: np.ndarray  # standing joint angles, canonical order
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    joint_low: np.ndarray  # joint ranges, canonical order (-inf/inf where unlimited)
    joint_high: np.ndarray
    keyframe: int
    base_touch_adr: int | None  # sensordata address of a base touch sensor, if any
    feature_adr: int  # sensordata address of the first of FEATURE_SENSORS
    terrain: Terrain | None = None  # the heightfield in place of the flat floor, if any

    @property
    def nominal_height(self) -> float:
        return float(self.stand_qpos[2])


# the sensors added to every model, in sensordata order: (name, size)
FEATURE_SENSORS = (
    ("lin_vel", 3),  # velocimeter at the base: linear velocity in the base frame
    ("ang_vel", 3),  # gyro at the base: angular velocity in the base frame
    ("world_z", 3),  # the world's z axis in the base frame (minus the projected gravity)
    ("joint_pos", 12),  # canonical joint order
    ("joint_vel", 12),
    ("up", 3),  # the base's z axis in the world frame
    ("base_pos", 3),  # the base's origin in the world frame
)
BASE_SITE = "mol_base"


def add_feature_sensors(spec: mujoco.MjSpec, base_body: int, joint_names: Sequence[str]) -> None:
    """Append ``FEATURE_SENSORS`` to ``spec``, on a new site at the origin of body ``base_body``."""
    spec.bodies[base_body].add_site(name=BASE_SITE)
    sensor, obj = mujoco.mjtSensor, mujoco.mjtObj

    def add(name, kind, objtype, objname, **ref):
        spec.add_sensor(name=f"mol_{name}", type=kind, objtype=objtype, objname=objname, **ref)

    add("lin_vel", sensor.mjSENS_VELOCIMETER, obj.mjOBJ_SITE, BASE_SITE)
    add("ang_vel", sensor.mjSENS_GYRO, obj.mjOBJ_SITE, BASE_SITE)
    add("world_z", sensor.mjSENS_FRAMEZAXIS, obj.mjOBJ_BODY, "world", reftype=obj.mjOBJ_SITE, refname=BASE_SITE)
    for kind, part in ((sensor.mjSENS_JOINTPOS, "pos"), (sensor.mjSENS_JOINTVEL, "vel")):
        for joint in joint_names:
            add(f"{joint}_{part}", kind, obj.mjOBJ_JOINT, joint)
    add("up", sensor.mjSENS_FRAMEZAXIS, obj.mjOBJ_SITE, BASE_SITE)
    add("base_pos", sensor.mjSENS_FRAMEPOS, obj.mjOBJ_SITE, BASE_SITE)


def _ids(model: mujoco.MjModel, obj: mujoco.mjtObj, names: Sequence[str], what: str) -> np.ndarray:
    ids = [mujoco.mj_name2id(model, obj, name) for name in names]
    missing = [name for name, i in zip(names, ids) if i < 0]
    if missing:
        raise ValueError(f"The model has no {what} named {missing}; expected {list(names)}.")
    return np.asarray(ids)


def load_quadruped(
    model_path: str | Path | None = None,
    *,
    scenario: Scenario,
    timestep: float | None = None,
    joint_names: Sequence[str] | None = None,
    actuator_names: Sequence[str] | None = None,
    foot_geoms: Sequence[str] | None = None,
    keyframe: str | int = "stand",
    servo_gains: tuple[float, float] | None = None,
    terrain: Terrain | None = None,
) -> QuadrupedModel:
    """Compile the MJCF at ``model_path`` (default: ours) and resolve its joints for the env.

    ``scenario`` confines its locked joints: their range becomes +-lock around the standing angle,
    enforced by a stiff joint limit and by clipping the position target to the same range.
    The env's actions are position targets, so the 12 actuators must be position servos; a model
    with torque motors (Menagerie's Go2) is refused, naming them, unless ``servo_gains`` = (kp
    in N m/rad, kv in N m s/rad) turns them into servos whose targets span the joint's range and
    whose force is clipped to the motor's torque range. ``terrain`` (a generated
    :class:`~mol_torchrl.envs.terrain.Terrain`) replaces the model's flat floor by its heightfield.
    """
    path = Path(model_path) if model_path is not None else DEFAULT_MODEL
    if not path.is_file():
        raise FileNotFoundError(f"model_path={str(path)!r} is not a file; expected an MJCF (.xml).")
    spec = mujoco.MjSpec.from_file(str(path))
    mj = spec.compile()
    if mj.nu != 12:
        raise ValueError(f"The model at {str(path)!r} has {mj.nu} actuators; expected 12 (a 12-DoF quadruped).")
    if mj.njnt < 1 or mj.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
        raise ValueError(f"The model at {str(path)!r} must start with a free joint on its base body.")
    if timestep is not None:
        if timestep <= 0:
            raise ValueError(f"timestep={timestep} must be > 0 seconds.")
        spec.option.timestep = timestep

    joint_names = tuple(joint_names or JOINT_NAMES)
    if len(joint_names) != 12:
        raise ValueError(f"joint_names has {len(joint_names)} names; expected 12.")
    actuator_names = tuple(actuator_names or joint_names)
    _ids(mj, mujoco.mjtObj.mjOBJ_JOINT, joint_names, "joint")  # every name resolves, before the spec uses them
    acts = _ids(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator_names, "actuator")
    if servo_gains is not None:
        _make_position_servos(spec, mj, actuator_names, acts, servo_gains)
        mj = spec.compile()
    not_servos = [name for name, a in zip(actuator_names, acts) if not _is_position_servo(mj, a)]
    if not_servos:
        raise ValueError(f"The model at {str(path)!r} has actuators that are not position servos: {not_servos} "
                         "(expected gain fixed kp, bias affine (0, -kp, -kv) on a joint, as MJCF's <position>); "
                         "pass servo_gains=(kp, kv) to turn torque motors into servos.")
    sensors_before = mj.nsensordata
    add_feature_sensors(spec, int(mj.jnt_bodyid[0]), joint_names)
    if terrain is not None:
        terrain.attach(spec)
    mj = spec.compile()
    joints = _ids(mj, mujoco.mjtObj.mjOBJ_JOINT, joint_names, "joint")
    feet = _ids(mj, mujoco.mjtObj.mjOBJ_GEOM, tuple(foot_geoms or FOOT_GEOMS), "foot geom")

    key = keyframe if isinstance(keyframe, int) else mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_KEY, keyframe)
    if not 0 <= key < mj.nkey:
        raise ValueError(f"The model has no keyframe {keyframe!r}; it has {mj.nkey} keyframes.")
    stand_qpos = mj.key_qpos[key].copy()
    qpos_idx = mj.jnt_qposadr[joints]
    stand = stand_qpos[qpos_idx].copy()
    ctrl_low = mj.actuator_ctrlrange[acts, 0].copy()
    ctrl_high = mj.actuator_ctrlrange[acts, 1].copy()
    unlimited = mj.actuator_ctrllimited[acts] == 0
    ctrl_low[unlimited], ctrl_high[unlimited] = -np.inf, np.inf

    for k, (name, j) in enumerate(zip(joint_names, joints)):
        if not scenario.locks(_canonical(k)) and not scenario.locks(name):
            continue
        low, high = stand[k] - scenario.lock_radians, stand[k] + scenario.lock_radians
        mj.jnt_range[j] = (low, high)
        mj.jnt_limited[j] = 1
        # MuJoCo's limits are soft: under impacts a joint overshoots them by about a degree. So the
        # stop acts from half the lock inside the range (margin), as stiff as this timestep allows,
        # and a brake (damping, reflected inertia) slows the joint: measured under random actions
        # (tests/test_scenarios.py), no confined joint leaves the range.
        mj.jnt_margin[j] = scenario.lock_radians / 2
        mj.jnt_solref[j] = (2 * mj.opt.timestep, 1.0)
        mj.dof_damping[mj.jnt_dofadr[j]] = LOCK_DAMPING
        mj.dof_armature[mj.jnt_dofadr[j]] = LOCK_ARMATURE
        ctrl_low[k], ctrl_high[k] = low, high

    limited = mj.jnt_limited[joints] == 1
    joint_low = np.where(limited, mj.jnt_range[joints, 0], -np.inf)
    joint_high = np.where(limited, mj.jnt_range[joints, 1], np.inf)
    touch = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SENSOR, "base_touch")
    return QuadrupedModel(
        mj=mj,
        joint_names=joint_names,
        qpos_idx=qpos_idx,
        dof_idx=mj.jnt_dofadr[joints],
        act_idx=acts,
        foot_geom_ids=feet,
        base_body_id=int(mj.jnt_bodyid[0]),
        stand_qpos=stand_qpos,
        stand=stand,
        ctrl_low=ctrl_low,
        ctrl_high=ctrl_high,
        joint_low=joint_low,
        joint_high=joint_high,
        keyframe=int(key),
        base_touch_adr=int(mj.sensor_adr[touch]) if touch >= 0 else None,
        feature_adr=int(sensors_before),
        terrain=terrain,
    )


def _is_position_servo(mj: mujoco.MjModel, a: int) -> bool:
    kp = mj.actuator_gainprm[a, 0]
    return bool(mj.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
                and mj.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
                and mj.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
                and kp > 0 and mj.actuator_biasprm[a, 0] == 0 and mj.actuator_biasprm[a, 1] == -kp)


def _make_position_servos(spec: mujoco.MjSpec, mj: mujoco.MjModel, names: Sequence[str], ids: np.ndarray,
                          gains: tuple[float, float]) -> None:
    """Torque motors -> position servos (kp, kv): targets over the joint's range, force clipped to
    the motor's former control (torque) range."""
    kp, kv = (float(g) for g in gains)
    if not (np.isfinite(kp) and kp > 0 and np.isfinite(kv) and kv >= 0):
        raise ValueError(f"servo_gains={gains}: expected (kp > 0, kv >= 0), finite.")
    for name, a in zip(names, ids):
        actuator = spec.actuator(name)
        torque = mj.actuator_ctrlrange[a].copy() if mj.actuator_ctrllimited[a] else mj.actuator_forcerange[a].copy()
        actuator.set_to_position(kp=kp, kv=kv)
        joint = mj.actuator_trnid[a, 0]
        if mj.jnt_limited[joint]:  # targets over the joint's range
            actuator.ctrlrange, actuator.ctrllimited = mj.jnt_range[joint].copy(), mujoco.mjtLimited.mjLIMITED_TRUE
        if np.all(np.isfinite(torque)) and torque[1] > torque[0]:
            actuator.forcerange, actuator.forcelimited = torque, mujoco.mjtLimited.mjLIMITED_TRUE


def _canonical(k: int) -> str:
    """The canonical name of the k-th joint, so that scenarios match any model's joints."""
    return JOINT_NAMES[k]
