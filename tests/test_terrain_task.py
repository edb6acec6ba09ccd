"""Terrain in the task space: the task space and its operators, the difficulty objective by hand,
the terrain transform (tiles at every reset, the distance walked), a curriculum's tasks reaching
the env through the collector, the evaluation on tasks and its test sets."""

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs, step_mdp

from mol_torchrl.collectors import CurriculumCollector
from mol_torchrl.curriculum import (
    NSGA2Curriculum,
    ObjectiveSpace,
    RandomCurriculum,
    TerrainObjectiveSpace,
    make_offspring,
    objective_space_for,
    reflect_into,
)
from mol_torchrl.curriculum.fitness import rollout_fitness
from mol_torchrl.envs import FastResetEnv, QuadrupedConfig, QuadrupedEnv, TerrainConfig
from mol_torchrl.metrics import distance_by_tile, evaluate, terrain_tasks, training_terrain_tasks
from mol_torchrl.ppo import collection_policy, make_actor_critic
from mol_torchrl.task import (
    CommandSpace,
    FixedCommands,
    TaskSpace,
    TerrainTask,
    TrackingRewardConfig,
    VelocityCommand,
    terrain_task_of,
)

# a small grid (3 rows x 5 types of 4 m tiles), as tests/test_terrain.py's
SMALL = TerrainConfig(rows=3, tile_size=4.0, border=1.0, platform_size=2.0, spawn_half_width=0.5)


def terrain_env(num_envs, source=None, episode_steps=40, seed=0):
    base = QuadrupedEnv(num_envs, seed=seed, config=QuadrupedConfig(terrain=SMALL, episode_steps=episode_steps),
                        nthread=1)
    env = FastResetEnv(base, VelocityCommand())
    env.append_transform(TerrainTask(source))
    return env


class RandomActions:
    """Uniform actions from a generator of its own."""

    def __init__(self, num_envs):
        self.num_envs, self.generator = num_envs, torch.Generator().manual_seed(0)

    def __call__(self, td):
        return td.set("action", torch.rand(self.num_envs, 12, generator=self.generator) * 2 - 1)


def nearest_tiles(env, requests):
    """The (type, difficulty) of the tiles the env puts each request on."""
    col, row = env.base_env.terrain.tiles_of(requests.numpy())
    return torch.from_numpy(env.base_env.terrain.tile_values(col, row))


def test_the_task_space_is_the_command_box_and_a_tile_and_the_operators_stay_in_it():
    space = TaskSpace.of_terrain(SMALL)
    assert space.dim == 5 and space.names[3:] == ("terrain_type", "difficulty")
    assert space.low.tolist() == [-1, -1, -1, 0, 0] and space.high.tolist() == [1, 1, 1, 4, 1]
    assert space.half_range.tolist() == [1, 1, 1, 2, 0.5] and space.command.dim == 3 and space.rows == 3
    vectors = space.sample(64, generator=torch.Generator().manual_seed(0))
    parts = space.split(vectors)
    assert parts["command"].shape == (64, 3) and parts["terrain"].shape == (64, 2)
    assert torch.equal(space.join(TensorDict(parts, batch_size=[64])), vectors)
    # the operators act on [n, 5] with the task space's bounds
    g = torch.Generator().manual_seed(1)
    children = make_offspring(vectors[:32], vectors[32:], space, g, crossover=1.0, mutation=1.0, strength=2.0)
    assert children.shape == (64, 5)
    assert ((children >= space.low) & (children <= space.high)).all()
    assert not torch.equal(children[:, 3:], vectors[:, 3:])  # the tiles mutate too
    far = torch.tensor([[0.0, 0.0, 0.0, 4.5, -0.25], [0.0, 0.0, 0.0, -9.0, 3.0]])
    assert reflect_into(far, space)[:, 3:].tolist() == [[3.5, 0.25], [0.0, 1.0]]  # reflected; clipped
    # a flat command space keeps its one key, the very tensor
    flat = CommandSpace()
    commands = flat.sample(4)
    assert flat.population_keys == ("command",) and flat.command is flat
    assert flat.join(TensorDict(flat.split(commands), batch_size=[4])) is commands
    with pytest.raises(ValueError, match="at least two terrain types"):
        TaskSpace(types=("rough",))


