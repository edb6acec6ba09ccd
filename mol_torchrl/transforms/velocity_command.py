"""VelocityCommand: the command-conditioned locomotion task, as a TorchRL transform.

It gives each env one velocity command (vx, vy, yaw rate), writes it into the observation and the
env's state under ``"command"`` (each step reads it back from the tensordict), and pays the
tracking reward of the command and the achieved state. Per step it computes the reward alone; the
reward's terms (the paper's positive part among them: the curriculum's fitness) are functions of
keys every batch carries, so :func:`batch_reward_terms` computes them for a whole batch in one
pass. Episode statistics compose on top with TorchRL's ``RewardSum`` and ``StepCounter``.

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
from torchrl.data import Bounded, Composite
from torchrl.envs import Transform

from mol_torchrl.curriculum.command_space import CommandSpace
from mol_torchrl.transforms.tracking_reward import TrackingRewardConfig, reward_terms, tracking_reward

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
    """Inject velocity commands and pay the tracking reward.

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
        self.commands: torch.Tensor | None = None  # [*batch, 3], what the next reset gives every env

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
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        command = tensordict.get(self.command_key)
        inputs = [command, *(next_tensordict.get(key) for key in ("velocity", "up", "base_height", "joint_vel",
                                                                   "terminated"))]
        on_cpu = command.device.type == "cpu"
        if on_cpu:  # numpy: on [N, 3] arrays an op costs a third of torch's dispatch (the reward is ~30 ops)
            inputs = [tensor.numpy() for tensor in inputs]
        reward = tracking_reward(*inputs[:5], self.reward_config, fell=inputs[5])
        if on_cpu:
            reward = torch.from_numpy(reward)
        next_tensordict.set(self.command_key, command)  # never written in place: shared, not copied
        next_tensordict.set("reward", reward)
        return next_tensordict

    # ---------------------------------------------------------------- specs
    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec[self.command_key] = self._command_spec(observation_spec.shape, observation_spec.device)
        return observation_spec

    def transform_state_spec(self, state_spec: Composite) -> Composite:
        state_spec[self.command_key] = self._command_spec(state_spec.shape, state_spec.device)
        return state_spec

    def _command_spec(self, shape, device) -> Bounded:
        full = (*shape, self.space.dim)
        return Bounded(self.space.low.expand(full), self.space.high.expand(full), shape=full, device=device)


def batch_reward_terms(batch: TensorDictBase, cfg: TrackingRewardConfig, command_key: str = "command") -> dict:
    """Every term of the reward (``REWARD_TERMS``) for each step of a collected batch, in one pass:
    the per-step reward is the same function of these keys, so nothing needs logging per step."""
    nxt = batch.get("next")
    return reward_terms(batch.get(command_key), nxt.get("velocity"), nxt.get("up"), nxt.get("base_height"),
                        nxt.get("joint_vel"), cfg, fell=nxt.get("terminated"))
