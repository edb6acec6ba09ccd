"""Variation operators and hyperparameter schedules, apart from any algorithm (as in pymoo).

All draws come from a caller's CPU ``torch.Generator`` and are moved to the data's device, so a
curriculum is reproducible from its seed whatever device its population lives on.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDict

from mol_torchrl.task.command_space import CommandSpace


def _rand(shape, generator, device) -> torch.Tensor:
    return torch.rand(shape, generator=generator).to(device)


class Schedule:
    """A hyperparameter that takes given values from given generations on.

    ``Schedule((0.5, 0.3, 0.0), at=(0, 50, 100))`` is 0.5 for generations 0-49, 0.3 for 50-99 and
    0.0 from 100 (``mode="step"``, the paper's); ``mode="linear"`` interpolates between the points
    and holds the last value.
    """

    def __init__(self, values: Sequence[float], at: Sequence[int] = (0, 50, 100), mode: str = "step"):
        values, at = tuple(float(v) for v in values), tuple(int(g) for g in at)
        if len(values) != len(at) or not values:
            raise ValueError(f"Schedule needs one value per generation; got values={values}, at={at}.")
        if at[0] != 0:
            raise ValueError(f"Schedule generations must start at 0; got at={at}.")
        if any(b <= a for a, b in zip(at, at[1:])):
            raise ValueError(f"Schedule generations must be strictly increasing; got at={at}.")
        if mode not in ("step", "linear"):
            raise ValueError(f"Schedule mode={mode!r}; expected 'step' or 'linear'.")
        self.values, self.at, self.mode = values, at, mode

    def __call__(self, generation: int) -> float:
        k = max(i for i, g in enumerate(self.at) if g <= generation)
        if self.mode == "step" or k == len(self.at) - 1:
            return self.values[k]
        t = (generation - self.at[k]) / (self.at[k + 1] - self.at[k])
        return self.values[k] + t * (self.values[k + 1] - self.values[k])

    def __repr__(self) -> str:
        return f"Schedule({self.values}, at={self.at}, mode={self.mode!r})"


# the paper's schedules (generations 0, 50, 100), NSGA-II and MOEA/D alike
PAPER_CROSSOVER = Schedule((0.5, 0.3, 0.0))
PAPER_MUTATION = Schedule((0.8, 0.6, 0.4))
PAPER_STRENGTH = Schedule((0.1, 0.05, 0.01))


def binary_tournament(
    rank: torch.Tensor, crowding: torch.Tensor, n_select: int, generator: torch.Generator
) -> torch.Tensor:
    """Indices of ``n_select`` winners of random pairwise tournaments: lower rank wins, then larger
    crowding, then a coin flip."""
    n = rank.shape[0]
    a = torch.randint(n, (n_select,), generator=generator).to(rank.device)
    b = torch.randint(n, (n_select,), generator=generator).to(rank.device)
    coin = _rand((n_select,), generator, rank.device) < 0.5
    same_rank, same_crowding = rank[a] == rank[b], crowding[a] == crowding[b]
    a_wins = (rank[a] < rank[b]) | (same_rank & ((crowding[a] > crowding[b]) | (same_crowding & coin)))
    return torch.where(a_wins, a, b)


def uniform_crossover(
    a: torch.Tensor, b: torch.Tensor, prob: float, generator: torch.Generator
) -> tuple[torch.Tensor, torch.Tensor]:
    """Probabilistic uniform crossover of parent pairs [p, d]: with probability ``prob`` a pair
    swaps each gene with probability 1/2; two children per pair."""
    swap = _rand(a.shape, generator, a.device) < 0.5
    swap &= (_rand((a.shape[0], 1), generator, a.device) < prob)
    return torch.where(swap, b, a), torch.where(swap, a, b)


def gaussian_mutation(
    x: torch.Tensor, prob: float, strength: float, scale: torch.Tensor, generator: torch.Generator
) -> torch.Tensor:
    """Binomial mutation with Gaussian noise: each gene, with probability ``prob``, moves by
    N(0, (strength * scale)^2); ``scale`` [d] is the space's half range (1 for +-1 bounds, so that
    ``strength`` is relative to a velocity of 1.0)."""
    mask = _rand(x.shape, generator, x.device) < prob
    noise = torch.randn(x.shape, generator=generator).to(x.device) * (strength * scale.to(x.device, x.dtype))
    return torch.where(mask, x + noise, x)


def reflect_into(x: torch.Tensor, space: CommandSpace) -> torch.Tensor:
    """Bound handling: reflect values that left the box back into it; a jump so far that its
    reflection lands outside too is clipped to the bound it crossed."""
    low, high = space.low.to(x.device, x.dtype), space.high.to(x.device, x.dtype)
    reflected = torch.where(x > high, 2 * high - x, torch.where(x < low, 2 * low - x, x))
    clipped = torch.maximum(torch.minimum(x, high), low)
    return torch.where((reflected < low) | (reflected > high), clipped, reflected)


def make_offspring(
    parents_a: torch.Tensor,
    parents_b: torch.Tensor,
    space: CommandSpace,
    generator: torch.Generator,
    *,
    crossover: float,
    mutation: float,
    strength: float,
) -> torch.Tensor:
    """Crossover, then mutation, then bound handling: two children per parent pair, [2p, d]."""
    c1, c2 = uniform_crossover(parents_a, parents_b, crossover, generator)
    children = torch.cat((c1, c2))
    children = gaussian_mutation(children, mutation, strength, space.half_range, generator)
    return reflect_into(children, space)


def with_immigrants(children: torch.Tensor, share: float, space: CommandSpace, generator: torch.Generator,
                    *, anywhere: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
    """Replace ``round(share * n)`` of ``children`` [n, d] by uniform draws over ``space`` (random
    immigrants), and say which (a bool mask [n]). By default the last rows, for children that come
    in random order (NSGA-II's tournaments); with ``anywhere``, rows drawn at random, for children
    whose position means something (MOEA/D's: child i is subproblem i's). ``share`` 0 draws nothing."""
    n = children.shape[0]
    k = round(share * n)
    immigrant = torch.zeros(n, dtype=torch.bool, device=children.device)
    if k == 0:
        return children, immigrant
    rows = torch.randperm(n, generator=generator)[:k] if anywhere else torch.arange(n - k, n)
    immigrant[rows.to(children.device)] = True
    children = children.clone()
    children[immigrant] = space.sample(k, generator=generator).to(children.device, children.dtype)
    return children, immigrant


class RandomImmigrants:
    """Mixin for a curriculum with a random-immigrants share (``immigrants``, a named variant):
    :meth:`_with_immigrants` replaces that share of a generation's children by uniform draws, and
    the asked population marks them (``"immigrant"`` [n], for the viewer and ``immigrants.png``;
    none marked in a first generation, uniform draws all)."""

    immigrants: float = 0.0
    _immigrant: torch.Tensor | None = None  # the last _with_immigrants' mask

    def _set_immigrants(self, share: float) -> None:
        if not 0.0 <= share <= 1.0:
            raise ValueError(f"immigrants={share}: expected a share in [0, 1].")
        self.immigrants = share

    def _with_immigrants(self, children: torch.Tensor, *, anywhere: bool = False) -> torch.Tensor:
        children, self._immigrant = with_immigrants(children, self.immigrants, self.space, self.generator,
                                                    anywhere=anywhere)
        return children

    def _annotate(self, asked: TensorDict) -> None:
        if self.immigrants > 0:
            none = torch.zeros(asked.shape[0], dtype=torch.bool)  # a first generation's uniform draws
            asked["immigrant"] = (self._immigrant if self._immigrant is not None else none).to(asked.device)
