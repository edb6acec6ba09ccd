"""Scenarios confine what the robot can do: measured under random actions."""

import math

import pytest
import torch

from mol_torchrl.envs import JOINT_NAMES, SCENARIOS, QuadrupedConfig, QuadrupedEnv, Scenario, get_scenario

ONE_DEGREE = math.radians(1.0)


def random_rollout(scenario, steps=150, num_envs=16, control_period=0.02):
    env = QuadrupedEnv(num_envs, scenario, seed=0, config=QuadrupedConfig(control_period=control_period))
    g = torch.Generator().manual_seed(0)
    td = env.reset()
    stand = torch.as_tensor(env.quadruped.stand, dtype=torch.float32)
    joint_pos, applied, actions = [td["joint_pos"]], [], []
    for _ in range(steps):
        td["action"] = torch.rand(num_envs, 12, generator=g) * 2 - 1
        actions.append(td["action"])
        td, nxt = env.step_and_maybe_reset(td)
        joint_pos.append(td["next", "joint_pos"])
        applied.append(td["next", "applied_action"])
        td = nxt
    return env, torch.stack(joint_pos), torch.stack(applied), torch.stack(actions), stand


CONFINED = {
    "limited": lambda name: name.endswith("hip_abduction"),  # the 4 hip abduction joints
    "back": lambda name: name.startswith("H"),  # the 6 hind-leg joints
}


@pytest.mark.parametrize("control_period", [0.02, 0.1])
@pytest.mark.parametrize("scenario, count", [("limited", 4), ("back", 6)])
def test_confined_joints_stay_within_one_degree(scenario, count, control_period):
    env, joint_pos, _, _, stand = random_rollout(scenario, control_period=control_period)
    locked = [k for k, name in enumerate(JOINT_NAMES) if CONFINED[scenario](name)]
    free = [k for k in range(12) if k not in locked]
    offset = (joint_pos - stand).abs()
    assert len(locked) == count
    assert offset[..., locked].max() <= ONE_DEGREE + 1e-6
    assert offset[..., free].max() > math.radians(10)  # the other joints do move
    assert env.unstable_total == 0


def test_run_zeroes_weak_actions():
    _, _, applied, actions, _ = random_rollout("run", steps=60)
    assert ((applied == 0) | (applied.abs() >= 0.6)).all()
    assert (applied == 0).any() and (applied.abs() >= 0.6).any()
    weak = actions.abs() < 0.6
    assert (applied[weak] == 0).all()
    assert torch.equal(applied[~weak], actions[~weak])


def test_nominal_passes_actions_through():
    _, joint_pos, applied, actions, stand = random_rollout("nominal", steps=30)
    assert torch.equal(applied, actions)
    assert (joint_pos - stand).abs()[..., 0].max() > ONE_DEGREE  # abduction moves freely


def test_scenarios_are_named_objects():
    assert set(SCENARIOS) == {"nominal", "limited", "back", "run"}
    assert get_scenario("back") is SCENARIOS["back"]
    custom = Scenario("stiff_knees", locked_joints=(r".*_knee",), lock_degrees=2.0)
    assert get_scenario(custom) is custom
    assert custom.locks("FL_knee") and not custom.locks("FL_hip_flexion")
    expected = r"Unknown scenario 'uphill'; expected one of \['back', 'limited', 'nominal', 'run'\]"
    with pytest.raises(ValueError, match=expected):
        get_scenario("uphill")
    with pytest.raises(ValueError, match="action_deadzone=1.5"):
        Scenario("bad", action_deadzone=1.5)


def test_custom_scenario_runs_in_the_env():
    env, joint_pos, _, _, stand = random_rollout(Scenario("stiff_knees", locked_joints=(r".*_knee",)), steps=40)
    knees = [k for k, name in enumerate(JOINT_NAMES) if name.endswith("knee")]
    assert (joint_pos - stand).abs()[..., knees].max() <= ONE_DEGREE + 1e-6
