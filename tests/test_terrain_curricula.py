"""The terrain baselines: legged_gym's level update by hand (promotion, demotion, the floor, the
top level's wrap), its curriculum's columns, levels and checkpoint; the uniform-terrain baseline's
draws over every tile; the names the recipe accepts and the combinations it refuses."""

import math

import pytest
import torch
from tensordict import TensorDict

from mol_torchrl.curriculum import (
    CURRICULA,
    NSGA2Curriculum,
    TerrainLevelsCurriculum,
    TerrainUniformCurriculum,
    parse_curriculum,
    update_levels,
)
from mol_torchrl.run import parse_config
from mol_torchrl.task import CommandSpace, TaskSpace


def test_the_level_update_by_hand():
    """legged_gym's rule with 10 rows, 8 m tiles and 8 s episodes: up past 4 m; down below
    |c_xy| x 8 x 0.5 = 4 |c_xy| m unless up; the floor at 0; past the last row, a random row."""
    levels = torch.tensor([0, 3, 9, 5, 2, 0, 4])
    walked = torch.tensor([5.0, 1.0, 4.5, float("nan"), 0.5, 0.1, 3.9])
    command_xy = torch.tensor([[0.3, 0.4], [1.0, 0.0], [0.2, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [0.6, 0.8]])
    # thresholds 4 |c_xy|: 2.0, 4.0, 0.8, 4.0, 0.0, 4.0, 4.0
    new, moves = update_levels(levels, walked, command_xy, rows=10, tile_size=8.0, episode_seconds=8.0,
                               generator=torch.Generator().manual_seed(7))
    anywhere = torch.randint(10, (7,), generator=torch.Generator().manual_seed(7))
    assert new.tolist() == [1, 2, int(anywhere[2]), 5, 2, 0, 3]
    # 0: 5 m > 4 m, up; 1: 1 m < 4 m, down; 2: up past row 9, a random row; 3: no episode ended (NaN),
    # kept; 4: 0.5 m is not below 0 m asked (standing still), kept; 5: down from 0, floored; 6: 3.9 < 4, down
    assert moves == {"promoted": 2, "demoted": 3, "passed": 1}


def test_terrain_levels_columns_levels_tell_and_checkpoint():
    space = TaskSpace(rows=10)
    c = TerrainLevelsCurriculum(space, 10, tile_size=8.0, episode_seconds=8.0, seed=0)
    asked = c.ask()
    assert asked["terrain"][:, 0].tolist() == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4]  # floor(i / (n / types))
    assert (c.levels <= 5).all() and len(set(c.levels.tolist())) > 1  # legged_gym's initial levels 0 .. 5
    assert torch.allclose(asked["terrain"][:, 1], c.levels.float() / 9) and torch.equal(asked["level"], c.levels)
    assert ((asked["command"] >= -1) & (asked["command"] <= 1)).all()
    before = c.levels.clone()
    asked["objectives"] = torch.rand(10, 5, generator=torch.Generator().manual_seed(0))
    # half walked 6 m (> 4 m: up), half stood still under a moving command (< 4 |c_xy| m: down)
    asked["walked"] = torch.where(torch.arange(10) < 5, torch.tensor(6.0), torch.tensor(0.0))
    c.tell(asked)
    assert c.levels[:5].tolist() == (before[:5] + 1).tolist()  # from <= 5: no wrap
    assert c.levels[5:].tolist() == (before[5:] - 1).clamp(min=0).tolist()
    assert c.diagnostics()["terrain_promoted"] == 5 and c.diagnostics()["terrain_demoted"] == 5
    assert c.diagnostics()["terrain_level_mean"] == pytest.approx(float(c.levels.float().mean()))
    restored = TerrainLevelsCurriculum(space, 10, seed=99)
    restored.load_state_dict(c.state_dict())
    a, b = c.ask(), restored.ask()
    for key in ("command", "terrain", "level"):
        assert torch.equal(a[key], b[key]), key
    assert restored.diagnostics() == c.diagnostics() and restored.population()["terrain"].shape == (10, 2)
    without = c.ask()
    without["objectives"] = torch.rand(10, 5)
    with pytest.raises(ValueError, match="needs 'walked'"):
        c.tell(without)


