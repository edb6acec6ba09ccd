"""The paper's tracking reward (eq. 1), term by term.

Every feature goes through eq. (1): ``r(v) = (1 - norm(v))^e`` when small is good ("inverted"),
``norm(v)^e`` otherwise, where ``norm`` is a min-max normalisation to stated bounds, clipped to
[0, 1], and ``e`` an exponent that weighs the last increments most.

- Positive part (used for RL and for fitness), each term in [0, 1]:
  ``angle``: the angle between command and achieved velocity (vx, vy, wz), both first scaled by
  the command bounds so that every dimension counts alike; bounds [0, pi], inverted.
  ``magnitude``: the gap between their magnitudes (scaled likewise); bounds [0, max command
  magnitude], inverted.
- Negative part, each term in [-1, 0] (eq. 1 not inverted, negated):
  ``upright``: 1 - up_z of the base, bounds [0, 1] (0 upright, 1 lying on its side);
  ``height``: |base height - nominal|, bounds [0, height_tolerance];
  ``joint_velocity``: RMS joint speed, bounds [0, max_joint_speed].
- Total = positive + negative, floored at 0. Falls end episodes, so a reward that could go negative
  would pay the policy to fall early; with the floor, staying alive never earns less than falling.
- ``fall_penalty`` (0 by default, so eq. (1) is untouched): subtracted on the step that ends in a
  fall, after the floor (legged_gym's termination reward). Where a command is out of reach the
  floored reward is ~0 whether the robot stays up or not; the penalty makes falling cost there too.

``kind="exp_kernel"`` replaces the RL reward's positive part by the exponential tracking kernel
of legged_gym / MuJoCo Playground, ``exp(-|v_xy - c_xy|^2 / sigma) + 0.5 exp(-(wz - c_wz)^2 /
sigma)`` (in [0, 1.5]), the reward our learning probe used; the paper's positive part is still
computed (``positive``) and remains the fitness of Algorithm 1.

Where the angle is undefined:
- a zero command (``|c| < eps`` after scaling) asks the robot to stand still; the direction then
  carries no information, so the angle term equals the magnitude term (perfect standing scores 2,
  like perfect tracking of any other command);
- a zero achieved velocity under a non-zero command is taken as orthogonal to it (angle pi / 2):
  neither aligned nor opposed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

EPS = 1e-6


def normalized_reward(value: torch.Tensor, low: float, high: float, exponent: float, invert: bool) -> torch.Tensor:
    """Eq. (1): min-max normalise ``value`` to [low, high] (clipped to [0, 1]), invert if small is
    good, raise to ``exponent``."""
    if not high > low:
        raise ValueError(f"eq. (1) needs high > low; got low={low}, high={high}.")
    norm = ((value - low) / (high - low)).clamp(0.0, 1.0)
    return (1.0 - norm if invert else norm) ** exponent


@dataclass(frozen=True)
class TrackingRewardConfig:
    """Bounds and exponent of the tracking reward (see the module docstring)."""

    kind: str = "paper"  # "paper": eq. (1) angle + magnitude; "exp_kernel": the probe's kernel
    exponent: float = 2.0
    kernel_sigma: float = 0.25
    command_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)  # max |vx|, |vy|, |wz| of commands
    nominal_height: float = 0.28
    height_tolerance: float = 0.1
    max_joint_speed: float = 10.0
    fall_penalty: float = 0.0

    def __post_init__(self):
        if self.kind not in ("paper", "exp_kernel"):
            raise ValueError(f"kind={self.kind!r}; expected 'paper' or 'exp_kernel'.")
        if self.exponent <= 0:
            raise ValueError(f"exponent={self.exponent} must be > 0.")
        if self.fall_penalty < 0:
            raise ValueError(f"fall_penalty={self.fall_penalty}; expected >= 0 (it is subtracted on a fall).")
        if any(s <= 0 for s in self.command_scale):
            raise ValueError(f"command_scale={self.command_scale} must be positive in every dimension.")

    @property
    def max_magnitude(self) -> float:
        """The largest scaled command magnitude: sqrt(number of dimensions)."""
        return math.sqrt(len(self.command_scale))


def positive_terms(command: torch.Tensor, velocity: torch.Tensor, cfg: TrackingRewardConfig) -> dict[str, torch.Tensor]:
    """The positive part's terms [..., 1] for commands and achieved velocities [..., 3]."""
    scale = torch.as_tensor(cfg.command_scale, dtype=velocity.dtype, device=velocity.device)
    c, v = command.to(velocity.dtype) / scale, velocity / scale
    c_norm, v_norm = c.norm(dim=-1, keepdim=True), v.norm(dim=-1, keepdim=True)
    cos = (c * v).sum(-1, keepdim=True) / (c_norm * v_norm).clamp_min(EPS * EPS)
    angle = torch.where(v_norm < EPS, math.pi / 2, torch.arccos(cos.clamp(-1.0, 1.0)))
    magnitude = normalized_reward((c_norm - v_norm).abs(), 0.0, cfg.max_magnitude, cfg.exponent, invert=True)
    angle_term = normalized_reward(angle, 0.0, math.pi, cfg.exponent, invert=True)
    angle_term = torch.where(c_norm < EPS, magnitude, angle_term)
    return {"angle": angle_term, "magnitude": magnitude}


