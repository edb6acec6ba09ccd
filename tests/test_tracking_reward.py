"""The tracking reward against hand-computed values, and its properties."""

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from mol_torchrl.task import TrackingRewardConfig, normalized_reward, reward_terms, tracking_reward

CFG = TrackingRewardConfig()  # exponent 2, command scale 1, nominal height 0.28
UP = torch.tensor([[0.0, 0.0, 1.0]])
H = torch.tensor([[0.28]])
QD0 = torch.zeros(1, 12)


def positive(c, v, cfg=CFG):
    terms = reward_terms(torch.tensor([c]), torch.tensor([v]), UP, H, QD0, cfg)
    return {k: float(terms[k]) for k in ("angle", "magnitude", "positive", "negative", "reward")}


def test_eq1_normalisation_by_hand():
    v = torch.tensor([0.25, 0.5, 2.0, -1.0])
    assert torch.allclose(normalized_reward(v, 0.0, 1.0, 2.0, invert=False), torch.tensor([0.0625, 0.25, 1.0, 0.0]))
    assert torch.allclose(normalized_reward(v, 0.0, 1.0, 2.0, invert=True), torch.tensor([0.5625, 0.25, 0.0, 1.0]))
    assert torch.allclose(normalized_reward(v, 0.0, 2.0, 1.0, invert=True), torch.tensor([0.875, 0.75, 0.0, 1.0]))
    with pytest.raises(ValueError, match="high > low; got low=1.0, high=1.0"):
        normalized_reward(v, 1.0, 1.0, 2.0, invert=False)


def test_perfect_tracking_gives_the_largest_positive_part():
    p = positive([0.5, -0.3, 0.2], [0.5, -0.3, 0.2])
    assert p["angle"] == pytest.approx(1.0) and p["magnitude"] == pytest.approx(1.0)
    assert p["positive"] == pytest.approx(2.0) and p["reward"] == pytest.approx(2.0)


def test_hand_computed_cases():
    # orthogonal, same magnitude: angle pi/2 -> (1 - 1/2)^2; magnitudes equal -> 1
    assert positive([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])["positive"] == pytest.approx(0.25 + 1.0)
    # aligned, half the speed: angle 0 -> 1; gap 0.5 over sqrt(3) -> (1 - 0.5/sqrt(3))^2
    assert positive([1.0, 0.0, 0.0], [0.5, 0.0, 0.0])["magnitude"] == pytest.approx((1 - 0.5 / math.sqrt(3)) ** 2)
    # exponent 1 makes the terms linear
    lin = TrackingRewardConfig(exponent=1.0)
    assert positive([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], lin)["angle"] == pytest.approx(0.5)


def test_opposite_direction_gives_the_smallest_positive_part_at_equal_speed():
    c = torch.tensor([[0.6, 0.0, 0.0]]).expand(64, 3)
    angles = torch.linspace(0, math.pi, 64)
    v = 0.6 * torch.stack((torch.cos(angles), torch.sin(angles), torch.zeros(64)), dim=-1)
    p = reward_terms(c, v, UP.expand(64, 3), H.expand(64, 1), QD0.expand(64, 12))["positive"].squeeze(-1)
    assert p[0] == pytest.approx(2.0, abs=1e-5) and p[-1] == pytest.approx(1.0, abs=1e-5)
    assert (p[1:] <= p[:-1] + 1e-6).all()  # decreasing with the angle
    assert positive([0.6, 0, 0], [-0.6, 0, 0])["angle"] == pytest.approx(0.0, abs=1e-6)


