"""Named variants of the paper's MOL curricula: one idea each, off unless asked for by name.

``NSGA2Curriculum`` and ``MOEADCurriculum`` without a variant are the paper's method exactly
(Algorithm 1's fitness, offspring from the parents alone): the reproduction. Why these exist:
Algorithm 1 projects the achieved velocity onto the unit sphere, keeping only its direction, and
weighs each objective by the positive reward, so nothing rewards a population for asking for
faster or harder commands, and populations can drift to commands the policy already tracks (the
comparison's reading, docs/comparison.md, says what was seen). Each variant changes one thing:

- ``magnitude`` (fitness): Algorithm 1's objectives times the achieved speed, ``|p| / sqrt(d)``
  with ``p`` the achieved velocity normalised to [-1, 1] by the command bounds but not projected:
  along each vertex's direction a faster tracked command now dominates a slower one, so survival
  pushes the population out to the edge of what the robot can do. The idea of keeping a
  behaviour's magnitude, not just its direction, in the objective space is the issue's first
  candidate; it is what quality-diversity methods do with a behaviour descriptor (MAP-Elites,
  Mouret & Clune 2015).
- ``progress`` (fitness): the positive reward replaced by absolute learning progress, ``|r(c) -
  r(c')|`` with ``c'`` the nearest command told in an earlier generation: ALP-GMM's measure
  (Portelas et al. 2019, "Teacher algorithms for curriculum learning of Deep RL in continuously
  parameterized environments"), so the population goes where the policy is changing, mastered or
  not.
- ``learnability`` (fitness): the positive reward replaced by ``4 q (1 - q)``, ``q`` how much of
  the way from standing still to the command the achieved velocity went (``1 - |v - c| / |c|``,
  clamped to [0, 1]; eq. (3)'s distance against standing still's, as the comparison reads the
  grid): 1 for commands the policy half tracks, 0 for those it tracks fully or not at all (standing
  still, or walking the wrong way). The positive reward cannot play ``q``'s part: standing still
  at a slow command, or walking backwards, scores half of its top. This is the
  zone-of-proximal-development score of unsupervised environment design, a success rate's
  ``p (1 - p)`` (Tzannetos et al. 2023, "Proximal Curriculum for Reinforcement Learning Agents";
  Rutherford et al. 2024, "No Regrets: Investigating and Improving Regret Approximations for
  Curriculum Discovery"), with ``q`` in the success rate's place: where the paper's weight keeps
  the population on mastered commands, this one moves it off them as they are mastered.
- ``immigrants`` (offspring): a quarter of each generation's commands drawn uniformly over the
  command space instead of bred from parents (MOEA/D: at subproblems drawn at random): random
  immigrants (Grefenstette 1992, "Genetic algorithms for changing environments"), the classic
  remedy when fitness drifts under the population, as it does here while the policy learns.
- ``immigrants50`` (offspring): half of each generation uniform, the curriculum choosing the other
  half: the even split of Prioritized Level Replay's fixed replay schedule (Jiang, Grefenstette &
  Rocktaschel 2021, "Prioritized Level Replay"; its reference code's ``level_replay_nu`` = 0.5, the
  probability of a new level instead of a replayed one): it sits midway between uniform sampling
  and the paper's, and asks whether the curriculum's half adds anything to uniform sampling.
- ``spread`` (selection, NSGA-II only): survival's split front is cut, and the tournaments are
  decided, by the Omni-optimizer's crowding (Deb & Tiwari 2008, "Omni-optimizer: A generic
  evolutionary algorithm for single and multi-objective optimization"; pymoo's
  ``calc_omni_crowding_distance``), computed in the objective space and in command space,
  instead of NSGA-II's in the objective space alone. With
  four objectives most of the pool is non-dominated, so the crowding decides most of survival:
  it keeps the survivors apart in command space too, where the paper's keeps them apart only in
  the objective space. A front's extremes get the Omni-optimizer's finite 10 where NSGA-II's get
  infinity; the tournaments compare alike.

Variants compose by name: ``nsga2+magnitude+immigrants`` (see :func:`parse_curriculum`).

ADR has one named variant, a baseline rather than a MOL idea: ``adr+episodes``, which counts one
result per boundary command per rollout with a buffer and step that let its bounds move at the
budgets used here (:mod:`~mol_torchrl.curriculum.adr` gives the arithmetic).
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.objective_space import ObjectiveSpace
from mol_torchrl.task.command_space import CommandSpace

TRACKING_FLOOR = 0.25  # |c| below which "learnability" judges |v - c| against this: half the grid's spacing


class StatelessFitness:
    """A fitness variant with nothing to checkpoint."""

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        """Stateless."""


class MagnitudeFitness(StatelessFitness):
    """Algorithm 1's objectives times the achieved speed ``|normalize(v)| / sqrt(d)`` (in [0, 1])."""

    name = "magnitude"

    def __init__(self, space: CommandSpace):
        self.objective_space = ObjectiveSpace(space.dim, space)
        self.last: torch.Tensor | None = None  # each told command's factor, for the viewer and the PNG

    def __call__(self, told: TensorDict) -> torch.Tensor:
        velocity = told["velocity"]
        speed = self.objective_space.space.normalize(velocity.double()).norm(dim=-1) / math.sqrt(velocity.shape[-1])
        objectives = self.objective_space.fitness(velocity, told["positive"])
        self.last, self.last_commands = speed.clamp(max=1.0).float().cpu(), told["command"].float().cpu()
        return objectives * speed.clamp(max=1.0).unsqueeze(-1).to(objectives.dtype)