def negative_terms(
    up: torch.Tensor, base_height: torch.Tensor, joint_vel: torch.Tensor, cfg: TrackingRewardConfig
) -> dict[str, torch.Tensor]:
    """The penalties [..., 1], each in [-1, 0]."""
    tilt = 1.0 - up[..., 2:3]
    height_gap = (base_height - cfg.nominal_height).abs()
    joint_speed = joint_vel.pow(2).mean(-1, keepdim=True).sqrt()
    return {
        "upright": -normalized_reward(tilt, 0.0, 1.0, cfg.exponent, invert=False),
        "height": -normalized_reward(height_gap, 0.0, cfg.height_tolerance, cfg.exponent, invert=False),
        "joint_velocity": -normalized_reward(joint_speed, 0.0, cfg.max_joint_speed, cfg.exponent, invert=False),
    }


def tracking_reward(
    command: torch.Tensor,
    velocity: torch.Tensor,
    up: torch.Tensor,
    base_height: torch.Tensor,
    joint_vel: torch.Tensor,
    cfg: TrackingRewardConfig = TrackingRewardConfig(),
    fell: torch.Tensor | None = None,
) -> dict[str, torch.Tensor]:
    """Every term of the reward, plus ``positive``, ``negative``, ``fall`` (``-fall_penalty`` where
    ``fell``, else 0) and ``reward`` (the total: >= 0 except on a penalised fall)."""
    terms = positive_terms(command, velocity, cfg)
    terms.update(negative_terms(up, base_height, joint_vel, cfg))
    terms["positive"] = terms["angle"] + terms["magnitude"]
    terms["negative"] = terms["upright"] + terms["height"] + terms["joint_velocity"]
    if cfg.kind == "exp_kernel":
        scale = torch.as_tensor(cfg.command_scale, dtype=velocity.dtype, device=velocity.device)
        error = (velocity - command.to(velocity.dtype)) / scale
        terms["kernel"] = torch.exp(-error[..., :2].pow(2).sum(-1, keepdim=True) / cfg.kernel_sigma) + 0.5 * torch.exp(
            -error[..., 2:3].pow(2) / cfg.kernel_sigma
        )
        terms["reward"] = (terms["kernel"] + terms["negative"]).clamp_min(0.0)
    else:
        terms["reward"] = (terms["positive"] + terms["negative"]).clamp_min(0.0)
    terms["fall"] = torch.zeros_like(terms["reward"])
    if fell is not None and cfg.fall_penalty > 0:
        terms["fall"] = -cfg.fall_penalty * fell.to(terms["reward"].dtype)
        terms["reward"] = terms["reward"] + terms["fall"]
    return terms
