"""The archive of tried commands that Random and ADR keep, from which NSGA-II survival picks a
population comparable to the MOL algorithms' (the paper does this "for comparison purposes")."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.pareto import rank_and_crowding


class CommandArchive:
    """Every command told so far, with its objectives and the generation it was tried at."""

    def __init__(self, device, keys: tuple[str, ...] = ("command",)):
        self.device = torch.device(device)
        self.keys = tuple(keys)  # the population keys of a decision vector (a task space's: command, terrain)
        self.data: TensorDict | None = None

    def add(self, told: TensorDict) -> None:
        entry = told.select(*self.keys, "objectives", "generation").to(self.device)
        self.data = entry if self.data is None else torch.cat((self.data, entry))

    def __len__(self) -> int:
        return 0 if self.data is None else self.data.shape[0]

    def select(self, n: int) -> TensorDict | None:
        """The ``n`` archived commands NSGA-II survival keeps (all of them when fewer), with rank and
        crowding. Ties break with a generator of its own, so that looking never changes a run."""
        if self.data is None:
            return None
        ties = torch.Generator().manual_seed(len(self))
        keep, rank, crowding = rank_and_crowding(self.data["objectives"], min(n, len(self)), ties)
        out = self.data[keep].clone()
        out["rank"], out["crowding"] = rank[keep], crowding[keep]
        return out
