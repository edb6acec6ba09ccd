"""MOEA/D over command populations (Zhang & Li 2007), the paper's second MOL curriculum.

One subproblem per Das-Dennis weight vector, scalarised by the **Tchebycheff** function (chosen
explicitly: pymoo's default switches to PBI above two objectives). Objectives are maximised, so
the ideal point z is the best value seen per objective and a subproblem minimises
``g(f | w, z) = max_k w_k |z_k - f_k|``. Each generation every subproblem makes one offspring
from two parents of its neighbourhood (the T nearest weights; the whole population with
probability 1 - ``prob_neighbor_mating``) with the same crossover and mutation as NSGA-II, as the
paper does instead of differential evolution.

The n offspring are simulated together (one rollout trains on all of them), so replacement is
batched: each subproblem j takes the best offspring, by g(. | w_j, z), among those whose
neighbourhood contains j, if it is strictly better than its current solution. pymoo's MOEA/D
instead evaluates and replaces one offspring at a time.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.base import Curriculum, check_population_size, td_or_none, to_state
from mol_torchrl.curriculum.operators import (
    PAPER_CROSSOVER,
    PAPER_MUTATION,
    PAPER_STRENGTH,
    RandomImmigrants,
    Schedule,
    make_offspring,
)
from mol_torchrl.task.command_space import CommandSpace


def das_dennis(partitions: int, num_objectives: int) -> torch.Tensor:
    """Das-Dennis weights: every vector of multiples of 1/partitions summing to 1,
    C(partitions + m - 1, m - 1) of them, [n, m] float64."""
    if partitions < 1 or num_objectives < 1:
        raise ValueError(f"partitions={partitions}, num_objectives={num_objectives}: expected both >= 1.")

    def compositions(total: int, parts: int):
        if parts == 1:
            yield (total,)
            return
        for first in range(total, -1, -1):
            for rest in compositions(total - first, parts - 1):
                yield (first, *rest)

    return torch.tensor(list(compositions(partitions, num_objectives)), dtype=torch.float64) / partitions


def partitions_for(population_size: int, num_objectives: int) -> int:
    """The Das-Dennis partition count whose number of weights is nearest ``population_size``."""
    counts = {h: math.comb(h + num_objectives - 1, num_objectives - 1) for h in range(1, 200)}
    return min(counts, key=lambda h: (abs(counts[h] - population_size), h))


def nearest_weights(weights: torch.Tensor, k: int, chunk: int = 1024) -> torch.Tensor:
    """Indices [n, k] of each weight's k nearest weights (itself first), a chunk of rows at a time."""
    rows = [torch.cdist(weights[s : s + chunk], weights).topk(k, largest=False, sorted=True).indices
            for s in range(0, weights.shape[0], chunk)]
    return torch.cat(rows)


def two_distinct(rows: int, pool: int, generator: torch.Generator) -> torch.Tensor:
    """[rows, 2] pairs of distinct indices drawn uniformly from range(pool) (pool >= 2)."""
    first = torch.randint(pool, (rows,), generator=generator)
    second = torch.randint(pool - 1, (rows,), generator=generator)
    second = second + (second >= first).long()  # skip the first: uniform over the others
    return torch.stack((first, second), dim=1)


def tchebycheff(objectives: torch.Tensor, weights: torch.Tensor, ideal: torch.Tensor) -> torch.Tensor:
    """g(f | w, z) = max_k w_k |z_k - f_k| for broadcastable [..., m] inputs (smaller is better)."""
    return (weights * (ideal - objectives).abs()).amax(-1)


