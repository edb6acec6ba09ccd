"""The interface every command curriculum shares: ask / tell over TensorDict populations.

    curriculum = NSGA2Curriculum(CommandSpace(), population_size=50, seed=0)
    for generation in range(...):
        population = curriculum.ask()                 # TensorDict [n]: "command" [n, 3], ...
        ...train on population["command"], measure...
        population["objectives"] = objective_space.fitness(achieved_velocity, positive_reward)
        curriculum.tell(population)                   # fitness of the asked commands

``ask`` is idempotent until ``tell``; ``tell`` takes the asked population with ``"objectives"``
[n, m] (maximised; m = 4 for 3-D commands, 5 on a terrain) and, where an algorithm needs it, ``"positive"`` [n]
(ADR) or ``"velocity"``. ``population()`` is the algorithm's current set (for metrics), and
``state_dict()``/``load_state_dict()`` make a curriculum resumable mid-run: a restored curriculum
gives the same next ``ask()``.

The algorithms breed decision vectors [n, d], points of their space; the space says which
population keys hold them (``space.population_keys``, ``space.split``, ``space.join``): a command
space, ``command`` alone; a :class:`~mol_torchrl.task.TaskSpace`, ``command`` [n, 3] and
``terrain`` [n, 2] (a tile), so that one algorithm evolves commands, or commands with their tiles.
"""

from __future__ import annotations

import abc
from typing import NamedTuple

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.pareto import check_objectives
from mol_torchrl.task.command_space import CommandSpace


def check_population_size(population_size) -> None:
    """Raise a clear error unless ``population_size`` is a positive integer."""
    if isinstance(population_size, bool) or not isinstance(population_size, int) or population_size <= 0:
        raise ValueError(f"population_size={population_size!r}: expected a positive integer.")


class VariantValues(NamedTuple):
    """A fitness variant's value for each command it was last told (``magnitude``: the speed factor)."""

    name: str
    commands: torch.Tensor  # [n, d]
    values: torch.Tensor  # [n]


class Immigrants(NamedTuple):
    """The last told generation's commands and which of them were uniform draws."""

    commands: torch.Tensor  # [n, d]
    mask: torch.Tensor  # [n] bool


class Bounds(NamedTuple):
    """A box in command space (ADR's sampling bounds)."""

    low: torch.Tensor  # [d]
    high: torch.Tensor  # [d]


