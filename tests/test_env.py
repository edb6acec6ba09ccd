"""QuadrupedEnv: specs, resets, seeding, stability, instability handling and input errors."""

import dataclasses
import re

import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from mol_torchrl.envs import OBSERVATION_DIM, SCENARIOS, QuadrupedConfig, QuadrupedEnv, Robot, get_robot


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
@pytest.mark.parametrize("num_envs", [1, 5])
def test_check_env_specs(scenario, num_envs):
    env = QuadrupedEnv(num_envs, scenario, seed=0)
    check_env_specs(env)
    td = env.reset()
    assert td["observation"].shape == (num_envs, OBSERVATION_DIM)
    assert td["velocity"].shape == (num_envs, 3)


def test_paper_control_period_has_20_substeps():
    env = QuadrupedEnv(2, config=QuadrupedConfig(control_period=0.1))
    assert env.sim.substeps == 20 and env.physics_dt == 0.005
    check_env_specs(env)


def test_partial_reset_leaves_other_envs_bit_identical(rng):
    env = QuadrupedEnv(6, seed=1)
    td = env.reset()
    for _ in range(20):
        td["action"] = torch.rand(6, 12, generator=rng) * 0.4 - 0.2
        _, td = env.step_and_maybe_reset(td)
    qpos, qvel, last = env.sim.qpos.copy(), env.sim.qvel.copy(), env.sim.last_action.copy()
    mask = torch.tensor([False, True, False, False, True, False]).unsqueeze(-1)
    out = env.reset(td.clone().set("_reset", mask))
    keep = ~mask.squeeze(-1).numpy()
    assert np.array_equal(env.sim.qpos[keep], qpos[keep])
    assert np.array_equal(env.sim.qvel[keep], qvel[keep])
    assert np.array_equal(env.sim.last_action[keep], last[keep])
    # the reset envs are back at the standing keyframe, up to the reset noise
    stand = env.quadruped.stand_qpos
    assert np.abs(env.sim.qpos[~keep] - stand).max() <= env.config.reset_noise + 1e-12
    assert not np.array_equal(env.sim.qpos[~keep], qpos[~keep])
    assert torch.equal(out["observation"][torch.from_numpy(keep)], td["observation"][torch.from_numpy(keep)])


def test_seeding_reproduces_resets_and_rollouts():
    def rollout(seed):
        env = QuadrupedEnv(3, seed=seed)
        torch.manual_seed(0)
        return env.rollout(30, break_when_any_done=False)

    a, b, c = rollout(7), rollout(7), rollout(8)
    assert torch.equal(a["observation"], b["observation"])
    assert torch.equal(a["next", "observation"], b["next", "observation"])
    assert not torch.equal(a["observation"][:, 0], c["observation"][:, 0])


def test_features_from_sensors_equal_the_state_by_hand():
    """The sensor-read features against a second computation from qpos/qvel (quaternion algebra)."""
    from mol_torchrl.envs.physics import COLUMNS

    env = QuadrupedEnv(6, seed=0)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(60):  # flailing: tilted bases, fast joints, a fall or two
        env.sim.step(rng.uniform(-1, 1, (6, 12)))
    block = env.sim.features_block()
    q, v, m = env.sim.qpos, env.sim.qvel, env.quadruped
    w, x, y, z = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
    rot = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                    np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                    np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)
    lin_vel = np.einsum("nji,nj->ni", rot, v[:, :3])  # R^T v: world -> base frame
    expected = {
        "lin_vel": lin_vel, "ang_vel": v[:, 3:6], "projected_gravity": -rot[:, 2, :],
        "joint_offset": q[:, m.qpos_idx] - m.stand, "joint_vel": v[:, m.dof_idx], "last_action": env.sim.last_action,
        "velocity": np.concatenate([lin_vel[:, :2], v[:, 5:6]], 1), "base_height": q[:, 2:3], "up": rot[:, :, 2],
        "joint_pos": q[:, m.qpos_idx],
    }
    assert set(expected) == set(COLUMNS)
    for name, cols in COLUMNS.items():
        np.testing.assert_allclose(block[:, cols], expected[name], atol=2e-6, err_msg=name)
    assert np.abs(lin_vel).max() > 0.1 and np.abs(v[:, m.dof_idx]).max() > 1  # the check is not of a robot at rest


