"""Robots by name or path: Menagerie's Go2 with its motors made position servos stands, keeps its
scenarios' joints confined and trains; a model whose actuators are not position servos is refused."""

import dataclasses

import mujoco
import numpy as np
import pytest
import torch
from scripts import load

from mol_torchrl.envs import ROBOTS, QuadrupedEnv, get_robot
from mol_torchrl.envs.model import _canonical

ppo_mol = load("recipes/ppo_mol.py")


def test_go2_actuators_become_position_servos_over_the_joint_ranges():
    env = QuadrupedEnv(1, robot="go2", seed=0)
    mj, q = env.quadruped.mj, env.quadruped
    original = mujoco.MjModel.from_xml_path(str(ROBOTS["go2"].model_path))
    kp, kv = ROBOTS["go2"].servo_gains
    for a, j in zip(q.act_idx, mj.actuator_trnid[q.act_idx, 0]):
        assert mj.actuator_gainprm[a, 0] == kp and tuple(mj.actuator_biasprm[a, :3]) == (0.0, -kp, -kv)
        assert np.allclose(mj.actuator_ctrlrange[a], mj.jnt_range[j])  # targets over the joint's range
        assert np.allclose(mj.actuator_forcerange[a], original.actuator_ctrlrange[a])  # the motor's torques
    assert env.config.action_scale == 0.25 and env.nominal_height == ROBOTS["go2"].nominal_height


def test_go2_stands_400_steps_at_its_nominal_height():
    env = QuadrupedEnv(4, robot="go2", seed=0)
    rollout = env.rollout(400, lambda td: td.set("action", torch.zeros(4, 12)), break_when_any_done=False)
    assert not rollout["next", "terminated"].any()  # no fall; step 400 is the truncation
    height = rollout["next", "base_height"][:, -100:]
    assert height.std() < 2e-3 and abs(float(height.mean()) - env.nominal_height) < 5e-3
    up = rollout["next", "up"][:, -1]
    assert (up[:, 2] > 0.99).all()  # upright


@pytest.mark.parametrize("scenario", ["limited", "back", "run"])
def test_go2_scenarios_confine_their_joints_under_random_actions(scenario):
    env = QuadrupedEnv(8, scenario, robot="go2", seed=1)
    rollout = env.rollout(300, break_when_any_done=False)
    q = env.quadruped
    locked = [k for k in range(12) if env.scenario.locks(_canonical(k))]
    assert len(locked) == {"limited": 4, "back": 6, "run": 0}[scenario]
    if locked:
        deviation = (rollout["next", "joint_pos"][..., locked] - torch.tensor(q.stand[locked])).abs().max()
        assert float(deviation) <= env.scenario.lock_radians * 1.01
    assert env.unstable_total == 0


def test_a_model_with_torque_motors_is_refused_naming_them(tmp_path):
    spec = mujoco.MjSpec.from_file(str(ROBOTS["go2"].model_path))
    motor_model = tmp_path / "go2_motors.xml"
    motor_model.write_text(spec.to_xml())
    robot = get_robot("go2")
    with pytest.raises(ValueError, match=r"not position servos: \['FL_hip', 'FL_thigh', 'FL_calf', 'FR_hip'"):
        QuadrupedEnv(1, robot=dataclasses.replace(robot, model_path=motor_model, servo_gains=None))
    with pytest.raises(ValueError, match="robot='cheetah': expected one of"):
        get_robot("cheetah")


def test_the_smoke_preset_trains_go2(tmp_path):
    metrics = ppo_mol.main(["--preset", "smoke", "--robot", "go2", "--episode-steps", "20", "--no-figures",
                            "--out", str(tmp_path)])
    assert metrics["simulations"] == 48 and np.isfinite(metrics["grid_mean_distance"])
    assert (tmp_path / "config.json").read_text().count('"robot": "go2"') == 1


def test_robot_speed_benchmark_times_every_robot_against_the_quadruped():
    """benchmarks/robot_speed.py: one row per robot of ROBOTS, the quadruped at 1.00x (its main in
    this process: an interpreter's imports cost more than the benchmark)."""
    load("benchmarks/report.py")  # the module the benchmark imports as its sibling `report`
    out = load("benchmarks/robot_speed.py").main(["--envs", "2", "--steps", "5", "--rounds", "1", "--no-write"])
    rows = {line.split("|")[1].strip(): line.split("|")[3].strip() for line in out.splitlines()
            if line.startswith("| ") and not line.startswith("| robot")}
    assert set(rows) == set(ROBOTS) and rows["quadruped"] == "1.00x"
    assert all(float(ratio.rstrip("x")) > 0 for ratio in rows.values())
