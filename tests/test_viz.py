"""Rerun streaming, tested by saving a real recording and reading it back."""

import numpy as np
import pytest
import torch
from pymoo.operators.survival.rank_and_crowding.metrics import calc_crowding_distance
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from recordings import column, read
from scripts import load
from tensordict import TensorDict
from torchrl.envs import Compose, TransformedEnv

from mol_torchrl.curriculum import NSGA2Curriculum, ObjectiveSpace
from mol_torchrl.envs import QuadrupedEnv
from mol_torchrl.task import VelocityCommand
from mol_torchrl.viz import RerunStream, TrackedStates, parse_mode, rank_colors


def pymoo_front_order(objectives: torch.Tensor) -> np.ndarray:
    """Rank + 0.9 x (1 - crowding normalised within the front), from pymoo's sorting and crowding
    (objectives maximised): the display order the viewer colours by, computed independently."""
    f = -objectives.double().numpy()  # pymoo minimises
    _, ranks = NonDominatedSorting().do(f, return_rank=True)
    order = ranks.astype(float)
    for r in np.unique(ranks):
        members = np.flatnonzero(ranks == r)
        # a front of one or two points is all ends: infinite crowding (pymoo's NSGA-II survival too)
        crowding = calc_crowding_distance(f[members]) if len(members) > 2 else np.full(len(members), np.inf)
        finite = np.isfinite(crowding)
        if finite.sum() > 1:
            c = crowding[finite]
            order[members[finite]] += 0.9 * (1 - (c - c.min()) / max(c.max() - c.min(), 1e-12))
        elif finite.any():
            order[members[finite]] += 0.45
    return order


def test_population_per_generation_with_colours_that_follow_ranks(tmp_path):
    path = tmp_path / "run.rrd"
    stream = RerunStream(f"save:{path}")
    curriculum, objectives = NSGA2Curriculum(population_size=12, seed=0), ObjectiveSpace()
    logged = []
    for generation in range(4):
        pop = curriculum.ask()
        velocity = 0.6 * pop["command"]
        positive = torch.rand(12, generator=torch.Generator().manual_seed(generation))
        pop["objectives"] = objectives.fitness(velocity, positive)
        pop["velocity"] = velocity
        curriculum.tell(pop)
        population = curriculum.population()
        stream.log_generation(generation, population, fitness=pop)
        stream.log_scalars(generation, {"reward/total": 0.1 * generation})
        logged.append(population)
    stream.close()
    data = read(path)
    order = np.argsort(column(data["/command_space/population"], "generation"))
    positions = [column(data["/command_space/population"], "Points3D:positions")[i] for i in order]
    colors = [column(data["/command_space/population"], "Points3D:colors")[i] for i in order]
    assert len(positions) == 4 and all(len(p) == 12 for p in positions)  # n points per generation
    for generation, population in enumerate(logged):
        np.testing.assert_allclose(np.array(positions[generation]), population["command"].numpy(), atol=1e-6)
        order = pymoo_front_order(population["objectives"])
        assert colors[generation] == packed(rank_colors(order))  # rank, then crowding within the front
        ranks = population["rank"].numpy()
        for a in range(12):  # a different rank, a different colour
            for b in range(12):
                if ranks[a] != ranks[b]:
                    assert colors[generation][a] != colors[generation][b]
        front = ranks == 0
        if front.sum() > 3:  # one front's members told apart: more than its ends' colour
            assert len({colors[generation][i] for i in np.flatnonzero(front)}) > 1
    assert len(column(data["/training/reward/total"], "Scalars:scalars")) == 4
    assert "/objective_space/vertices" in data and "/command_space/grid" in data
    achieved = column(data["/objective_space/achieved"], "Points3D:positions")
    assert len(achieved) == 4 and all(abs(np.linalg.norm(p) - 1) < 1e-4 for p in achieved[-1])  # on the sphere


def test_tracked_robot_body_poses_per_step(tmp_path):
    path = tmp_path / "gait.rrd"
    base = QuadrupedEnv(4, seed=0)
    env = TransformedEnv(base, Compose(VelocityCommand(), TrackedStates([0, 2])))
    stream = RerunStream(f"save:{path}", model=base.quadruped.mj)
    torch.manual_seed(0)
    td = env.rollout(30, break_when_any_done=False)
    qpos = env.transform[-1].take()
    assert qpos.shape == (2, 30, base.quadruped.mj.nq)
    np.testing.assert_allclose(qpos[:, -1], base.sim.qpos[[0, 2]])  # the last frame is the current state
    stream.log_gait(0, qpos, td["command"][[0, 2], 0].numpy(), td["next", "velocity"][[0, 2]].numpy(),
                    td["next", "joint_pos"][[0, 2]].numpy(), env_ids=[0, 2], foot_geoms=base.quadruped.foot_geom_ids)
    stream.close()
    data = read(path)
    base_body = base.quadruped.base_body_id
    order = np.argsort(column(data[f"/robot/env0/body{base_body}"], "step"))
    translations = [column(data[f"/robot/env0/body{base_body}"], "Transform3D:translation")[i] for i in order]
    assert len(translations) == 30  # one pose per step
    np.testing.assert_allclose(np.array(translations).reshape(30, 3), qpos[0, :, :3], atol=1e-5)  # base pose = qpos[:3]
    steps = column(data[f"/robot/env2/body{base_body}"], "step")
    assert sorted(steps) == list(range(30))
    assert f"/robot/env0/body{base_body}/base" in data  # the geometry, logged once
    joint_steps = column(data["/gait/joints/env2/q1"], "step")
    joints = np.array(column(data["/gait/joints/env2/q1"], "Scalars:scalars")).ravel()[np.argsort(joint_steps)]
    np.testing.assert_allclose(joints, td["next", "joint_pos"][2, :, 1].numpy(), atol=1e-6)
    assert len(column(data["/gait/contacts/env0/foot3"], "Scalars:scalars")) == 30


