"""NSGA-III over command populations (Deb & Jain 2014), a many-objective MOL curriculum.

With four objectives most of an NSGA-II pool is non-dominated, so crowding distance decides most
of survival; NSGA-III decides it by spread over reference directions instead. Each generation:
parents picked **at random** (Deb & Jain's NSGA-III has no tournament on rank; pymoo's NSGA3
compares by constraint violation, then at random, which for unconstrained commands is the same),
with replacement; the paper's crossover and mutation with their schedules make n offspring,
reflected into the command space, as for NSGA-II; the offspring are simulated; parents and
offspring together go through reference-direction survival
(:func:`~mol_torchrl.curriculum.reference_survival.reference_direction_survival`: fronts, then
normalisation, association and niching on the front that does not fit), which keeps n. The first
generation's population goes through survival too (pymoo's ``advance_after_initial_infill``):
that sets the normalisation's points and every command's niche.

Reference directions (a choice): Das-Dennis with the largest number of partitions whose direction
count does not exceed the population size (4 objectives, 50 commands: 4 partitions, 35
directions), so that each direction can hold a survivor; one partition (the m axes) when even that
exceeds it. pymoo's default population is the direction count; Deb & Jain take the smallest
multiple of four at least as large. Stale fitness: kept, with each survivor's ``age``, as NSGA-II
does (see :mod:`~mol_torchrl.curriculum.nsga2`). Duplicates are not eliminated (pymoo's NSGA3
does so by default), as for NSGA-II.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.base import Curriculum, td_or_none, to_state
from mol_torchrl.curriculum.moead import das_dennis
from mol_torchrl.curriculum.operators import PAPER_CROSSOVER, PAPER_MUTATION, PAPER_STRENGTH, Schedule, make_offspring
from mol_torchrl.curriculum.reference_survival import HyperplaneNormalization, reference_direction_survival
from mol_torchrl.task.command_space import CommandSpace


def partitions_within(population_size: int, num_objectives: int) -> int:
    """The largest Das-Dennis partition count with at most ``population_size`` directions (1 if none)."""
    if num_objectives == 1:
        return 1  # one direction whatever the partitions
    h = 1
    while math.comb(h + num_objectives, num_objectives - 1) <= population_size:  # h + 1 partitions fit
        h += 1
    return h


class NSGA3Curriculum(Curriculum):
    """NSGA-III with the paper's operators and schedules.

    Args:
        space, population_size, num_objectives, seed, device, fitness: see :class:`Curriculum`.
        partitions: Das-Dennis partitions of the reference directions (default: the largest whose
            direction count is at most ``population_size``).
        crossover, mutation, strength: schedules, as for NSGA-II.
        backend: Pareto ranking backend (see :func:`~mol_torchrl.curriculum.fast_non_dominated_sort`).

    Attributes:
        reference_directions: the Das-Dennis directions [R, m] (float64); a survivor's ``"niche"``
            indexes them.
        normalization: the ideal, worst, extreme and nadir points, kept across generations.

    Examples:
        >>> import torch
        >>> from mol_torchrl.curriculum import NSGA3Curriculum
        >>> from mol_torchrl.task import CommandSpace
        >>> nsga3 = NSGA3Curriculum(CommandSpace(), population_size=50, seed=0)
        >>> nsga3.reference_directions.shape  # 4 partitions: 35 <= 50 directions (5 would give 56)
        torch.Size([35, 4])
        >>> population = nsga3.ask()
        >>> population["objectives"] = torch.rand(50, 4)  # measured fitness (Algorithm 1), maximised
        >>> nsga3.tell(population)
        >>> sorted(nsga3.population().keys())
        ['age', 'command', 'generation', 'niche', 'objectives', 'rank']
    """

    def __init__(
        self,
        space: CommandSpace | None = None,
        population_size: int = 50,
        *,
        num_objectives: int = 4,
        partitions: int | None = None,
        crossover: Schedule = PAPER_CROSSOVER,
        mutation: Schedule = PAPER_MUTATION,
        strength: Schedule = PAPER_STRENGTH,
        backend: str = "auto",
        seed: int | None = None,
        device: torch.device | str = "cpu",
        fitness=None,
    ):
        super().__init__(space, population_size, num_objectives=num_objectives, seed=seed, device=device,
                         fitness=fitness)
        self.partitions = partitions or partitions_within(population_size, num_objectives)
        self.reference_directions = das_dennis(self.partitions, num_objectives).to(self.device)
        self.normalization = HyperplaneNormalization(num_objectives, self.device)
        self.crossover, self.mutation, self.strength = crossover, mutation, strength
        self.backend = backend
        self.parents: TensorDict | None = None

    def _ask(self) -> torch.Tensor:
        n = self.population_size
        if self.parents is None:
            return self.space.sample(n, generator=self.generator)
        pairs = math.ceil(n / 2)
        chosen = torch.randint(self.parents.shape[0], (2 * pairs,), generator=self.generator).to(self.device)
        command = self.space.join(self.parents)
        g = self.generation
        children = make_offspring(
            command[chosen[:pairs]], command[chosen[pairs:]], self.space, self.generator,
            crossover=self.crossover(g), mutation=self.mutation(g), strength=self.strength(g),
        )
        return children[:n]

    def _tell(self, told: TensorDict) -> None:
        pool = self._survival_pool(told, self.parents)
        keep, rank, niche = reference_direction_survival(
            pool["objectives"], self.population_size, self.reference_directions, self.normalization,
            self.generator, backend=self.backend,
        )
        self.parents = pool[keep].clone()
        self.parents["rank"], self.parents["niche"] = rank[keep], niche[keep]

    def population(self) -> TensorDict:
        return self.parents.clone() if self.parents is not None else self.ask()

    def _state(self) -> dict:
        return {"parents": to_state(self.parents), "normalization": self.normalization.state_dict()}

    def _load_state(self, state: dict) -> None:
        self.parents = td_or_none(state["parents"], self.device)
        self.normalization.load_state_dict(state["normalization"])
