"""TerrainTask: the terrain part of a task, as a TorchRL transform composed after the command.

A task on a terrain is a command and a tile (:class:`~mol_torchrl.task.TaskSpace`). The command is
:class:`~mol_torchrl.task.VelocityCommand`'s; the tile is this transform's, chosen at each reset
exactly as the command is: from a source (``num_envs -> [num_envs, 2]`` rows of (type index,
difficulty), row ``i`` for env ``i``), unless the reset tensordict carries ``terrain`` itself
(``env.reset(TensorDict(terrain=...))``, as an evaluation does). The rows go into the reset's
*input* (``_reset_env_preprocess``), where :class:`~mol_torchrl.envs.QuadrupedEnv` reads them and
puts each env being reset on the nearest tile; its output ``terrain`` is the tile each env walks
on. TorchRL strips state from the partial resets of rollouts and collectors, so there the source
decides: a :class:`~mol_torchrl.task.FixedCommands` of a population's ``terrain`` gives env ``i``
its tile at every reset, and a robot that falls restarts on it with its command. Without a source
the env draws tiles uniformly from its reset generator.

The transform also measures what legged_gym's terrain curriculum decides on
(``legged_gym/envs/base/legged_robot.py``, ``_update_terrain_curriculum``): at each reset, before
the simulations are reset, the distance from the centre of its tile at which each robot ended the
episode (``walked`` [N], NaN until an env's first episode ends). It reads the base's (x, y) from
the simulator's state (``qpos``) only then: nothing is added to the steps. An env reset again
before it took a step (the collector's reset at the start of a rollout, after the last step's
auto-reset) keeps the distance of the episode that ended; so does one reset by an instability.

Examples:
    >>> import torch
    >>> from torchrl.envs import Compose, TransformedEnv
    >>> from mol_torchrl.envs import QuadrupedConfig, QuadrupedEnv, TerrainConfig
    >>> from mol_torchrl.task import FixedCommands, TerrainTask, VelocityCommand
    >>> base = QuadrupedEnv(2, config=QuadrupedConfig(terrain=TerrainConfig(rows=3, tile_size=4.0, border=1.0,
    ...                     platform_size=2.0, spawn_half_width=0.5)), seed=0, nthread=1)
    >>> tiles = torch.tensor([[1.0, 1.0], [3.2, 0.4]])                   # slope at d = 1; near slope_inverted, d = 0.5
    >>> env = TransformedEnv(base, Compose(VelocityCommand(), TerrainTask(FixedCommands(tiles))))
    >>> env.rollout(3)["terrain"][:, 0].tolist()
    [[1.0, 1.0], [3.0, 0.5]]
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import Transform

from mol_torchrl.task.commands import CommandSource, FixedCommands


class TerrainTask(Transform):
    """Each env's tile, from a source at every reset; the distance each episode ended at.

    Args:
        source: the tiles of resets that carry none: a source (``num_envs -> [num_envs, 2]``), a
            tensor of fixed tiles, or None (the env draws them uniformly).

    The env validates the tiles (type index in ``[0, types - 1]`` up to half a column, difficulty in
    ``[0, 1]``) and refuses others, naming the rows.
    """

    # no inverse; no _step; its _reset writes nothing and its preprocess only the reset's input
    fast_path_safe = True
    terrain_key = "terrain"  # the QuadrupedEnv's state key

    def __init__(self, source: CommandSource | torch.Tensor | None = None):
        super().__init__(in_keys=[], out_keys=[])
        self.set_source(source)
        self.walked: torch.Tensor | None = None  # [N] distance from the tile's centre at each env's last episode end

    def set_source(self, source: CommandSource | torch.Tensor | None) -> None:
        """Take the tiles of the next resets from ``source`` (a generation's population's ``terrain``)."""
        if isinstance(source, torch.Tensor):
            source = FixedCommands(source)
        if source is not None and not callable(source):
            raise TypeError(f"source={source!r}: expected a source (num_envs -> [num_envs, 2] tiles), a tensor or "
                            "None.")
        self.source = source

    def _reset_env_preprocess(self, tensordict: TensorDictBase | None) -> TensorDictBase | None:
        base = self.parent.base_env
        if getattr(base, "terrain", None) is None:
            raise ValueError("TerrainTask needs a QuadrupedEnv on a terrain "
                             "(QuadrupedConfig(terrain=TerrainConfig())).")
        mask = None if tensordict is None else tensordict.get("_reset", None)
        self._measure(base, mask)
        if self.source is None or (tensordict is not None and self.terrain_key in tensordict.keys()):
            return tensordict  # the env's own draws, or the tiles the reset carries
        if tensordict is None:
            tensordict = TensorDict(batch_size=base.batch_size, device=base.device)
        tiles = torch.as_tensor(self.source(base.batch_size.numel()), dtype=torch.float32)
        return tensordict.set(self.terrain_key, tiles.reshape(*base.batch_size, 2).to(base.device))

    def _measure(self, base, mask) -> None:
        """``walked`` of the envs being reset that took a step since their last reset."""
        sim = base.sim
        if self.walked is None:
            self.walked = torch.full((base.num_envs,), float("nan"))
        ended = np.asarray(sim.steps) > 0
        if mask is not None:
            ended &= mask.reshape(-1).cpu().numpy()
        ids = np.flatnonzero(ended)
        if ids.size == 0:
            return
        col, row = base.terrain.tiles_of(sim.tiles[ids])
        cx, cy = base.terrain.tile_center(col, row)
        distance = np.hypot(sim.qpos[ids, 0] - cx, sim.qpos[ids, 1] - cy)
        self.walked[torch.from_numpy(ids)] = torch.from_numpy(distance).float()

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return tensordict_reset


def terrain_task_of(env) -> TerrainTask | None:
    """The :class:`TerrainTask` of a ``TransformedEnv``, or None (flat ground, or none composed)."""
    transform = getattr(env, "transform", None)
    for t in (transform if hasattr(transform, "__iter__") else [transform]):
        if isinstance(t, TerrainTask):
            return t
    return None
