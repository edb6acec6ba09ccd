"""FastResetEnv: TorchRL's partial reset of a :class:`~mol_torchrl.envs.QuadrupedEnv` and its task,
the same tensordict for a fraction of the cost.

After every step, TorchRL's collectors and ``EnvBase.rollout`` call ``env.maybe_reset`` on the
step's root tensordict. When some env is done, TorchRL's generic path
(``EnvBase.maybe_reset`` -> ``reset(select_reset_only=True)`` -> ``TransformedEnv._reset`` -> the base
env's ``_reset`` and each transform's -> ``envs/utils.py:_update_during_reset``) builds the output of
every env, then keeps the rows of the envs not reset with one ``where`` per root key. A batched
``QuadrupedEnv`` resets its simulations where the mask says and leaves the others untouched, so in
its fresh output those rows already hold the values they had after the step: the ``where`` is
needed only for what a transform draws anew for every env (the command). ``maybe_reset`` here
makes the same calls TorchRL makes (the transforms' ``_reset_env_preprocess``, the base env's
``_reset``, the transforms' ``_reset``, on a tensordict holding only ``_reset``), takes the env's
own keys from the fresh output, and ``where``s the rest exactly as ``_update_during_reset`` does
(TorchRL's ``pad=0`` for keys the reset does not write, its plain update when every env resets).
``tests/test_fast_reset.py`` checks every collected key against TorchRL's path, ``torch.equal``.

On a terrain (``QuadrupedConfig.terrain``) the fast path needs nothing more: the tiles a task asks
for reach the base env's ``_reset`` through the transforms' ``_reset_env_preprocess`` on both
paths, and the env's ``terrain`` output of the envs not reset is the tile they are still on
(``tests/test_terrain.py`` compares the two paths there too).

It falls back to TorchRL's path for anything it does not know: a transform that does not declare
``fast_path_safe`` (TorchRL's ``RewardSum``, ``StepCounter``, ...), a base env whose
``fast_reset_supported`` is false (the warp backend, observation noise), nested or missing keys.

Examples:
    >>> import torch
    >>> from torchrl.envs import TransformedEnv
    >>> from mol_torchrl.envs import FastResetEnv, QuadrupedConfig, QuadrupedEnv
    >>> from mol_torchrl.task import VelocityCommand
    >>> env = FastResetEnv(QuadrupedEnv(4, config=QuadrupedConfig(episode_steps=5), seed=0), VelocityCommand())
    >>> env.fast_reset_applies, env.rollout(12, break_when_any_done=False)["next", "done"].sum().item()
    (True, 8)
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import TransformedEnv


class FastResetEnv(TransformedEnv):
    """A ``TransformedEnv`` whose ``maybe_reset`` is the fast path above, wherever it applies; its
    ``_step`` then also leaves out what such transforms do not use (the shallow clone TorchRL makes
    for inverse transforms, partial steps' bookkeeping).

    Same arguments as ``TransformedEnv``. A transform opts in with the class attribute
    ``fast_path_safe = True``, a promise that it has no inverse, that its ``_step`` writes only into
    the step's output, and that its ``_reset`` writes nothing but its ``out_keys`` and reads nothing
    but ``_reset`` and its own state keys (which TorchRL strips from partial resets anyway).
    """

    _plan = None  # (transforms seen, whether the fast path applies, the env's own keys)

    def _fast_plan(self) -> tuple[bool, frozenset]:
        """Whether the fast path applies, and the root keys the base env outputs that no transform
        writes; recomputed when the transforms change (appended, inserted, replaced)."""
        transforms = tuple(self.transform) if hasattr(self.transform, "__iter__") else (self.transform,)
        if self._plan is None or len(self._plan[0]) != len(transforms) or any(
                a is not b for a, b in zip(self._plan[0], transforms)):
            base = self.base_env
            applies = (bool(getattr(base, "fast_reset_supported", False))
                       and all(getattr(t, "fast_path_safe", False) for t in transforms))
            written = {key for t in transforms for key in t.out_keys}
            env_keys = frozenset((set(base.observation_spec.keys()) | set(base.full_done_spec.keys())) - written)
            self.__dict__["_plan"] = (transforms, applies, env_keys)
        return self._plan[1], self._plan[2]

    @property
    def fast_reset_applies(self) -> bool:
        """Whether ``maybe_reset`` and ``_step`` take the fast path (else TorchRL's own)."""
        return self._fast_plan()[0]

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        if not self._fast_plan()[0] or "_step" in tensordict.keys() or "next" in tensordict.keys():
            return super()._step(tensordict)
        # TransformedEnv._step less the inverse's clone and the done keys' completion (the base
        # env writes every done key); the transforms read the step's input as they would the clone
        return self.transform._step(tensordict, self.base_env._step(tensordict))

    def maybe_reset(self, tensordict: TensorDictBase) -> TensorDictBase:
        applies, env_keys = self._fast_plan()
        done = tensordict.get("done", None) if applies else None
        if done is None or "_reset" in tensordict.keys():  # a reset signal given by the caller: TorchRL's
            return super().maybe_reset(tensordict)
        if not done.numpy().any() if done.device.type == "cpu" else not bool(done.any()):
            return tensordict  # as TorchRL: nothing to reset, nothing written
        values = dict(tensordict.items())
        if not env_keys <= values.keys() or not all(isinstance(v, torch.Tensor) for v in values.values()):
            return super().maybe_reset(tensordict)  # nested or missing keys: TorchRL knows what to do
        reset = done.clone()
        # TorchRL's calls, in its order, on what it would pass: the reset signal alone
        source = TensorDict._new_unsafe({"_reset": reset}, batch_size=self.batch_size, device=self.device)
        source = self.transform._reset_env_preprocess(source)  # before the sims reset: where a task could place them
        fresh = self.base_env._reset(source)
        fresh = self.transform._reset(source, fresh)
        if bool(reset.all()):  # _update_during_reset's plain update
            return tensordict.update(fresh)
        fresh = dict(fresh.items())
        keep = ~reset.reshape(self.batch_size)
        for key, value in values.items():
            if key in env_keys:  # rows not reset already equal the step's: no where needed
                values[key] = fresh[key]
            else:  # what a transform drew for every env, and TorchRL's pad=0 for keys the reset leaves out
                other = fresh.get(key)
                other = _zero(value) if other is None else other
                values[key] = torch.where(_expand_as_right(keep, value), value, other)
        for key, value in fresh.items():  # keys only the reset writes: TorchRL pads the kept rows with 0
            if key not in values:
                values[key] = torch.where(_expand_as_right(~keep, value), value, _zero(value))
        for key, value in values.items():  # shapes, dtypes and device are the env's own: set without checks
            tensordict._set_str(key, value, inplace=False, validated=True, non_blocking=False)
        return tensordict


def _zero(like: torch.Tensor) -> torch.Tensor:
    """TorchRL's pad value, a 0 of ``like``'s dtype and device."""
    return torch.zeros((), dtype=like.dtype, device=like.device)

def _expand_as_right(mask: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """``mask`` [N] with trailing singleton dims, expanded to ``like``'s shape (tensordict's
    ``expand_as_right``, which ``where`` uses)."""
    return mask.reshape(*mask.shape, *(1,) * (like.ndim - mask.ndim)).expand_as(like)
