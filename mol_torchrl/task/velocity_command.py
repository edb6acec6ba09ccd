"""VelocityCommand: the command-conditioned locomotion task, as a TorchRL transform.

The command (vx, vy, yaw rate) is state in the tensordict: declared in the state and observation
specs, carried from step to step by TorchRL, read back from the tensordict at every step, so the
transform keeps none. At a reset, the envs being reset take the command source's
(:mod:`~mol_torchrl.task.commands`), unless the reset tensordict carries commands
(``env.reset(TensorDict(command=c))``: TorchRL's way to set state at reset; inside rollouts and
collectors TorchRL strips the state from partial resets, so there the source decides). A
:class:`~mol_torchrl.task.FixedCommands` source gives env ``i`` the same command at every reset, so
a robot that falls restarts with its command (the paper's one command per env per simulation);
:class:`~mol_torchrl.task.UniformCommands` draws a new one per episode. The curriculum's collector
glue hands the transform a new source each generation (:meth:`VelocityCommand.set_source`).

Per step the transform pays the tracking reward alone; its terms (the paper's positive part among
them, the curriculum's fitness) are functions of keys every batch carries, so
:func:`batch_reward_terms` computes them for a whole batch in one pass. Episode statistics compose
on top with TorchRL's ``RewardSum`` and ``StepCounter``.

Examples:
    >>> import torch
    >>> from tensordict import TensorDict
    >>> from torchrl.envs import TransformedEnv
    >>> from mol_torchrl.envs import QuadrupedEnv
    >>> from mol_torchrl.task import FixedCommands, VelocityCommand
    >>> commands = torch.tensor([[0.5, 0.0, 0.0], [0.0, 0.0, 1.0]])
    >>> env = TransformedEnv(QuadrupedEnv(2, seed=0), VelocityCommand(FixedCommands(commands)))
    >>> rollout = env.rollout(10)
    >>> torch.equal(rollout["command"][:, 0], commands), rollout["next", "reward"].shape
    (True, torch.Size([2, 10, 1]))
    >>> env.reset(TensorDict(command=torch.zeros(2, 3), batch_size=[2]))["command"].abs().sum().item()
    0.0
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite
from torchrl.envs import Transform

from mol_torchrl.task.command_space import CommandSpace
from mol_torchrl.task.commands import CommandSource, FixedCommands, UniformCommands
from mol_torchrl.task.tracking_reward import TrackingRewardConfig, reward_terms, tracking_reward

REWARD_INPUTS = ("velocity", "up", "base_height", "joint_vel", "terminated")  # the env's keys the reward reads


class VelocityCommand(Transform):
    """Velocity commands as tensordict state, and the tracking reward of the command and the step.

    Args:
        source: the commands of resets that carry none: a :class:`~mol_torchrl.task.commands`
            source (``num_envs -> [num_envs, d]``), a tensor of fixed commands, or None (uniform
            over ``space``, seeded by the first reset's draw from torch's global generator).
        space: the command space; commands are validated against it.

    Keyword Args:
        reward: bounds, kind and fall penalty of the tracking reward.
        command_key: where the command goes.

    A source whose commands are known to lie in ``space`` (a tensor or :class:`FixedCommands`,
    checked once when it is set; :class:`UniformCommands` over the same space) is not checked
    again at every reset; any other source's draws are.
    """

    # no inverse; its _step writes into the step's output, its _reset only the command and reads
    # only _reset (FastResetEnv's fast path)
    fast_path_safe = True

    def __init__(
        self,
        source: CommandSource | torch.Tensor | None = None,
        space: CommandSpace | None = None,
        *,
        reward: TrackingRewardConfig | None = None,
        command_key: str = "command",
    ):
        super().__init__(in_keys=[], out_keys=[command_key])
        self.space = space or CommandSpace()
        self.set_source(source)
        self.reward_config = reward or TrackingRewardConfig(command_scale=tuple(self.space.half_range.tolist()))
        self.command_key = command_key

    def _as_source(self, source) -> tuple[CommandSource, bool]:
        """The source, and whether its draws are known to lie in the space (checked once here)."""
        if source is None:
            return UniformCommands(self.space), True
        if isinstance(source, torch.Tensor):
            return FixedCommands(self.space.validate(source)), True
        if isinstance(source, FixedCommands):
            self.space.validate(source.commands)
            return source, True
        if not callable(source):
            raise TypeError(f"source={source!r}: expected a command source (num_envs -> commands) or a tensor.")
        same_space = isinstance(source, UniformCommands) and self.space.same_box(source.space)
        return source, same_space

    def set_source(self, source: CommandSource | torch.Tensor | None) -> None:
        """Take the commands of the next resets from ``source`` (a generation's population, say)."""
        self.source, self._source_checked = self._as_source(source)

    # ---------------------------------------------------------------- reset / step
    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        batch = tensordict_reset.batch_size
        given = tensordict.get(self.command_key, None) if tensordict is not None else None
        if given is None:  # the source's, for every env (TorchRL keeps the ones not being reset)
            drawn = torch.as_tensor(self.source(batch.numel()))
            if not self._source_checked:
                drawn = self.space.validate(drawn)
            command = drawn.to(tensordict_reset.device or "cpu", torch.float32)
        else:
            command = self.space.validate(given).to(torch.float32)
        tensordict_reset.set(self.command_key, command.reshape(*batch, self.space.dim))
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        command = tensordict.get(self.command_key)
        inputs = [command, *(next_tensordict.get(key) for key in REWARD_INPUTS)]
        on_cpu = command.device.type == "cpu"
        if on_cpu:  # numpy: on [N, 3] arrays an op costs a third of torch's dispatch (the reward is ~30 ops)
            inputs = [tensor.numpy() for tensor in inputs]
        reward = tracking_reward(*inputs[:5], self.reward_config, fell=inputs[5])
        reward = torch.from_numpy(reward) if on_cpu else reward
        # the command, never written in place, is shared, not copied; both have the spec's shape,
        # dtype and device (the reward is computed from the env's [N, 1] columns): set unchecked
        for key, value in ((self.command_key, command), ("reward", reward)):
            next_tensordict._set_str(key, value, inplace=False, validated=True, non_blocking=False)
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


def velocity_command_of(env) -> VelocityCommand:
    """The :class:`VelocityCommand` of a ``TransformedEnv`` (a clear error if it has none)."""
    transform = getattr(env, "transform", None)
    for t in (transform if hasattr(transform, "__iter__") else [transform]):
        if isinstance(t, VelocityCommand):
            return t
    raise ValueError(f"{type(env).__name__} holds no VelocityCommand transform; expected "
                     "TransformedEnv(QuadrupedEnv(...), VelocityCommand(...)).")


def batch_reward_terms(batch: TensorDictBase, cfg: TrackingRewardConfig, command_key: str = "command") -> dict:
    """Every term of the reward (``REWARD_TERMS``) for each step of a collected batch, in one pass:
    the per-step reward is the same function of these keys, so nothing needs logging per step."""
    nxt = batch.get("next")
    return reward_terms(batch.get(command_key), nxt.get("velocity"), nxt.get("up"), nxt.get("base_height"),
                        nxt.get("joint_vel"), cfg, fell=nxt.get("terminated"))
