"""Algorithm 1's fitness, in one place: from the rollout of a population of commands to the
objectives a curriculum is told. Per command, the mean achieved velocity and the mean positive
reward over its simulation (the positive part of eq. (1): :func:`~mol_torchrl.task.tracking_reward.positive_reward`),
then the velocity projected on the unit sphere and each objective weighed by that reward
(:meth:`~mol_torchrl.curriculum.objective_space.ObjectiveSpace.fitness`).

On a terrain (a :class:`~mol_torchrl.curriculum.objective_space.TerrainObjectiveSpace`), each
command's ``difficulty`` too: the mean over its steps of the difficulty of the tile it walked on
(the env's ``terrain`` output, constant over a generation's rollout: every reset puts the env back
on its task's tile), and the objectives gain the difficulty mastered, ``difficulty x positive``."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from mol_torchrl.curriculum.objective_space import ObjectiveSpace, TerrainObjectiveSpace
from mol_torchrl.task.tracking_reward import TrackingRewardConfig, positive_reward


def rollout_fitness(
    batch: TensorDictBase, objective_space: ObjectiveSpace, reward: TrackingRewardConfig
) -> dict[str, torch.Tensor]:
    """Per env of a [n, T] batch: mean achieved velocity, mean positive reward, objectives, and
    ``invalid``: the envs whose measurement was not finite (a diverging simulation the simulator
    did not catch), scored as a command that achieved nothing (zero velocity, zero reward), so that
    nothing invalid reaches the curriculum."""
    step_velocity = batch["next", "velocity"]
    velocity = step_velocity.mean(-2)
    positive = positive_reward(batch["command"], step_velocity, reward).mean(-2).squeeze(-1)
    invalid = ~(torch.isfinite(velocity).all(-1) & torch.isfinite(positive))
    velocity = torch.where(invalid[:, None], torch.zeros_like(velocity), velocity)
    positive = torch.where(invalid, torch.zeros_like(positive), positive)
    if isinstance(objective_space, TerrainObjectiveSpace):
        difficulty = batch["terrain"][..., 1].mean(-1)
        return {"velocity": velocity, "positive": positive, "difficulty": difficulty,
                "objectives": objective_space.fitness(velocity, positive, difficulty), "invalid": invalid}
    return {"velocity": velocity, "positive": positive, "objectives": objective_space.fitness(velocity, positive),
            "invalid": invalid}


def rollout_positive(batch: TensorDictBase, reward: TrackingRewardConfig) -> torch.Tensor:
    """Per env of a [n, T] batch, the mean positive reward (0 where it is not finite), as
    :func:`rollout_fitness` measures it: a curriculum that counts rollouts (``rollout_results``)
    gets this for each rollout of a generation."""
    positive = positive_reward(batch["command"], batch["next", "velocity"], reward).mean(-2).squeeze(-1)
    return torch.where(torch.isfinite(positive), positive, torch.zeros_like(positive))