def test_standing_pose_stays_up_for_a_whole_episode():
    env = QuadrupedEnv(64, seed=0)
    td = env.reset()
    td["action"] = torch.zeros(64, 12)
    heights = []
    for _ in range(env.episode_steps - 1):
        env.step(td)
        nxt = td["next"]
        assert not nxt["done"].any(), "a standing robot fell or was truncated early"
        heights.append(nxt["base_height"])
        td = td.set("observation", nxt["observation"])
    td = env.step(td)
    assert td["next", "truncated"].all() and not td["next", "terminated"].any()
    heights = torch.cat(heights)
    assert torch.isfinite(heights).all() and heights.min() > 0.25
    assert np.isfinite(env.sim.qpos).all() and np.isfinite(env.sim.qvel).all()
    assert env.unstable_total == 0


def test_a_tipped_over_robot_terminates():
    env = QuadrupedEnv(3, seed=0)
    td = env.reset()
    env.sim.qpos[1, 3:7] = (np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0)  # rolled 90 degrees
    env.sim.forward()
    td["action"] = torch.zeros(3, 12)
    nxt = env.step(td)["next"]
    assert nxt["terminated"].squeeze(-1).tolist() == [False, True, False]
    assert nxt["done"].squeeze(-1).tolist() == [False, True, False]
    assert abs(float(nxt["up"][1, 2])) < 0.2


def test_random_actions_make_robots_fall():
    env = QuadrupedEnv(16, seed=0, config=QuadrupedConfig(control_period=0.1))
    torch.manual_seed(0)
    td = env.rollout(100, break_when_any_done=False)
    assert td["next", "terminated"].any()
    assert not (td["next", "truncated"] & td["next", "terminated"]).any()


def test_unstable_simulation_is_reset_counted_and_truncated():
    env = QuadrupedEnv(4, seed=0)
    td = env.reset()
    td["action"] = torch.zeros(4, 12)
    env.sim.qvel[2, 7] = np.nan  # break simulation 2 (no forward(): the step's own checks must catch it)
    td = env.step(td)
    nxt = td["next"]
    assert nxt["unstable"].squeeze(-1).tolist() == [False, False, True, False]
    assert nxt["truncated"].squeeze(-1).tolist() == [False, False, True, False]
    assert not nxt["terminated"].any()
    assert env.unstable_total == 1
    assert torch.isfinite(nxt["observation"]).all()
    assert np.isfinite(env.sim.qpos).all() and np.isfinite(env.sim.qvel).all()
    # the run goes on: a rollout after it is healthy
    env.rollout(10, break_when_any_done=False)


def test_exploding_physics_inside_a_rollout_never_stops_it():
    env = QuadrupedEnv(8, seed=0)
    env.sim.batch.expand("opt.timestep")[:] = 0.2  # far past stable: simulations blow up
    torch.manual_seed(0)
    td = env.rollout(50, break_when_any_done=False)
    assert env.unstable_total > 0
    assert td["next", "unstable"].sum() == env.unstable_total
    assert torch.isfinite(td["next", "observation"]).all()


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: QuadrupedEnv(scenario="sideways"), "Unknown scenario 'sideways'"),
        (lambda: QuadrupedEnv(num_envs=0), "num_envs=0"),
        (lambda: QuadrupedEnv(num_envs=-3), "num_envs=-3"),
        (lambda: QuadrupedEnv(config=QuadrupedConfig(control_period=0.021)), "multiple of timestep"),
        (lambda: QuadrupedEnv(robot="/nonexistent.xml"), "is not a file"),
        (lambda: QuadrupedEnv(config=QuadrupedConfig(fall_tilt_degrees=0)), "fall_tilt_degrees=0"),
        (lambda: QuadrupedEnv(control_periods=0.1), "got an unexpected keyword argument 'control_periods'"),
    ],
    ids=["scenario", "no-envs", "negative-envs", "control-period", "robot-path", "fall-tilt", "unknown-keyword"],
)
def test_bad_arguments_are_refused_clearly(make, message):
    with pytest.raises((ValueError, FileNotFoundError, TypeError), match=message):
        make()