class LearningProgress:
    """Algorithm 1's closeness to each vertex times absolute learning progress: ``|r(c) - r(c')|``,
    ``c'`` the nearest (L2, in normalised command space) command told before this generation; in
    the first generation, with nothing to compare with, the positive reward itself."""

    name = "progress"

    def __init__(self, space: CommandSpace):
        self.objective_space = ObjectiveSpace(space.dim, space)
        self.commands: torch.Tensor | None = None  # every command told, normalised
        self.positive: torch.Tensor | None = None
        self.last: torch.Tensor | None = None  # each told command's progress, for the viewer and the PNG

    def progress(self, command: torch.Tensor, positive: torch.Tensor) -> torch.Tensor:
        """ALP of each command against the archive (the positive reward where the archive is empty)."""
        if self.commands is None:
            return positive.float()
        here = self.objective_space.space.normalize(command.double()).float()
        nearest = torch.cdist(here, self.commands.to(here.device)).argmin(dim=1)
        return (positive.float() - self.positive.to(positive.device)[nearest]).abs()

    def __call__(self, told: TensorDict) -> torch.Tensor:
        positive = told["positive"].reshape(-1)
        alp = self.progress(told["command"], positive)
        self.last, self.last_commands = alp.float().cpu(), told["command"].float().cpu()
        normalised = self.objective_space.space.normalize(told["command"].double()).float().cpu()
        self.commands = normalised if self.commands is None else torch.cat((self.commands, normalised))
        self.positive = positive.float().cpu() if self.positive is None else torch.cat(
            (self.positive, positive.float().cpu()))
        return self.objective_space.fitness(told["velocity"], alp)

    def state_dict(self) -> dict:
        return {"commands": self.commands, "positive": self.positive}

    def load_state_dict(self, state: dict) -> None:
        self.commands, self.positive = state["commands"], state["positive"]


