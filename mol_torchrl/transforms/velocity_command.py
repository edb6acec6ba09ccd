"""VelocityCommand: the command-conditioned locomotion task, as a TorchRL transform.

It gives each env one velocity command (vx, vy, yaw rate), writes it into the observation and the
env's state under ``"command"``, computes the paper's tracking reward from the command and the
achieved state (every term under ``("reward_terms", name)``), and accumulates per-env episode
statistics that it writes under ``("episode", name)`` on the step that ends an episode, so that a
collector batch carries them.

Which command an env gets at a reset, for the envs being reset:
1. ``resample="episode"``: a fresh draw from the source (uniform training);
2. else the ``"command"`` of the reset tensordict, when it carries one: an env that falls
   restarts with its command (collectors pass it back), and a ``ParallelEnv`` (whose workers
   hold their own transform) receives commands this way;
3. else, at an explicit full reset (no ``"_reset"`` mask: ``env.reset()``, a collector's
   ``reset_at_each_iter``) with ``resample="full_reset"``, a fresh draw for every env;
4. else the command it had (``set_commands`` writes them directly, e.g. once per generation).
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict import TensorDictBase
from torchrl.data import Binary, Bounded, Composite, Unbounded
from torchrl.envs import Transform

from mol_torchrl.curriculum.command_space import CommandSpace
from mol_torchrl.transforms.tracking_reward import TrackingRewardConfig, tracking_reward

REWARD_TERMS = ("angle", "magnitude", "positive", "upright", "height", "joint_velocity", "negative", "fall")
EPISODE_STATS = ("mean_velocity", "steps", "positive", "reward", "fell")
CommandSource = Callable[[int], torch.Tensor]  # num_envs -> [num_envs, 3] commands


class UniformCommands:
    """A command source: uniform draws over a command space, from its own generator."""

    def __init__(self, space: CommandSpace | None = None, seed: int | None = None):
        self.space = space or CommandSpace()
        self.generator = torch.Generator()
        if seed is not None:
            self.generator.manual_seed(seed)

    def __call__(self, num_envs: int) -> torch.Tensor:
        return self.space.sample(num_envs, generator=self.generator)


class FixedCommands:
    """A command source: the same commands every time (one per env)."""

    def __init__(self, commands: torch.Tensor):
        self.commands = torch.as_tensor(commands, dtype=torch.float32)

    def __call__(self, num_envs: int) -> torch.Tensor:
        if self.commands.shape[0] != num_envs:
            raise ValueError(f"{self.commands.shape[0]} fixed commands cannot cover {num_envs} envs.")
        return self.commands.clone()


class VelocityCommand(Transform):
    """Inject velocity commands, compute the tracking reward, and record episode statistics.

    Args:
        source: where commands come from: a callable ``num_envs -> [num_envs, 3]``, a tensor of
            fixed commands, or None (uniform over ``space``).
        space: the command space; commands are validated against it.

    Keyword Args:
        resample: ``"full_reset"`` (default: new commands at an explicit ``env.reset()``, as a
            collector with ``reset_at_each_iter`` does at each batch, never when episodes end),
            ``"episode"`` (new commands at every reset) or ``"never"`` (only ``set_commands``
            and the reset tensordict change them).
        reward: bounds and exponent of the tracking reward.
        command_key: where the command goes.
    """

    RESAMPLE = ("full_reset", "episode", "never")

    def __init__(
        self,
        source: CommandSource | torch.Tensor | None = None,
        space: CommandSpace | None = None,
        *,
        resample: str = "full_reset",
        reward: TrackingRewardConfig | None = None,
        command_key: str = "command",
    ):
        super().__init__(in_keys=[], out_keys=[command_key])
        if resample not in self.RESAMPLE:
            raise ValueError(f"resample={resample!r}; expected one of {self.RESAMPLE}.")
        self.space = space or CommandSpace()
        if source is None:
            source = UniformCommands(self.space)
        elif isinstance(source, torch.Tensor):
            source = FixedCommands(self.space.validate(source))
        self.source = source
        self.resample = resample
        self.reward_config = reward or TrackingRewardConfig(command_scale=tuple(self.space.half_range.tolist()))
        self.command_key = command_key
        self.commands: torch.Tensor | None = None  # [*batch, 3], the truth for every env
        self._stats: dict[str, torch.Tensor] | None = None

    # ---------------------------------------------------------------- commands
    def set_commands(self, commands: torch.Tensor) -> None:
        """Give every env these commands, from now on (validated against the space)."""
        commands = self.space.validate(torch.as_tensor(commands)).to(torch.float32)
        shape = self.parent.batch_size + (self.space.dim,) if self.parent is not None else commands.shape
        if commands.shape != shape:
            raise ValueError(f"commands have shape {tuple(commands.shape)}; expected {tuple(shape)}.")
        self.commands = commands.to(self._device())

    def _device(self):
        return self.parent.device if self.parent is not None and self.parent.device is not None else "cpu"

    def _draw(self, n: int) -> torch.Tensor:
        return self.space.validate(torch.as_tensor(self.source(n))).to(self._device(), torch.float32)

    # ---------------------------------------------------------------- reset / step
    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        batch = tensordict_reset.batch_size
        n = batch.numel()
        # a "_reset" mask means envs whose episode ended (all of them, possibly): they restart with
        # their commands. Its absence means an explicit full reset, e.g. a new collector batch.
        mask = tensordict.get("_reset", None) if tensordict is not None else None
        explicit = mask is None
        if self.commands is None:
            self.commands = self._draw(n).reshape(*batch, self.space.dim)
        device = self.commands.device
        reset = torch.ones(batch, dtype=torch.bool, device=device) if explicit else mask.reshape(batch).to(device)
        given = tensordict.get(self.command_key, None) if tensordict is not None else None
        if self.resample == "episode":
            self.commands = torch.where(reset.unsqueeze(-1), self._draw(n).reshape(self.commands.shape), self.commands)
        elif given is not None:
            given = self.space.validate(given).to(device, torch.float32)
            self.commands = torch.where(reset.unsqueeze(-1), given, self.commands)
        elif explicit and self.resample == "full_reset":
            self.commands = self._draw(n).reshape(self.commands.shape)
        tensordict_reset.set(self.command_key, self.commands.clone())
        self._reset_stats(reset)
        # the reward terms and episode statistics are observations: present, zero, at reset too
        zeros = torch.zeros(*batch, 1, device=self.commands.device)
        for name in REWARD_TERMS:
            tensordict_reset.set(("reward_terms", name), zeros.clone())
        self._write_episode(tensordict_reset, torch.zeros(*batch, 1, dtype=torch.bool, device=zeros.device))
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        command = self.commands
        terms = tracking_reward(
            command,
            next_tensordict.get("velocity"),
            next_tensordict.get("up"),
            next_tensordict.get("base_height"),
            next_tensordict.get("joint_vel"),
            self.reward_config,
            fell=next_tensordict.get("terminated"),
        )
        next_tensordict.set(self.command_key, command.clone())
        next_tensordict.set("reward", terms["reward"])
        for name in REWARD_TERMS:
            next_tensordict.set(("reward_terms", name), terms[name])
        self._record(next_tensordict, terms)
        return next_tensordict

    # ---------------------------------------------------------------- episode statistics
    def _reset_stats(self, reset: torch.Tensor) -> None:
        shape, device = self.commands.shape[:-1], self.commands.device
        if self._stats is None or self._stats["steps"].shape[:-1] != shape:
            self._stats = {
                "velocity_sum": torch.zeros(*shape, self.space.dim, device=device),
                "steps": torch.zeros(*shape, 1, dtype=torch.int64, device=device),
                "positive_sum": torch.zeros(*shape, 1, device=device),
                "reward_sum": torch.zeros(*shape, 1, device=device),
            }
        for value in self._stats.values():
            value[reset] = 0

    def _record(self, next_tensordict: TensorDictBase, terms: dict[str, torch.Tensor]) -> None:
        s = self._stats
        s["velocity_sum"] += next_tensordict.get("velocity")
        s["steps"] += 1
        s["positive_sum"] += terms["positive"]
        s["reward_sum"] += terms["reward"]
        self._write_episode(next_tensordict, next_tensordict.get("done"), next_tensordict.get("terminated"))

    def _write_episode(self, td: TensorDictBase, done: torch.Tensor, terminated: torch.Tensor | None = None) -> None:
        """The statistics of the episodes that end here (where ``done``; zero elsewhere)."""
        s = self._stats
        steps = s["steps"].clamp_min(1)
        ended = lambda value: torch.where(done, value, torch.zeros_like(value))  # noqa: E731
        td.set(("episode", "mean_velocity"), ended(s["velocity_sum"] / steps))
        td.set(("episode", "steps"), ended(s["steps"]))
        td.set(("episode", "positive"), ended(s["positive_sum"] / steps))
        td.set(("episode", "reward"), ended(s["reward_sum"] / steps))
        td.set(("episode", "fell"), done & terminated if terminated is not None else done.clone())

    # ---------------------------------------------------------------- specs
    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        shape, device = observation_spec.shape, observation_spec.device
        observation_spec[self.command_key] = self._command_spec(shape, device)
        scalar = lambda: Unbounded(shape=(*shape, 1), device=device)  # noqa: E731
        observation_spec["reward_terms"] = Composite(
            {name: scalar() for name in REWARD_TERMS}, shape=shape, device=device
        )
        observation_spec["episode"] = Composite(
            mean_velocity=Unbounded(shape=(*shape, self.space.dim), device=device),
            steps=Unbounded(shape=(*shape, 1), dtype=torch.int64, device=device),
            positive=scalar(),
            reward=scalar(),
            fell=Binary(n=1, shape=(*shape, 1), dtype=torch.bool, device=device),
            shape=shape,
            device=device,
        )
        return observation_spec

    def transform_state_spec(self, state_spec: Composite) -> Composite:
        state_spec[self.command_key] = self._command_spec(state_spec.shape, state_spec.device)
        return state_spec

    def _command_spec(self, shape, device) -> Bounded:
        full = (*shape, self.space.dim)
        return Bounded(self.space.low.expand(full), self.space.high.expand(full), shape=full, device=device)
