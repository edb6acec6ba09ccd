"""``--scenario rough`` end to end: the recipe's smoke preset trains on it with the MOL curricula,
Random and legged_gym's baseline, records the terrain evaluation, resumes as if it had been longer,
streams the heightfield and the population's tiles to Rerun, and play.py draws its frames."""

import json

import pytest
import torch
from recordings import column, read
from scripts import load

from mol_torchrl.envs import TerrainConfig
from mol_torchrl.run import FinalMetrics, upgrade

ppo_mol = load("recipes/ppo_mol.py")
play = load("recipes/play.py")

SAME = ("grid_mean_distance", "population_mean_distance", "quadrant_density", "mean_reward_curve", "simulations",
        "eval_curve", "curriculum_curve", "grid_distance_per_command", "terrain_mean_distance_over_draws",
        "terrain_tiles")


def rough(out, *args):
    """The smoke preset on rough with 10-step episodes (a quarter of its cost), no PNGs."""
    return ppo_mol.main(["--preset", "smoke", "--scenario", "rough", "--episode-steps", "10", "--no-figures",
                         "--out", str(out), *args])


@pytest.mark.parametrize("curriculum", ["nsga2", "nsga3", "moead", "random", "terrain-levels"])
def test_smoke_trains_on_rough(tmp_path, curriculum):
    # the terrain evaluation during training is the same for every curriculum: one run checks it
    evaluations = ["--eval-every", "1" if curriculum == "nsga2" else "0"]
    metrics = rough(tmp_path, "--curriculum", curriculum, *evaluations)
    assert metrics["simulations"] >= 40
    tiles = metrics["terrain_tiles"]  # 27 commands on three levels of each of the five types
    types = ("rough", "slope", "steps", "slope_inverted", "steps_inverted")
    assert [(t["type"], t["difficulty"]) for t in tiles] == [(name, d) for name in types for d in (0.3333, 0.6667, 1.0)]
    assert all(t["tasks"] == 27 and len(t["mean_distance_draws"]) == 1 for t in tiles)
    mean = sum(t["mean_distance"] for t in tiles) / len(tiles)
    assert metrics["terrain_mean_distance_over_draws"] == pytest.approx(mean)
    assert len(metrics["eval_curve"]) == (3 if curriculum == "nsga2" else 0)  # smoke: 3 generations
    assert all("terrain_distance" in p and "grid_distance" in p for p in metrics["eval_curve"])
    # MOEA/D: the Das-Dennis weight count nearest the smoke's 8 in 5 objectives is 5 (the next is 15)
    assert len(metrics["population_commands"]) == (5 if curriculum == "moead" else 8)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["schema_version"] == 2 and FinalMetrics.read(tmp_path / "metrics.json").terrain_tiles == tiles
    assert upgrade(saved)["terrain_tiles"] == tiles
    if curriculum == "terrain-levels":
        assert "curriculum/terrain_level_mean" in metrics["curriculum_curve"][-1]


def test_a_flat_runs_record_has_no_terrain_field(tmp_path):
    metrics = ppo_mol.main(["--preset", "smoke", "--episode-steps", "10", "--total-simulations", "16",
                            "--out", str(tmp_path)])
    assert not any(key.startswith("terrain") for key in metrics)
    assert not any("terrain" in key for point in metrics["eval_curve"] for key in point)
    assert FinalMetrics.read(tmp_path / "metrics.json").terrain_tiles is None


def test_resume_extends_a_rough_run_as_if_it_had_been_longer(tmp_path):
    """tests/test_resume.py's test on rough with legged_gym's levels (the curriculum with the most
    state: levels, archive, the distances walked): two generations, or one then one more."""
    longer = rough(tmp_path / "longer", "--curriculum", "terrain-levels", "--total-simulations", "32")
    rough(tmp_path / "extended", "--curriculum", "terrain-levels", "--total-simulations", "16")
    extended = ppo_mol.main(["--out", str(tmp_path / "extended"), "--resume", "--total-simulations", "32"])
    assert len(longer["curriculum_curve"]) == 2 and len(longer["eval_curve"]) == 2
    for key in SAME:
        assert extended[key] == longer[key], key


def test_the_viewer_draws_the_heightfield_and_the_tiles_and_play_walks_a_tile_and_draws_frames(tmp_path, capsys):
    """One rough run streamed to a file: the heightfield (static, every other vertex of the 0.1 m
    field), the grid of tiles and each generation's tasks in the (type, difficulty) plane; then
    play.py on that run, on the tile asked, its recording and its frame strip."""
    path, run = tmp_path / "rough.rrd", tmp_path / "run"
    rough(run, "--total-simulations", "32", "--rerun", f"save:{path}")
    data = read(path)
    positions = column(data["/robot/terrain"], "Mesh3D:vertex_positions")
    rows, cols = TerrainConfig().grid_shape
    assert len(positions) == 1 and len(positions[0]) == ((rows + 1) // 2) * ((cols + 1) // 2)
    assert column(data["/robot/terrain"], "Mesh3D:triangle_indices")
    tiles = column(data["/terrain_space/tiles"], "Points2D:positions")
    assert len(tiles) == 1 and len(tiles[0]) == 50  # logged once: five types x ten rows
    population = column(data["/terrain_space/population"], "Points2D:positions")
    assert len(population) == 2 and all(len(p) == 8 for p in population)  # 2 generations of 8 tasks
    points = torch.tensor(population[-1])
    assert ((points[:, 0] >= 0) & (points[:, 0] <= 4) & (points[:, 1] >= 0) & (points[:, 1] <= 1)).all()

    capsys.readouterr()
    strip = tmp_path / "steps.png"
    play.main(["--checkpoint", str(run), "--terrain", "steps", "1.0", "--steps", "12", "--rerun",
               f"save:{tmp_path / 'play.rrd'}", "--frames", str(strip), "--frame-count", "3"])
    out = capsys.readouterr().out
    assert "on the tile nearest steps at difficulty 1" in out and "mean achieved" in out
    assert "/robot/terrain" in read(tmp_path / "play.rrd")
    with pytest.raises(SystemExit):
        play.main(["--checkpoint", str(run), "--terrain", "lava", "0.5", "--rerun", "off"])
    assert "expected a type of" in capsys.readouterr().err
    if "no frames" in out:
        pytest.skip(out.strip().splitlines()[-1])
    from matplotlib.image import imread

    assert f"saved {strip} (3 frames)" in out and imread(strip).shape[:2] == (240, 3 * 320)