def test_the_keywords_before_config_still_work_and_warn():
    """``QuadrupedEnv(4, control_period=0.1, model_path=...)`` (the signature before ``config=`` and
    ``robot=``): the same env as the new spelling, with a DeprecationWarning naming it; the gym env too."""
    from mol_torchrl.envs import QuadrupedGymEnv
    from mol_torchrl.envs.model import DEFAULT_MODEL

    with pytest.warns(DeprecationWarning, match=r"QuadrupedEnv\(control_period=..., model_path=...\) is deprecated"):
        old = QuadrupedEnv(4, control_period=0.1, model_path=DEFAULT_MODEL, seed=0)
    robot = dataclasses.replace(get_robot("quadruped"), model_path=DEFAULT_MODEL)  # the warning's spelling
    new = QuadrupedEnv(4, robot=robot, config=QuadrupedConfig(control_period=0.1), seed=0)
    assert old.config == new.config and old.robot == new.robot and old.nominal_height == new.nominal_height
    torch.manual_seed(0)
    a = old.rollout(5, break_when_any_done=False)
    torch.manual_seed(0)
    b = new.rollout(5, break_when_any_done=False)
    assert torch.equal(a["next", "observation"], b["next", "observation"])
    bare = QuadrupedEnv(1, robot=DEFAULT_MODEL)  # a bare MJCF: the keyframe's height, as the warning says
    assert bare.nominal_height != old.nominal_height == 0.28
    with pytest.warns(DeprecationWarning, match=r"QuadrupedGymEnv\(episode_steps=...\) is deprecated"):
        gym_env = QuadrupedGymEnv(episode_steps=7)
    assert gym_env.config == QuadrupedGymEnv(config=QuadrupedConfig(episode_steps=7)).config


def test_model_with_other_than_12_actuators_is_refused(tmp_path):
    from mol_torchrl.envs.model import DEFAULT_MODEL

    xml = DEFAULT_MODEL.read_text()
    start = xml.index('    <position name="HR_knee"')
    end = xml.index("\n", start) + 1
    path = tmp_path / "eleven.xml"
    xml = xml[:start] + xml[end:]
    xml = re.sub(r'\s+ctrl="[^"]*"', "", xml)  # the keyframe's 12 controls would not compile
    path.write_text(xml)
    with pytest.raises(ValueError, match="has 11 actuators; expected 12"):
        QuadrupedEnv(1, robot=path)


def test_bad_actions_are_refused_clearly():
    env = QuadrupedEnv(3)
    td = env.reset()
    td["action"] = torch.zeros(3, 11)
    with pytest.raises(ValueError, match=r"action has shape \(3, 11\); expected \(3, 12\)"):
        env._step(td)
    action = torch.zeros(3, 12)
    action[1, 4] = float("nan")
    td["action"] = action
    with pytest.raises(ValueError, match=r"NaN or inf values in envs \[1\]"):
        env.step(td)


def test_other_model_through_a_joint_mapping(tmp_path):
    """Any 12-DoF quadruped MJCF works given its names: rename every joint, actuator and foot."""
    from mol_torchrl.envs.model import DEFAULT_MODEL, FOOT_GEOMS, JOINT_NAMES

    xml = DEFAULT_MODEL.read_text()
    joints = [f"j{k}" for k in range(12)]
    for old, new in zip(JOINT_NAMES, joints):
        xml = xml.replace(f'"{old}"', f'"{new}"')
    feet = [f"toe{k}" for k in range(4)]
    for old, new in zip(FOOT_GEOMS, feet):
        xml = xml.replace(f'"{old}"', f'"{new}"')
    xml = xml.replace('name="stand"', 'name="home"')
    path = tmp_path / "renamed.xml"
    path.write_text(xml)
    with pytest.raises(ValueError, match="no joint named"):
        QuadrupedEnv(2, robot=path)
    robot = Robot("renamed", path, joint_names=tuple(joints), foot_geoms=tuple(feet), keyframe="home")
    env = QuadrupedEnv(2, "limited", robot=robot, seed=0)
    check_env_specs(env)
    ref = QuadrupedEnv(2, "limited", seed=0)
    env.set_seed(0)  # check_env_specs drew reset noise from env's generator
    torch.manual_seed(0)
    a = env.rollout(20, break_when_any_done=False)
    torch.manual_seed(0)
    b = ref.rollout(20, break_when_any_done=False)
    assert torch.equal(a["next", "observation"], b["next", "observation"])


def test_a_simulator_refuses_a_config_the_robot_has_not_resolved():
    """``QuadrupedConfig()`` leaves the action scale and fall height to the robot: a simulator built
    on it directly is refused, naming ``resolve``; resolved, it steps."""
    from mol_torchrl.envs import get_scenario, load_quadruped, make_simulator, resolve

    model = load_quadruped(scenario=get_scenario("nominal"))
    with pytest.raises(ValueError, match=r"action_scale=None, fall_height=None.*resolve\(robot, config\)"):
        make_simulator("cpu", model, 2, get_scenario("nominal"), QuadrupedConfig(), device="cpu", seed=0, nthread=1)
    _, config = resolve("quadruped", QuadrupedConfig())
    assert (config.action_scale, config.fall_height) == (0.5, 0.12)
    make_simulator("cpu", model, 2, get_scenario("nominal"), config, device="cpu", seed=0, nthread=1).reset()