def test_terrain_uniform_draws_every_tile_alike():
    space = TaskSpace(rows=10)
    c = TerrainUniformCurriculum(space, 2000, seed=0)
    terrain = c.ask()["terrain"]
    rows = (terrain[:, 1] * 9).round()
    assert torch.allclose(terrain[:, 1], rows / 9)  # exact rows' difficulties
    assert set(terrain[:, 0].tolist()) == {0.0, 1.0, 2.0, 3.0, 4.0}  # whole columns
    counts = torch.bincount((terrain[:, 0] * 10 + rows).long(), minlength=50)
    assert (counts > 0).all()  # every (type, level): 40 expected each
    assert counts.min() >= 20 and counts.max() <= 65  # about 4 standard deviations of a binomial(2000, 1/50)
    assert c.num_objectives == 5


def test_terrain_baselines_need_a_task_space_and_take_no_variant():
    for kind in (TerrainUniformCurriculum, TerrainLevelsCurriculum):
        with pytest.raises(ValueError, match="needs a TaskSpace"):
            kind(CommandSpace(), 8)
    assert parse_curriculum("terrain-levels") == ("terrain-levels", [])
    with pytest.raises(ValueError, match="variants apply to the MOL curricula"):
        parse_curriculum("terrain-uniform+immigrants")
    assert "terrain-levels" not in CURRICULA  # the flat curricula's registry is unchanged


def test_nsga2_evolves_tiles_inside_the_task_space():
    space = TaskSpace(rows=10)
    c = NSGA2Curriculum(space, 20, num_objectives=5, seed=0)
    g = torch.Generator().manual_seed(0)
    for _ in range(4):
        population = c.ask()
        vectors = torch.cat((population["command"], population["terrain"]), 1)
        assert ((vectors >= space.low) & (vectors <= space.high)).all()
        # harder tiles score more on every objective
        population["objectives"] = population["terrain"][:, 1:].expand(20, 5) + 0.01 * torch.rand(20, 5, generator=g)
        c.tell(population)
    assert c.population()["terrain"][:, 1].mean() > 0.6  # survival went to the hard tiles


@pytest.mark.parametrize("args, message", [
    (["--curriculum", "terrain-levels"], "--curriculum 'terrain-levels': expected a terrain scenario"),
    (["--scenario", "rough", "--backend", "warp"], "--backend 'warp': expected cpu with --scenario rough"),
    (["--scenario", "rough", "--curriculum", "nsga2+magnitude"], "no fitness variant with --scenario rough"),
])
def test_the_recipe_refuses_terrain_combinations_it_cannot_run(capsys, args, message):
    with pytest.raises(SystemExit) as exit_info:
        parse_config(["--preset", "smoke", *args])
    assert exit_info.value.code == 2 and message in capsys.readouterr().err


def test_the_rough_scenario_resolves_to_the_nominal_robot_on_the_default_terrain():
    cfg = parse_config(["--preset", "smoke", "--scenario", "rough", "--seed", "3"])
    terrain = cfg.env.terrain(cfg.seed)
    assert cfg.env.robot_scenario() == "nominal" and terrain.seed == 3 and terrain.rows == 10
    assert parse_config(["--preset", "smoke"]).env.terrain(0) is None
    assert math.isclose(TaskSpace.of_terrain(terrain).high[3].item(), 4.0)


def test_a_told_population_over_tasks_keeps_its_tiles_in_the_archive():
    space = TaskSpace(rows=10)
    c = TerrainUniformCurriculum(space, 6, seed=1)
    asked = c.ask()
    asked["objectives"] = torch.rand(6, 5)
    c.tell(asked)
    kept = c.population()
    assert set(kept.keys()) >= {"command", "terrain", "objectives", "rank", "crowding"}
    pairs = {tuple(row.tolist()) for row in torch.cat((asked["command"], asked["terrain"]), 1)}
    assert all(tuple(row.tolist()) in pairs for row in torch.cat((kept["command"], kept["terrain"]), 1))
    assert isinstance(kept, TensorDict)
