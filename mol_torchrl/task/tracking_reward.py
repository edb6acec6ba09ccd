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

Every function takes torch tensors or numpy arrays alike and answers in the same kind (they use
only what both namespaces share: ``axis``/``keepdims``, ``clip``, ``concatenate``): the task
transform pays the reward every step in numpy on the CPU, where an op on [N, 3] arrays costs a
third of torch's dispatch, and in torch on a GPU.

Where the angle is undefined:
- a zero command (``|c| < eps`` after scaling) asks the robot to stand still; the direction then
  carries no information, so the angle term equals the magnitude term (perfect standing scores 2,
  like perfect tracking of any other command);
- a zero achieved velocity under a non-zero command is taken as orthogonal to it (angle pi / 2):
  neither aligned nor opposed.

Examples:
    >>> import torch
    >>> from mol_torchrl.task import TrackingRewardConfig, reward_terms, tracking_reward
    >>> c = v = torch.tensor([[0.5, 0.0, 0.2]])                      # perfect tracking...
    >>> up, height, joint_vel = torch.tensor([[0.0, 0.0, 1.0]]), torch.tensor([[0.28]]), torch.zeros(1, 12)
    >>> float(tracking_reward(c, v, up, height, joint_vel))          # ...upright at the nominal height
    2.0
    >>> terms = reward_terms(c, v, up, height, joint_vel, TrackingRewardConfig(kind="exp_kernel"))
    >>> float(terms["kernel"]), float(terms["positive"])             # the RL reward's kernel, the fitness's part
    (1.5, 2.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from mol_torchrl.array_namespace import xp

EPS = 1e-6
# the terms of reward_terms() that are logged, in order
REWARD_TERMS = ("angle", "magnitude", "positive", "upright", "height", "joint_velocity", "negative", "fall")


def normalized_reward(value: torch.Tensor, low: float, high, exponent: float, invert: bool) -> torch.Tensor:
    """Eq. (1): min-max normalise ``value`` to [low, high] (clipped to [0, 1]), invert if small is
    good, raise to ``exponent``. ``high`` may be an array of per-feature bounds on the last axis."""
    if isinstance(high, (int, float)) and not high > low:  # array bounds: checked by their owner
        raise ValueError(f"eq. (1) needs high > low; got low={low}, high={high}.")
    norm = xp(value).clip((value - low) / (high - low), 0.0, 1.0)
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
        if not (math.isfinite(self.fall_penalty) and self.fall_penalty >= 0):
            raise ValueError(f"fall_penalty={self.fall_penalty}; expected a finite number >= 0 (subtracted on a fall).")
        if any(s <= 0 for s in self.command_scale):
            raise ValueError(f"command_scale={self.command_scale} must be positive in every dimension.")
        for name in ("height_tolerance", "max_joint_speed", "kernel_sigma"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}={getattr(self, name)}: expected > 0.")

    def scale_tensor(self, like: torch.Tensor) -> torch.Tensor:
        """``command_scale`` as an array of ``like``'s kind, dtype and device."""
        return xp(like).asarray(self.command_scale, dtype=like.dtype, device=like.device)

    @property
    def max_magnitude(self) -> float:
        """The largest scaled command magnitude: sqrt(number of dimensions)."""
        return math.sqrt(len(self.command_scale))


def positive_terms(command: torch.Tensor, velocity: torch.Tensor, cfg: TrackingRewardConfig) -> dict[str, torch.Tensor]:
    """The positive part's terms [..., 1] for commands and achieved velocities [..., 3]."""
    x, scale = xp(velocity), cfg.scale_tensor(velocity)
    c, v = x.asarray(command, dtype=velocity.dtype) / scale, velocity / scale
    c_norm, v_norm = (x.sqrt(x.sum(a * a, axis=-1, keepdims=True)) for a in (c, v))
    cos = x.sum(c * v, axis=-1, keepdims=True) / x.clip(c_norm * v_norm, EPS * EPS, None)
    angle = x.where(v_norm < EPS, math.pi / 2, x.arccos(x.clip(cos, -1.0, 1.0)))
    magnitude = normalized_reward(abs(c_norm - v_norm), 0.0, cfg.max_magnitude, cfg.exponent, invert=True)
    angle_term = normalized_reward(angle, 0.0, math.pi, cfg.exponent, invert=True)
    angle_term = x.where(c_norm < EPS, magnitude, angle_term)
    return {"angle": angle_term, "magnitude": magnitude}


def positive_reward(command: torch.Tensor, velocity: torch.Tensor, cfg: TrackingRewardConfig) -> torch.Tensor:
    """The positive part [..., 1] (angle + magnitude terms, in [0, 2]): Algorithm 1's fitness weight."""
    terms = positive_terms(command, velocity, cfg)
    return terms["angle"] + terms["magnitude"]


PENALTIES = ("upright", "height", "joint_velocity")


def penalties(up: torch.Tensor, base_height: torch.Tensor, joint_vel: torch.Tensor, cfg: TrackingRewardConfig):
    """The negative part's terms side by side [..., 3] (``PENALTIES``), each in [-1, 0]: one eq. (1)
    pass over the three features (this runs every step)."""
    x = xp(up)
    tilt = 1.0 - up[..., 2:3]
    height_gap = abs(base_height - cfg.nominal_height)
    joint_speed = x.sqrt(x.mean(joint_vel * joint_vel, axis=-1, keepdims=True))
    features = x.concatenate((tilt, height_gap, joint_speed), axis=-1)
    high = x.asarray((1.0, cfg.height_tolerance, cfg.max_joint_speed), dtype=features.dtype, device=features.device)
    return -normalized_reward(features, 0.0, high, cfg.exponent, invert=False)


def negative_terms(
    up: torch.Tensor, base_height: torch.Tensor, joint_vel: torch.Tensor, cfg: TrackingRewardConfig
) -> dict[str, torch.Tensor]:
    """The penalties [..., 1] by name, each in [-1, 0]."""
    values = penalties(up, base_height, joint_vel, cfg)
    return {name: values[..., k : k + 1] for k, name in enumerate(PENALTIES)}


def kernel_term(command: torch.Tensor, velocity: torch.Tensor, cfg: TrackingRewardConfig) -> torch.Tensor:
    """legged_gym's exponential tracking kernel [..., 1], in [0, 1.5]."""
    x = xp(velocity)
    error = (velocity - x.asarray(command, dtype=velocity.dtype)) / cfg.scale_tensor(velocity)
    square = error * error
    xy = x.exp(x.sum(square[..., :2], axis=-1, keepdims=True) / -cfg.kernel_sigma)
    return xy + 0.5 * x.exp(square[..., 2:3] / -cfg.kernel_sigma)


def _total(tracking: torch.Tensor, negative: torch.Tensor, fell: torch.Tensor | None, cfg: TrackingRewardConfig):
    """The reward from its tracking and negative parts: floored at 0, then the fall term."""
    x = xp(tracking)
    reward = x.clip(tracking + negative, 0.0, None)
    fall = None
    if fell is not None and cfg.fall_penalty > 0:
        fall = -cfg.fall_penalty * x.asarray(fell, dtype=reward.dtype)
        reward = reward + fall
    return reward, fall


def reward_terms(
    command: torch.Tensor,
    velocity: torch.Tensor,
    up: torch.Tensor,
    base_height: torch.Tensor,
    joint_vel: torch.Tensor,
    cfg: TrackingRewardConfig = TrackingRewardConfig(),
    fell: torch.Tensor | None = None,
) -> dict[str, torch.Tensor]:
    """Every term of the reward (``REWARD_TERMS``), plus ``reward`` (the total, as
    :func:`tracking_reward` computes it): for diagnostics, over whole batches at once."""
    terms = positive_terms(command, velocity, cfg)
    values = penalties(up, base_height, joint_vel, cfg)
    terms.update({name: values[..., k : k + 1] for k, name in enumerate(PENALTIES)})
    terms["positive"] = terms["angle"] + terms["magnitude"]
    terms["negative"] = xp(values).sum(values, axis=-1, keepdims=True)
    if cfg.kind == "exp_kernel":
        terms["kernel"] = kernel_term(command, velocity, cfg)
    tracking = terms["kernel"] if cfg.kind == "exp_kernel" else terms["positive"]
    terms["reward"], fall = _total(tracking, terms["negative"], fell, cfg)
    terms["fall"] = xp(velocity).zeros_like(terms["reward"]) if fall is None else fall
    return terms


def tracking_reward(
    command: torch.Tensor,
    velocity: torch.Tensor,
    up: torch.Tensor,
    base_height: torch.Tensor,
    joint_vel: torch.Tensor,
    cfg: TrackingRewardConfig = TrackingRewardConfig(),
    fell: torch.Tensor | None = None,
) -> torch.Tensor:
    """The reward [..., 1] alone (>= 0 except on a penalised fall), computing only the terms it
    sums: what the transform pays every step. Equal, bit for bit, to ``reward_terms(...)["reward"]``."""
    values = penalties(up, base_height, joint_vel, cfg)
    negative = xp(values).sum(values, axis=-1, keepdims=True)
    if cfg.kind == "exp_kernel":
        tracking = kernel_term(command, velocity, cfg)
    else:
        pos = positive_terms(command, velocity, cfg)
        tracking = pos["angle"] + pos["magnitude"]
    return _total(tracking, negative, fell, cfg)[0]
