"""The collector-level curriculum: a TorchRL ``Collector`` whose every rollout simulates the
curriculum's current population, one command per env for a whole simulation.

A generation is R rollouts of the same n commands (n envs, ``frames_per_batch = n x T`` with T
the episode length: one simulation per env per rollout; each rollout starts from a fresh reset,
whose commands come from the population handed to the task as its command source, a
``FixedCommands``: an env that falls restarts with its command). After the
generation's last rollout, each
command's mean achieved velocity and mean positive reward over that rollout become its fitness
(Algorithm 1, via :class:`ObjectiveSpace`) and go to ``curriculum.tell``; ``ask`` then gives the
next generation.

On a terrain, a curriculum over a :class:`~mol_torchrl.task.TaskSpace` asks tasks: ``command``
and ``terrain`` (a tile) per env. The env's :class:`~mol_torchrl.task.TerrainTask` gets the
population's ``terrain`` as its source as the command transform gets ``command`` (each env placed
on its task's tile at every reset), the fitness gains the difficulty objective
(:class:`~mol_torchrl.curriculum.objective_space.TerrainObjectiveSpace`), and the told population
carries ``walked``, each env's distance from its tile's centre at its last episode's end (what
legged_gym's terrain curriculum decides on). On flat ground none of this runs.

    collector = CurriculumCollector(env, policy, NSGA2Curriculum(space, 50), rollouts_per_generation=6)
    for rollout in collector:               # one Rollout per collector batch
        train(rollout.batch)                # [n, T]
        if rollout.last_of_generation:
            log(rollout.fitness)            # the told population, with its objectives
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.collectors import Collector
from torchrl.envs import TransformedEnv

from mol_torchrl.curriculum.base import Curriculum
from mol_torchrl.curriculum.fitness import rollout_fitness, rollout_positive
from mol_torchrl.curriculum.objective_space import ObjectiveSpace, objective_space_for
from mol_torchrl.task.commands import FixedCommands
from mol_torchrl.task.terrain_task import terrain_task_of
from mol_torchrl.task.velocity_command import velocity_command_of


@dataclass
class Rollout:
    """One collector batch and where it stands in the curriculum."""

    batch: TensorDictBase  # [n, T]
    generation: int
    index: int  # 0 .. R - 1 within the generation
    population: TensorDict  # the commands simulated (as asked)
    fitness: TensorDict | None = None  # the told population, after the generation's last rollout

    @property
    def last_of_generation(self) -> bool:
        return self.fitness is not None


class CurriculumCollector:
    """Drives a TorchRL Collector generation by generation from a curriculum.

    Args:
        env: a batched ``TransformedEnv`` holding a :class:`~mol_torchrl.task.VelocityCommand`;
            its batch size must equal the curriculum's population size.
        policy: the collection policy.
        curriculum: any :class:`Curriculum`.
        objective_space: maps achieved velocities and positive rewards to objectives
            (default: Algorithm 1's for the curriculum's command space; over a task space, with
            the difficulty objective).
        rollouts_per_generation: R.
        total_rollouts: stop after this many rollouts (None: never).
        start_rollout: rollouts already done (when resuming at a generation boundary).
        collector_kwargs: passed to ``Collector`` (``exploration_type``, devices, ...).

    Examples:
        >>> from torchrl.envs import TransformedEnv
        >>> from mol_torchrl.collectors import CurriculumCollector
        >>> from mol_torchrl.curriculum import NSGA2Curriculum
        >>> from mol_torchrl.envs import OBSERVATION_DIM, QuadrupedConfig, QuadrupedEnv
        >>> from mol_torchrl.ppo import collection_policy, make_actor_critic
        >>> from mol_torchrl.task import CommandSpace, VelocityCommand
        >>> env = TransformedEnv(QuadrupedEnv(4, config=QuadrupedConfig(episode_steps=20), seed=0), VelocityCommand())
        >>> actor, critic, norm = make_actor_critic(env.action_spec, OBSERVATION_DIM)
        >>> collector = CurriculumCollector(env, collection_policy(actor), NSGA2Curriculum(CommandSpace(), 4, seed=0),
        ...                                 rollouts_per_generation=2, total_rollouts=2)
        >>> [(r.batch.shape, r.generation, r.last_of_generation) for r in collector]
        [(torch.Size([4, 20]), 0, False), (torch.Size([4, 20]), 0, True)]
    """

    def __init__(
        self,
        env: TransformedEnv,
        policy,
        curriculum: Curriculum,
        *,
        objective_space: ObjectiveSpace | None = None,
        rollouts_per_generation: int = 6,
        total_rollouts: int | None = None,
        start_rollout: int = 0,
        **collector_kwargs,
    ):
        if rollouts_per_generation < 1:
            raise ValueError(f"rollouts_per_generation={rollouts_per_generation}: expected at least 1.")
        self.task = velocity_command_of(env)
        num_envs = env.batch_size.numel()
        if num_envs != curriculum.population_size:
            raise ValueError(
                f"The env runs {num_envs} simulations but {type(curriculum).__name__} has a population of "
                f"{curriculum.population_size}: make them equal (one command per env)."
            )
        self.terrain_task = terrain_task_of(env)  # None on flat ground
        if self.terrain_task is None and "terrain" in curriculum.space.population_keys:
            raise ValueError(f"{type(curriculum).__name__} asks tasks with a terrain tile, but the env holds no "
                             "TerrainTask: compose one after the VelocityCommand, on a QuadrupedEnv with a terrain.")
        self.env, self.curriculum = env, curriculum
        self.objective_space = objective_space or objective_space_for(curriculum.space)
        self.rollouts_per_generation = rollouts_per_generation
        self.total_rollouts = total_rollouts
        self.rollouts_done = start_rollout
        self.curriculum_seconds = 0.0  # time in ask/tell and fitness during the last iteration
        self.invalid_fitness = 0  # commands whose measurement was not finite, scored as achieving nothing
        self._rollout_positive: list[torch.Tensor] = []  # this generation's, for a curriculum that counts rollouts
        steps = env.base_env.episode_steps
        collector_kwargs.setdefault("track_traj_ids", False)  # nothing reads them; a copy per step saved
        self.collector = Collector(
            env, policy, frames_per_batch=num_envs * steps, total_frames=-1, reset_at_each_iter=True,
            auto_register_policy_transforms=False,
            **collector_kwargs,
        )

    def __iter__(self) -> Iterator[Rollout]:
        batches = iter(self.collector)
        first = True
        while self.total_rollouts is None or self.rollouts_done < self.total_rollouts:
            index = self.rollouts_done % self.rollouts_per_generation
            tick = time.perf_counter()
            population = self.curriculum.ask()
            if index == 0 or first:  # a generation's first rollout (or a resumed run's)
                self.task.set_source(FixedCommands(population["command"]))
                if self.terrain_task is not None:  # the tasks' tiles (None: the env draws them)
                    tiles = population.get("terrain", None)
                    self.terrain_task.set_source(None if tiles is None else FixedCommands(tiles))
                first = False
            asked = time.perf_counter()
            batch = next(batches)
            collected = time.perf_counter()
            self.rollouts_done += 1
            fitness = None
            generation = self.curriculum.generation
            if index == 0:
                self._rollout_positive = []
            if self.curriculum.rollout_results and index < self.rollouts_per_generation - 1:
                self._rollout_positive.append(rollout_positive(batch.reshape(population.shape[0], -1),
                                                               self.task.reward_config))
            if index == self.rollouts_per_generation - 1:
                measured = rollout_fitness(batch.reshape(population.shape[0], -1), self.objective_space,
                                           self.task.reward_config)
                self.invalid_fitness += int(measured["invalid"].sum())
                fitness = population.clone().update(measured)
                if self.terrain_task is not None and self.terrain_task.walked is not None:
                    fitness.set("walked", self.terrain_task.walked.to(fitness.device).clone())
                if self.curriculum.rollout_results:  # each rollout's, in order (those since a resume)
                    fitness.set("rollout_positive", torch.stack([*self._rollout_positive, measured["positive"]], -1))
                self.curriculum.tell(fitness)
            self.curriculum_seconds = (asked - tick) + (time.perf_counter() - collected)
            yield Rollout(batch, generation, index, population, fitness)

    def resume_from(self, rollouts_done: int) -> None:
        """Continue counting from ``rollouts_done`` (after restoring a checkpoint)."""
        self.rollouts_done = rollouts_done

    def shutdown(self) -> None:
        self.collector.shutdown()