class MOEADCurriculum(RandomImmigrants, Curriculum):
    """MOEA/D with Tchebycheff decomposition; the population size is the number of weights.

    Args:
        space, num_objectives, seed, device: see :class:`Curriculum`.
        population_size: the size wanted; the Das-Dennis partitions whose weight count is nearest
            are used (50 with 4 objectives: 5 partitions, 56 weights), unless ``partitions`` is given.
        partitions: Das-Dennis partitions (overrides ``population_size``).
        neighbors: neighbourhood size T.
        prob_neighbor_mating: probability of mating within the neighbourhood.
        crossover, mutation, strength: schedules, as for NSGA-II.
        fitness, immigrants: named variants, as for NSGA-II.

    Examples:
        >>> from mol_torchrl.curriculum import MOEADCurriculum
        >>> from mol_torchrl.task import CommandSpace
        >>> MOEADCurriculum(CommandSpace(), population_size=50, seed=0).population_size  # 4 objectives: 56 weights
        56
    """

    def __init__(
        self,
        space: CommandSpace | None = None,
        population_size: int = 50,
        *,
        num_objectives: int = 4,
        partitions: int | None = None,
        neighbors: int = 20,
        prob_neighbor_mating: float = 0.9,
        crossover: Schedule = PAPER_CROSSOVER,
        mutation: Schedule = PAPER_MUTATION,
        strength: Schedule = PAPER_STRENGTH,
        seed: int | None = None,
        device: torch.device | str = "cpu",
        fitness=None,
        immigrants: float = 0.0,
    ):
        check_population_size(population_size)  # before the base class: it picks the partitions
        self.partitions = partitions or partitions_for(population_size, num_objectives)
        weights = das_dennis(self.partitions, num_objectives)
        super().__init__(space, weights.shape[0], num_objectives=num_objectives, seed=seed, device=device,
                         fitness=fitness)
        self._set_immigrants(immigrants)
        if not 1 <= neighbors:
            raise ValueError(f"neighbors={neighbors}: expected at least 1.")
        self.weights = weights.float().to(self.device)
        self.num_neighbors = min(neighbors, self.population_size)
        self.neighbors = nearest_weights(weights, self.num_neighbors).to(self.device)
        self.prob_neighbor_mating = prob_neighbor_mating
        self.crossover, self.mutation, self.strength = crossover, mutation, strength
        self.solutions: TensorDict | None = None  # one per subproblem
        self.ideal: torch.Tensor | None = None

    def _ask(self) -> torch.Tensor:
        n = self.population_size
        if self.solutions is None:
            return self.space.sample(n, generator=self.generator)
        t = self.num_neighbors
        # two distinct parents per subproblem: from its neighbourhood, or from everyone
        local = torch.gather(self.neighbors, 1, two_distinct(n, t, self.generator).to(self.device))
        anywhere = two_distinct(n, n, self.generator).to(self.device)
        within = (torch.rand(n, 1, generator=self.generator) < self.prob_neighbor_mating).to(self.device)
        parents = torch.where(within, local, anywhere) if t >= 2 else anywhere
        command = self.space.join(self.solutions)
        g = self.generation
        children = make_offspring(
            command[parents[:, 0]], command[parents[:, 1]], self.space, self.generator,
            crossover=self.crossover(g), mutation=self.mutation(g), strength=self.strength(g),
        )
        children = children[:n]  # the first child of each subproblem's pair
        return self._with_immigrants(children, anywhere=True)  # not always the same subproblems'

    def _tell(self, told: TensorDict) -> None:
        offspring = told.select(*self.space.population_keys, "objectives", "generation")
        f = offspring["objectives"]
        if self.solutions is None:
            self.solutions, self.ideal = offspring.clone(), f.amax(0)
            return
        self.ideal = torch.maximum(self.ideal, f.amax(0))
        n, t = self.population_size, self.num_neighbors
        targets = self.neighbors.reshape(-1)  # subproblem j of each (offspring i, j in B(i)) pair
        source = torch.arange(n, device=self.device).repeat_interleave(t)
        g_new = tchebycheff(f[source], self.weights[targets], self.ideal)
        best = torch.full((n,), torch.inf, device=self.device).scatter_reduce(0, targets, g_new, "amin")
        # the offspring reaching each subproblem's best (the lowest index on ties)
        is_best = g_new == best[targets]
        winner = torch.full((n,), n, device=self.device, dtype=torch.int64).scatter_reduce(
            0, targets[is_best], source[is_best], "amin"
        )
        current = tchebycheff(self.solutions["objectives"], self.weights, self.ideal)
        replace = (best < current) & (winner < n)
        self.solutions[replace] = offspring[winner[replace]]

    def population(self) -> TensorDict:
        if self.solutions is None:
            return self.ask()
        out = self.solutions.clone()
        out["weights"] = self.weights
        return out

    def _state(self) -> dict:
        return {"solutions": to_state(self.solutions), "ideal": self.ideal}

    def _load_state(self, state: dict) -> None:
        self.solutions = td_or_none(state["solutions"], self.device)
        self.ideal = None if state["ideal"] is None else state["ideal"].to(self.device)