def test_the_difficulty_objective_by_hand_on_a_tiny_batch():
    """Three envs over 3 steps: two track their command exactly, (1, 0, 0) and (0, 1, 0) (positive
    reward 2: angle and magnitude terms 1 each), on tiles whose difficulty changes over the steps
    (means 0.6 and 1.0); the third's velocity is NaN (scored as achieving nothing). The fifth
    objective is difficulty x positive: 1.2, 2.0, 0; the first four are Algorithm 1's."""
    objectives = TerrainObjectiveSpace(TaskSpace())
    assert objectives.num_objectives == 5 and isinstance(objective_space_for(TaskSpace()), TerrainObjectiveSpace)
    assert type(objective_space_for(CommandSpace())) is ObjectiveSpace
    command = torch.tensor([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])[:, None].expand(3, 3, 3)
    velocity = command.clone()
    velocity[2] = float("nan")
    terrain = torch.tensor([[[0.0, 0.5], [0.0, 0.5], [0.0, 0.8]],   # mean 0.6
                            [[2.0, 1.0], [2.0, 1.0], [2.0, 1.0]],   # mean 1.0
                            [[4.0, 1.0], [4.0, 1.0], [4.0, 1.0]]])
    batch = TensorDict(command=command, terrain=terrain, next=TensorDict(velocity=velocity, batch_size=[3, 3]),
                       batch_size=[3, 3])
    measured = rollout_fitness(batch, objectives, TrackingRewardConfig())
    assert measured["positive"].tolist() == [2.0, 2.0, 0.0] and measured["invalid"].tolist() == [False, False, True]
    assert torch.allclose(measured["difficulty"], torch.tensor([0.6, 1.0, 1.0]))
    assert torch.allclose(measured["objectives"][:, 4], torch.tensor([1.2, 2.0, 0.0]))
    achieved = torch.tensor([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    algorithm_1 = ObjectiveSpace().fitness(achieved, torch.tensor([2.0, 2.0, 0.0]))
    assert torch.equal(measured["objectives"][:, :4], algorithm_1) and (algorithm_1[:2].amax(1) > 0).all()
    # on a flat objective space the same batch gives Algorithm 1's four alone
    flat = rollout_fitness(batch, ObjectiveSpace(), TrackingRewardConfig())
    assert torch.equal(flat["objectives"], algorithm_1) and "difficulty" not in flat
    with pytest.raises(ValueError, match="needs the difficulty"):
        objectives.fitness(achieved, measured["positive"])


def test_the_transform_places_every_reset_on_its_source_tile_and_a_reset_may_carry_its_own():
    tiles = torch.tensor([[0.0, 1.0], [1.2, 0.3], [3.6, 0.8], [4.0, 0.0]])
    env = terrain_env(4, FixedCommands(tiles), episode_steps=7)
    check_env_specs(env)
    assert env.fast_reset_applies and terrain_task_of(env) is env.transform[1]
    env.base_env.sim.batch.expand("opt.timestep")[1] = 0.2  # env 1 blows up again and again
    rollout = env.rollout(30, RandomActions(4), break_when_any_done=False)
    assert rollout["next", "done"].sum() >= 4 * 4 and rollout["next", "unstable"].any()
    expected = nearest_tiles(env, tiles)
    assert expected.tolist() == [[0.0, 1.0], [1.0, 0.5], [4.0, 1.0], [4.0, 0.0]]
    assert torch.equal(rollout["terrain"], expected[:, None].expand(4, 30, 2))  # every episode on its tile
    assert torch.equal(rollout["next", "terrain"], expected[:, None].expand(4, 30, 2))
    given = torch.tensor([[2.0, 0.5]]).expand(4, 2)
    assert torch.equal(env.reset(TensorDict(terrain=given, batch_size=[4]))["terrain"], given)
    env.transform[1].set_source(None)  # no source: the env's uniform draws
    drawn = env.reset()["terrain"]
    assert not torch.equal(drawn, expected) and set(drawn[:, 1].tolist()) <= {0.0, 0.5, 1.0}
    with pytest.raises(ValueError, match="terrain requests"):
        env.transform[1].set_source(torch.tensor([[7.0, 0.5]]).expand(4, 2))
        env.reset()


def test_walked_is_the_distance_from_the_tile_centre_where_an_episode_ended():
    tiles = torch.tensor([[0.0, 0.0], [1.0, 1.0], [3.0, 0.5]])
    env = terrain_env(3, tiles, episode_steps=3)
    task, sim, terrain = env.transform[1], env.base_env.sim, env.base_env.terrain
    td = env.reset()
    assert torch.isnan(task.walked).all()  # no episode has ended
    sim.qpos[0, :2] += (1.5, -2.0)  # env 0 moved 2.5 m off its spawn point
    sim.forward()
    for _ in range(3):
        td = step_mdp(env.step(td.set("action", torch.zeros(3, 12))))
    assert td["done"].all()  # the episodes' last step: TorchRL resets them now
    col, row = terrain.tiles_of(tiles.numpy())
    cx, cy = terrain.tile_center(col, row)
    expected = np.hypot(sim.qpos[:, 0] - cx, sim.qpos[:, 1] - cy)  # where each episode ended
    assert expected[0] > 1.5 and expected[1:].max() < math.sqrt(2) * SMALL.spawn_half_width + 0.1
    env.maybe_reset(td)
    np.testing.assert_allclose(task.walked.numpy(), expected, rtol=1e-6)
    env.reset()  # a reset before any step (a rollout's first): the last episode's distances stay
    np.testing.assert_allclose(task.walked.numpy(), expected, rtol=1e-6)


def test_a_curriculums_tasks_reach_the_env_through_the_collector():
    """NSGA-II over the task space: each rollout's every step of env i on the tile nearest task i,
    with command i; the told population has the five objectives, the difficulty walked and the
    distance walked; the next generation's tiles reach the env too."""
    env = terrain_env(6, episode_steps=12)
    # env 2 is reset again and again, on the same tile: at 0.2 s a step its simulation blew up
    # under some actors' actions only (none in 1 of 8 initialisations), at 1 s under every one
    env.base_env.sim.batch.expand("opt.timestep")[2] = 1.0
    space = TaskSpace.of_terrain(SMALL)
    curriculum = NSGA2Curriculum(space, 6, num_objectives=5, seed=0)
    torch.manual_seed(0)  # the actor's initialisation, whatever ran before in this process
    actor, _, _ = make_actor_critic(env.action_spec, env.base_env.observation_dim)
    collector = CurriculumCollector(env, collection_policy(actor), curriculum, rollouts_per_generation=2,
                                    total_rollouts=4)
    assert isinstance(collector.objective_space, TerrainObjectiveSpace)
    generations = set()
    for rollout in collector:
        population = rollout.population
        assert set(population.keys()) >= {"command", "terrain", "generation"}
        expected = nearest_tiles(env, population["terrain"])
        assert torch.equal(rollout.batch["terrain"], expected[:, None].expand(6, 12, 2))
        assert torch.equal(rollout.batch["command"], population["command"][:, None].expand(6, 12, 3))
        if rollout.last_of_generation:
            told = rollout.fitness
            assert told["objectives"].shape == (6, 5) and torch.equal(told["difficulty"], expected[:, 1])
            # every env's last episode ended in the rollout (a fall, or its last step); env 2's
            # instabilities end episodes before a step counts, so it may have none measured
            stable = told["walked"][[0, 1, 3, 4, 5]]
            assert torch.isfinite(stable).all() and (stable >= 0).all()
            mastered = told["difficulty"] * told["positive"]
            assert torch.allclose(told["objectives"][:, 4], mastered)
            generations.add(rollout.generation)
    assert generations == {0, 1} and env.base_env.unstable_total > 0  # env 2's resets kept its tile
    parents = curriculum.population()
    assert parents["terrain"].shape == (6, 2) and parents["objectives"].shape == (6, 5)
    # a task-space curriculum needs the terrain transform
    flat = FastResetEnv(QuadrupedEnv(6, seed=0, nthread=1), VelocityCommand())
    with pytest.raises(ValueError, match="holds no TerrainTask"):
        CurriculumCollector(flat, collection_policy(actor), RandomCurriculum(space, 6, num_objectives=5, seed=0))


def test_the_evaluation_walks_each_command_on_its_tile_and_the_test_sets():
    tasks = terrain_tasks(5)
    assert tasks.shape == (405,) and torch.equal(tasks["command"][:27], CommandSpace().grid(3))
    assert torch.equal(tasks["terrain"][::27], torch.tensor([[t, d] for t in range(5) for d in (1 / 3, 2 / 3, 1.0)]))
    assert torch.equal(tasks["command"][27:54], tasks["command"][:27])
    training = training_terrain_tasks(5)
    assert training.shape == (135,) and torch.equal(training["terrain"][:, 1], torch.full((135,), 2 / 3))
    env = TransformedEnv(QuadrupedEnv(4, seed=0, nthread=1, config=QuadrupedConfig(terrain=SMALL, episode_steps=8)),
                         Compose(VelocityCommand(), TerrainTask()))
    actor, _, _ = make_actor_critic(env.action_spec, env.base_env.observation_dim)
    commands = torch.tensor([[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5], [0.5, 0.5, 0.0], [0.0, 0.0, 0.0]])
    tiles = torch.tensor([[0.0, 0.5], [0.0, 0.5], [2.0, 1.0], [2.0, 1.0], [4.0, 0.0]])
    results = evaluate(actor, env, commands, terrain=tiles)  # two chunks of 4 envs
    assert torch.equal(results["terrain"], tiles) and results.shape == (5,)
    rows = distance_by_tile(results)
    assert [(r["type_index"], r["difficulty"], r["tasks"]) for r in rows] == [(0, 0.5, 2), (2, 1.0, 2), (4, 0.0, 1)]
    assert rows[0]["mean_distance"] == pytest.approx(float(results["distance"][:2].mean()))
    assert rows[1]["falls"] == int(results["fell"][2:4].sum())
    with pytest.raises(ValueError, match="one tile a command"):
        evaluate(actor, env, commands, terrain=tiles[:2])
