"""The Random baseline: commands uniform over the command space, with the same archive as ADR."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.archive import CommandArchive
from mol_torchrl.curriculum.base import Curriculum, td_or_none, to_state


class RandomCurriculum(Curriculum):
    """Uniform commands each generation; ``population()`` is NSGA-II survival over all commands told.

    Examples:
        >>> from mol_torchrl.curriculum import RandomCurriculum
        >>> from mol_torchrl.task import CommandSpace
        >>> RandomCurriculum(CommandSpace(), population_size=4, seed=0).ask()["command"].shape
        torch.Size([4, 3])
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.archive = CommandArchive(self.device, self.space.population_keys)

    def _ask(self) -> torch.Tensor:
        return self.space.sample(self.population_size, generator=self.generator)

    def _tell(self, told: TensorDict) -> None:
        self.archive.add(told)

    def population(self) -> TensorDict:
        return self.archive.select(self.population_size) if len(self.archive) else self.ask()

    def _state(self) -> dict:
        return {"archive": to_state(self.archive.data)}

    def _load_state(self, state: dict) -> None:
        self.archive.data = td_or_none(state["archive"], self.device)