def test_off_costs_nothing_and_bad_modes_are_refused():
    stream = RerunStream("off")
    assert not stream.enabled
    stream.log_scalars(0, {"a": 1.0})  # no-op
    with pytest.raises(ValueError, match="--rerun 'live'"):
        parse_mode("live")
    with pytest.raises(ValueError, match="save:PATH"):
        parse_mode("save:")


def test_a_failing_viewer_warns_once_and_training_goes_on(tmp_path):
    stream = RerunStream(f"save:{tmp_path / 'x.rrd'}")

    class Broken:
        def log(self, *args, **kwargs):
            raise ConnectionError("viewer closed")

        def set_time(self, *args, **kwargs):
            return None

    stream.rec = Broken()
    with pytest.warns(UserWarning, match="Rerun streaming stopped .*viewer closed.*training goes on"):
        stream.log_scalars(1, {"a": 1.0})
    assert not stream.enabled
    stream.log_scalars(2, {"a": 2.0})  # silent from now on


def test_recipe_streams_to_a_file_with_the_layout_a_replay_opens_on(tmp_path):
    """A training run saved to an .rrd: its populations, losses and gaits, and the default blueprint
    beside them (what a replay of the file opens on: every view at its origin, the time panel on
    ``simulations``, where the last population shows; tests/test_browser.py sees that population
    in a viewer served the way a live run is, with the blueprint sent by the server instead)."""
    ppo_mol = load("recipes/ppo_mol.py")

    path = tmp_path / "train.rrd"
    ppo_mol.main(["--preset", "smoke", "--episode-steps", "10", "--no-figures", "--out", str(tmp_path / "run"),
                  "--rerun", f"save:{path}"])
    data = read(path)
    assert len(column(data["/command_space/population"], "Points3D:positions")) == 3  # 3 generations
    assert any(p.startswith("/training/loss/") for p in data)
    assert any(p.startswith("/gait/velocity/env1/") for p in data)
    blueprint = read(path, blueprint=True)
    # a blueprint component's value is a list of one
    origins = sorted(o for batches in blueprint.values() for o, in column(batches, "ViewBlueprint:space_origin"))
    assert origins == sorted(["/command_space", "/objective_space", "/robot", "/gait/joints", "/gait/velocity",
                              "/gait/contacts", "/training/eval", "/training/reward", "/training/curriculum",
                              "/training/metrics", "/training/loss"])
    assert column(blueprint["/time_panel"], "TimePanelBlueprint:timeline") == [["simulations"]]


def packed(rgb):
    """Rerun's packed RGBA integers of [n, 3] colours (opaque)."""
    return [(int(r) << 24) | (int(g) << 16) | (int(b) << 8) | 255 for r, g, b in rgb]


def test_unranked_points_are_coloured_by_their_pareto_front(tmp_path):
    """A population without ranks, and the told fitness, are coloured by the Pareto fronts of their
    objectives (maximised) and by crowding within each: pymoo's sorting and crowding distance of
    the negated objectives."""
    path = tmp_path / "fronts.rrd"
    stream = RerunStream(f"save:{path}")
    g = torch.Generator().manual_seed(0)
    def objectives():  # continuous (no ties, whose crowding order is arbitrary), few enough axes for fronts
        two = torch.rand(20, 2, generator=g)
        return torch.cat((two, two.flip(-1)), dim=1)

    population = TensorDict(command=torch.rand(20, 3, generator=g) * 2 - 1, objectives=objectives(), batch_size=[20])
    fitness = TensorDict(command=population["command"], velocity=0.5 * population["command"],
                         objectives=objectives(), batch_size=[20])
    stream.log_generation(0, population, fitness=fitness)
    stream.close()
    data = read(path)
    for entity, objectives in (("/command_space/population", population["objectives"]),
                               ("/objective_space/achieved", fitness["objectives"])):
        _, ranks = NonDominatedSorting().do(-objectives.numpy(), return_rank=True)  # pymoo minimises
        assert len(set(ranks.tolist())) >= 3  # several fronts, so that a wrong ranking shows
        colors = column(data[entity], "Points3D:colors")
        assert colors == [packed(rank_colors(pymoo_front_order(objectives)))], entity