class Curriculum(abc.ABC):
    """Base class: population size, command space, generator, device, generation counter.

    Args:
        space: the command space, or a task space (command and tile): any box, the algorithms are
            generic over decision vectors.
        population_size: commands per generation (> 0).
        num_objectives: objectives per command (d + 1 for the objective space of Algorithm 1, d + 2
            on a terrain: :func:`~mol_torchrl.curriculum.objective_space.objective_space_for`).
        seed: seed of the curriculum's own CPU ``torch.Generator``.
        device: where the population's tensors live.
        fitness: a named variant's objectives (see :mod:`~mol_torchrl.curriculum.variants`): called
            on the told population (command, velocity, positive, Algorithm 1's objectives), its
            result replaces the objectives the algorithm selects on. None: the paper's.
    """

    # whether tell() wants each rollout's per-command results too (``rollout_positive`` [n, R]):
    # the curriculum collector measures them only for a curriculum that says so
    rollout_results: bool = False

    def __init__(
        self,
        space: CommandSpace | None = None,
        population_size: int = 50,
        *,
        num_objectives: int = 4,
        seed: int | None = None,
        device: torch.device | str = "cpu",
        fitness=None,
    ):
        check_population_size(population_size)
        if num_objectives < 1:
            raise ValueError(f"num_objectives={num_objectives}: expected at least 1.")
        self.space = space or CommandSpace()
        self.population_size = population_size
        self.num_objectives = num_objectives
        self.device = torch.device(device)
        self.generator = torch.Generator()
        self.generator.manual_seed(seed if seed is not None else int(torch.randint(2**62, ()).item()))
        self.generation = 0
        self._asked: TensorDict | None = None
        self.last_told: TensorDict | None = None
        self.fitness = fitness  # a named variant's re-scoring of the told objectives (curriculum.variants)

    # ---------------------------------------------------------------- the interface
    def ask(self) -> TensorDict:
        """The population [n] to simulate next (the same one until ``tell``)."""
        if self._asked is None:
            vectors = self._ask().to(self.device)
            self._asked = TensorDict(
                **self.space.split(vectors),
                generation=torch.full((vectors.shape[0],), self.generation, device=self.device),
                batch_size=[vectors.shape[0]],
                device=self.device,
            )
            self._annotate(self._asked)
        return self._asked.clone()

    def tell(self, population: TensorDict) -> None:
        """Take the measured fitness (``"objectives"`` [n, m]) of the population ``ask`` gave."""
        if self._asked is None:
            raise RuntimeError("tell() before ask(): there is no population to take fitness for.")
        n = self._asked.shape[0]
        if population.batch_size != (n,):
            raise ValueError(f"tell() got a population of batch size {tuple(population.batch_size)}; expected ({n},).")
        if "objectives" not in population.keys():
            raise ValueError("tell() needs the population's 'objectives' [n, m].")
        objectives = check_objectives(population.get("objectives").to(self.device).float())
        if objectives.shape != (n, self.num_objectives):
            raise ValueError(f"objectives have shape {tuple(objectives.shape)}; expected ({n}, {self.num_objectives}).")
        told = self._asked.clone()
        for key in population.keys():
            if key not in told.keys():
                told.set(key, population.get(key).to(self.device))
        told.set("objectives", objectives)
        if self.fitness is not None:  # a variant: its own objectives from what was measured
            told.set("paper_objectives", objectives)
            told.set("objectives", check_objectives(self.fitness(told).to(self.device).float()))
        self._tell(told)
        self.last_told = told  # for the recipe's immigrants.png; not checkpointed (None after a resume)
        self._asked = None
        self.generation += 1

    @abc.abstractmethod
    def population(self) -> TensorDict:
        """The algorithm's current population, with ``"command"`` and ``"objectives"`` once told."""

    # ---------------------------------------------------------------- for subclasses
    @abc.abstractmethod
    def _ask(self) -> torch.Tensor:
        """New decision vectors [n, d] (commands, or tasks) for this generation."""

    @abc.abstractmethod
    def _tell(self, told: TensorDict) -> None:
        """Update from the asked population with its (validated) objectives."""

    def _survival_pool(self, told: TensorDict, parents: TensorDict | None) -> TensorDict:
        """What a (mu + lambda) survival picks from: the parents, a generation older, then the told
        offspring at age 0 (their decision vectors, objectives and generation)."""
        keys = (*self.space.population_keys, "objectives", "generation")
        offspring = told.select(*keys)
        offspring["age"] = torch.zeros(offspring.shape[0], dtype=torch.int64, device=self.device)
        if parents is None:
            return offspring
        older = parents.select(*keys, "age")
        older["age"] = older["age"] + 1
        return torch.cat((older, offspring))

    def _annotate(self, asked: TensorDict) -> None:  # noqa: B027 (optional hook)
        """Add algorithm-specific entries to a freshly asked population."""

    def diagnostics(self) -> dict[str, float]:
        """Algorithm-specific figures of the current state, logged each generation (none by default)."""
        return {}

    def artifacts(self) -> dict[str, tuple]:
        """What the viewer and a run's PNGs draw of the curriculum beside its population, by name
        (absent when there is nothing to draw):

        - ``"variant"``: :class:`VariantValues`, what a named fitness variant gave each command it
          was last told;
        - ``"immigrants"``: :class:`Immigrants`, the last told generation's uniform draws;
        - ``"bounds"``: :class:`Bounds`, a box the curriculum samples in (ADR's).
        """
        out = {}
        if self.fitness is not None and self.fitness.last is not None:
            out["variant"] = VariantValues(self.fitness.name, self.fitness.last_commands, self.fitness.last)
        told = self.last_told
        if told is not None and "immigrant" in told.keys() and bool(told["immigrant"].any()):
            out["immigrants"] = Immigrants(told["command"], told["immigrant"])
        return out

    def _state(self) -> dict:
        return {}

    def _load_state(self, state: dict) -> None:  # noqa: B027 (optional hook)
        """Restore what ``_state`` saved."""

    # ---------------------------------------------------------------- checkpointing
    def state_dict(self) -> dict:
        return {
            "algorithm": type(self).__name__,
            "population_size": self.population_size,
            "generation": self.generation,
            "generator": self.generator.get_state(),
            "asked": None if self._asked is None else self._asked.cpu().to_dict(),
            **({"fitness": self.fitness.state_dict()} if self.fitness is not None else {}),
            **self._state(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore a :meth:`state_dict` of this algorithm at this population size (refused otherwise)."""
        for key, mine in (("algorithm", type(self).__name__), ("population_size", self.population_size)):
            theirs = state.get(key, mine)  # absent in checkpoints written before these were kept
            if theirs != mine:
                raise ValueError(f"the state is of {key} {theirs!r}; this curriculum has {mine!r}.")
        self.generation = int(state["generation"])
        self.generator.set_state(state["generator"])
        asked = state["asked"]
        self._asked = None if asked is None else TensorDict(asked, batch_size=[len(asked["command"])]).to(self.device)
        if self.fitness is not None:
            self.fitness.load_state_dict(state["fitness"])
        self._load_state(state)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(population_size={self.population_size}, generation={self.generation})"


def td_or_none(data: dict | None, device) -> TensorDict | None:
    """A state_dict's population back as a TensorDict on ``device``."""
    if data is None:
        return None
    n = len(next(iter(data.values())))
    return TensorDict(data, batch_size=[n]).to(device)


def to_state(td: TensorDict | None) -> dict | None:
    return None if td is None else td.cpu().to_dict()
