"""TrackedStates: a transform that records the full MuJoCo state of a few envs at every step,
for gait traces, without adding anything to the tensordicts (so specs and speed are untouched)."""

from __future__ import annotations

import numpy as np
from tensordict import TensorDictBase
from torchrl.envs import Transform


class TrackedStates(Transform):
    """Keeps qpos of envs ``env_ids`` of the base QuadrupedEnv after every step since the last
    :meth:`take` (row t is the state of ``td["next"]`` at step t); cost: one [k, nq] copy per step."""

    fast_path_safe = True  # no inverse; writes nothing, reads nothing from the tensordict (FastResetEnv's fast path)

    def __init__(self, env_ids=(0, 1)):
        super().__init__(in_keys=[], out_keys=[])
        self.env_ids = list(env_ids)
        self.frames: list[np.ndarray] = []

    def _sim(self):
        return self.parent.base_env.sim

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        qpos = self._sim().qpos[self.env_ids]  # numpy (cpu backend) or a device tensor (warp)
        self.frames.append(qpos.copy() if isinstance(qpos, np.ndarray) else qpos.double().cpu().numpy())
        return next_tensordict

    def take(self) -> np.ndarray:
        """The recorded states [k, T, nq] since the last call (and forget them)."""
        frames, self.frames = self.frames, []
        return np.stack(frames, axis=1) if frames else np.zeros((len(self.env_ids), 0, 0))