class Learnability(StatelessFitness):
    """Algorithm 1's closeness to each vertex times ``4 q (1 - q)``, ``q = 1 - |v - c| / max(|c|,
    TRACKING_FLOOR)`` clamped to [0, 1] (``v`` the achieved mean velocity): 1 at half tracked, 0 at
    standing still, walking the wrong way, or fully tracked."""

    name = "learnability"

    def __init__(self, space: CommandSpace):
        self.objective_space = ObjectiveSpace(space.dim, space)
        self.last: torch.Tensor | None = None  # each told command's learnability, for the viewer and the PNG

    def __call__(self, told: TensorDict) -> torch.Tensor:
        command, velocity = told["command"].float(), told["velocity"].float()
        scale = command.norm(dim=-1).clamp_min(TRACKING_FLOOR)
        q = (1.0 - (velocity - command).norm(dim=-1) / scale).clamp(0.0, 1.0)
        learnability = 4.0 * q * (1.0 - q)
        self.last, self.last_commands = learnability.cpu(), command.cpu()
        return self.objective_space.fitness(told["velocity"], learnability)


FITNESS = {"magnitude": MagnitudeFitness, "progress": LearningProgress, "learnability": Learnability}
OFFSPRING = {"immigrants": 0.25, "immigrants50": 0.5}  # the share of each generation's commands drawn uniformly
SURVIVAL = ("spread",)  # NSGA-II's survival; MOEA/D has none to change
VARIANTS = (*FITNESS, *OFFSPRING, *SURVIVAL)
# ADR's variants: its keyword arguments (the paper's thresholds kept; see curriculum/adr.py)
ADR_VARIANTS = {"episodes": dict(per_rollout=True, buffer_size=50, delta=0.05)}


def parse_curriculum(label: str) -> tuple[str, list[str]]:
    """``"nsga2+magnitude+immigrants"`` -> ``("nsga2", ["magnitude", "immigrants"])``, checked.

    A name is a curriculum of ``CURRICULA`` or a terrain baseline of ``TERRAIN_CURRICULA``
    (``terrain-uniform``, ``terrain-levels``: algorithms of their own, not variants of one, so a
    name without ``+``; like Random's, they take no variant)."""
    from mol_torchrl.curriculum import CURRICULA, TERRAIN_CURRICULA  # the registry imports this module

    name, *variants = label.split("+")
    if name not in CURRICULA and name not in TERRAIN_CURRICULA:
        names = sorted(CURRICULA) + sorted(TERRAIN_CURRICULA)
        raise ValueError(f"curriculum {label!r}: {name!r} is not one of {names}.")
    if name == "adr":
        if len(variants) > 1 or any(v not in ADR_VARIANTS for v in variants):
            raise ValueError(f"curriculum {label!r}: ADR takes at most one variant of {list(ADR_VARIANTS)}.")
        return name, variants
    for variant in variants:
        if variant not in VARIANTS:
            raise ValueError(f"curriculum {label!r}: unknown variant {variant!r}; "
                             f"expected one of {', '.join(VARIANTS)}.")
    if variants and name not in ("nsga2", "moead"):
        raise ValueError(f"curriculum {label!r}: variants apply to the MOL curricula (nsga2, moead) only.")
    if name != "nsga2" and any(v in SURVIVAL for v in variants):
        raise ValueError(f"curriculum {label!r}: {list(SURVIVAL)} change NSGA-II's survival; not for {name!r}.")
    if sum(v in FITNESS for v in variants) > 1:
        raise ValueError(f"curriculum {label!r}: at most one fitness variant of {list(FITNESS)}.")
    if len(set(variants)) != len(variants):
        raise ValueError(f"curriculum {label!r}: a variant is named twice.")
    if sum(v in OFFSPRING for v in variants) > 1:
        raise ValueError(f"curriculum {label!r}: at most one immigrant share of {list(OFFSPRING)}.")
    return name, variants


def variant_options(variants: list[str], space: CommandSpace, name: str = "nsga2") -> dict:
    """The keyword arguments of curriculum ``name`` that switch ``variants`` on."""
    if name == "adr":
        return {k: v for variant in variants for k, v in ADR_VARIANTS[variant].items()}
    options = {}
    for variant in variants:
        if variant in FITNESS:
            options["fitness"] = FITNESS[variant](space)
        elif variant in OFFSPRING:
            options["immigrants"] = OFFSPRING[variant]
        else:
            options[variant] = True
    return options