def test_zero_command_and_zero_velocity():
    # standing still when asked to: perfect
    assert positive([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])["positive"] == pytest.approx(2.0)
    # a zero command: the angle term equals the magnitude term
    p = positive([0.0, 0.0, 0.0], [0.3, 0.0, 0.0])
    assert p["angle"] == pytest.approx(p["magnitude"]) == pytest.approx((1 - 0.3 / math.sqrt(3)) ** 2)
    # no motion under a non-zero command: orthogonal (pi/2), and the magnitude gap |c|
    p = positive([1.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert p["angle"] == pytest.approx(0.25) and p["magnitude"] == pytest.approx((1 - 1 / math.sqrt(3)) ** 2)


def test_penalties_are_zero_standing_and_negative_otherwise():
    zero = reward_terms(torch.zeros(1, 3), torch.zeros(1, 3), UP, H, QD0)
    for name in ("upright", "height", "joint_velocity", "negative"):
        assert float(zero[name]) == 0.0
    tipped = reward_terms(torch.zeros(1, 3), torch.zeros(1, 3), torch.tensor([[1.0, 0.0, 0.0]]), H, QD0)
    assert float(tipped["upright"]) == pytest.approx(-1.0)
    low = reward_terms(torch.zeros(1, 3), torch.zeros(1, 3), UP, torch.tensor([[0.23]]), QD0)
    assert float(low["height"]) == pytest.approx(-(0.05 / 0.1) ** 2)
    fast = reward_terms(torch.zeros(1, 3), torch.zeros(1, 3), UP, H, torch.full((1, 12), 5.0))
    assert float(fast["joint_velocity"]) == pytest.approx(-0.25)


@settings(max_examples=200, deadline=None)
@given(
    c=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    v=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    up=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    h=st.floats(0, 1),
    qd=st.floats(-50, 50),
)
def test_reward_properties(c, v, up, h, qd):
    terms = reward_terms(
        torch.tensor([c]), torch.tensor([v]), torch.tensor([up]), torch.tensor([[h]]), torch.full((1, 12), qd)
    )
    for name in ("angle", "magnitude"):
        assert 0.0 <= float(terms[name]) <= 1.0
    for name in ("upright", "height", "joint_velocity"):
        assert -1.0 <= float(terms[name]) <= 0.0
    assert float(terms["positive"]) == pytest.approx(float(terms["angle"] + terms["magnitude"]))
    # the total never goes below 0: falling, which ends the episode, never pays
    assert float(terms["reward"]) == pytest.approx(max(0.0, float(terms["positive"] + terms["negative"])), abs=1e-6)


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="exponent=0"):
        TrackingRewardConfig(exponent=0)
    with pytest.raises(ValueError, match="command_scale"):
        TrackingRewardConfig(command_scale=(1.0, 0.0, 1.0))


def test_fall_penalty_is_subtracted_after_the_floor_and_only_on_a_fall():
    cfg = TrackingRewardConfig(kind="exp_kernel", fall_penalty=20.0)
    # far off the command and tilted: the floored reward is 0, so only the penalty tells a fall apart
    c, v = torch.tensor([[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]), torch.zeros(2, 3)
    up, h = torch.tensor([[0.0, 0.7071, 0.7071]] * 2), torch.tensor([[0.15], [0.15]])
    fell = torch.tensor([[True], [False]])
    terms = reward_terms(c, v, up, h, torch.zeros(2, 12), cfg, fell=fell)
    assert float(terms["kernel"][0] + terms["negative"][0]) < 0  # the floor acts here
    assert terms["fall"].flatten().tolist() == [-20.0, 0.0]
    assert terms["reward"].flatten().tolist() == [-20.0, 0.0]
    # the default (and eq. (1) as the paper states it) has no penalty, fall or not
    assert float(tracking_reward(c, v, up, h, torch.zeros(2, 12), CFG, fell=fell).min()) == 0.0
    with pytest.raises(ValueError, match=r"fall_penalty=-1\.0; expected a finite number >= 0"):
        TrackingRewardConfig(fall_penalty=-1.0)


@pytest.mark.parametrize("kind", ["paper", "exp_kernel"])
@pytest.mark.parametrize("fall_penalty", [0.0, 3.0])
def test_the_step_reward_is_the_sum_of_the_terms_bit_for_bit(kind, fall_penalty):
    """tracking_reward computes only what it sums; reward_terms computes every term: same total."""
    g = torch.Generator().manual_seed(0)
    n = 256
    c, v = torch.rand(n, 3, generator=g) * 2 - 1, torch.rand(n, 3, generator=g) * 2 - 1
    up = torch.nn.functional.normalize(torch.rand(n, 3, generator=g) + torch.tensor([0.0, 0.0, 1.0]), dim=-1)
    h, qd = 0.2 + 0.15 * torch.rand(n, 1, generator=g), 8 * torch.randn(n, 12, generator=g)
    fell = torch.rand(n, 1, generator=g) < 0.2
    cfg = TrackingRewardConfig(kind=kind, fall_penalty=fall_penalty)
    terms = reward_terms(c, v, up, h, qd, cfg, fell=fell)
    assert torch.equal(tracking_reward(c, v, up, h, qd, cfg, fell=fell), terms["reward"])
    tracking = terms["kernel"] if kind == "exp_kernel" else terms["positive"]
    negative = terms["upright"] + terms["height"] + terms["joint_velocity"]
    by_hand = (tracking + negative).clamp_min(0) - fall_penalty * fell
    assert torch.allclose(terms["reward"], by_hand, atol=1e-6)
