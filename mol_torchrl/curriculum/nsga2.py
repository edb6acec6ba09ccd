"""NSGA-II over command populations (Deb et al. 2002), as the paper's MOL curriculum.

Each generation: binary tournaments on the parents (rank, then crowding) pick parent pairs;
probabilistic uniform crossover and binomial Gaussian mutation (the paper's schedules) make n
offspring, reflected into the command space; the offspring are simulated; parents and offspring
together go through rank-and-crowding survival, which keeps n.

Stale fitness (a decision): a surviving parent keeps the fitness it was measured with, under an
older policy; its ``age`` (generations since it was simulated) is kept in the population. We keep
rather than re-evaluate (re-simulating parents would cost a rollout per generation) or discount
by age (one more hyperparameter): while the policy improves, stale fitness underestimates, so
fresh offspring displace stale parents by themselves; a parent that keeps winning does so against
newly measured competitors.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.base import Curriculum, td_or_none, to_state
from mol_torchrl.curriculum.operators import (
    PAPER_CROSSOVER,
    PAPER_MUTATION,
    PAPER_STRENGTH,
    RandomImmigrants,
    Schedule,
    binary_tournament,
    make_offspring,
)
from mol_torchrl.curriculum.pareto import rank_and_crowding
from mol_torchrl.task.command_space import CommandSpace


class NSGA2Curriculum(RandomImmigrants, Curriculum):
    """NSGA-II with the paper's operators and schedules.

    Args:
        space, population_size, num_objectives, seed, device: see :class:`Curriculum`.
        crossover, mutation, strength: schedules of the crossover probability, per-gene mutation
            probability and mutation strength (relative to the space's half range).
        backend: Pareto ranking backend (see :func:`~mol_torchrl.curriculum.fast_non_dominated_sort`).
        fitness, immigrants, spread: named variants (see :mod:`~mol_torchrl.curriculum.variants`);
            the defaults are the paper's method.

    Examples:
        >>> import torch
        >>> from mol_torchrl.curriculum import NSGA2Curriculum
        >>> from mol_torchrl.task import CommandSpace
        >>> nsga2 = NSGA2Curriculum(CommandSpace(), population_size=8, seed=0)
        >>> population = nsga2.ask()                     # TensorDict [8]: "command" [8, 3], ...
        >>> population["objectives"] = torch.rand(8, 4)  # measured fitness (Algorithm 1), maximised
        >>> nsga2.tell(population)
        >>> nsga2.population()["rank"].shape, nsga2.generation
        (torch.Size([8]), 1)
    """

    def __init__(
        self,
        space: CommandSpace | None = None,
        population_size: int = 50,
        *,
        num_objectives: int = 4,
        crossover: Schedule = PAPER_CROSSOVER,
        mutation: Schedule = PAPER_MUTATION,
        strength: Schedule = PAPER_STRENGTH,
        backend: str = "auto",
        seed: int | None = None,
        device: torch.device | str = "cpu",
        fitness=None,
        immigrants: float = 0.0,
        spread: bool = False,
    ):
        super().__init__(space, population_size, num_objectives=num_objectives, seed=seed, device=device,
                         fitness=fitness)
        self._set_immigrants(immigrants)
        self.spread = spread  # survival by the Omni-optimizer's crowding, over commands too
        self.crossover, self.mutation, self.strength = crossover, mutation, strength
        self.backend = backend
        self.parents: TensorDict | None = None

    def _ask(self) -> torch.Tensor:
        n = self.population_size
        if self.parents is None:
            return self.space.sample(n, generator=self.generator)
        pairs = math.ceil(n / 2)
        winners = binary_tournament(self.parents["rank"], self.parents["crowding"], 2 * pairs, self.generator)
        command = self.space.join(self.parents)
        g = self.generation
        children = make_offspring(
            command[winners[:pairs]],
            command[winners[pairs:]],
            self.space,
            self.generator,
            crossover=self.crossover(g),
            mutation=self.mutation(g),
            strength=self.strength(g),
        )
        return self._with_immigrants(children[:n])

    def _tell(self, told: TensorDict) -> None:
        pool = self._survival_pool(told, self.parents)
        keep, rank, crowding = rank_and_crowding(
            pool["objectives"], self.population_size, self.generator, backend=self.backend,
            decisions=self.space.join(pool) if self.spread else None,
        )
        self.parents = pool[keep].clone()
        self.parents["rank"], self.parents["crowding"] = rank[keep], crowding[keep].float()

    def population(self) -> TensorDict:
        return self.parents.clone() if self.parents is not None else self.ask()

    def _state(self) -> dict:
        return {"parents": to_state(self.parents)}

    def _load_state(self, state: dict) -> None:
        self.parents = td_or_none(state["parents"], self.device)
