"""Terrain: generation, tile shapes and ranges, placement at reset, heights above the terrain, the
height scan against MuJoCo's own ray casts, flat ground unchanged, refusals."""

import dataclasses
import math
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import Transform, TransformedEnv
from torchrl.envs.utils import check_env_specs

from mol_torchrl.envs import (
    OBSERVATION_DIM,
    SCENARIOS,
    FastResetEnv,
    QuadrupedConfig,
    QuadrupedEnv,
    Robustness,
    TerrainConfig,
    generate_terrain,
    get_scenario,
    load_quadruped,
)
from mol_torchrl.envs.physics import COLUMNS
from mol_torchrl.task import CommandSpace, UniformCommands, VelocityCommand

# a small grid (3 rows x 5 types of 4 m tiles): 0.2 s an env instead of the default's 0.3
SMALL = TerrainConfig(rows=3, tile_size=4.0, border=1.0, platform_size=2.0, spawn_half_width=0.5)
ALL_TILES = torch.tensor([[c, r / 2] for c in range(5) for r in range(3)], dtype=torch.float32)  # (type, d)


def make_env(num_envs=4, terrain=SMALL, seed=0, **config):
    return QuadrupedEnv(num_envs, seed=seed, config=QuadrupedConfig(terrain=terrain, **config), nthread=1)


def tile(terrain, col, row):
    """The [n, n] heights of tile (col, row)."""
    n, b = terrain.config.tile_cells, terrain.config.border_cells
    return terrain.heights[b + row * n: b + (row + 1) * n, b + col * n: b + (col + 1) * n]


def ray_heights(model, x, y):
    """The ground's z under each (x, y) by ``mujoco.mj_ray`` straight down (the robot moved far off)."""
    data = mujoco.MjData(model)
    data.qpos[0] = 1e4
    mujoco.mj_forward(model, data)
    top, geom = 100.0, np.zeros(1, np.int32)
    down = np.array([0.0, 0.0, -1.0])
    return np.array([top - mujoco.mj_ray(model, data, np.array([a, b, top]), down, None, 1, -1, geom)
                     for a, b in zip(np.ravel(x), np.ravel(y))]).reshape(np.shape(x))


def feet_clearance(env):
    """[N, 4] each foot's lowest point above the terrain under it (m)."""
    m, out = env.quadruped, []
    data = mujoco.MjData(m.mj)
    for qpos in env.sim.qpos:
        data.qpos[:] = qpos
        mujoco.mj_kinematics(m.mj, data)
        feet = data.geom_xpos[m.foot_geom_ids]
        out.append(feet[:, 2] - m.mj.geom_size[m.foot_geom_ids, 0] - env.terrain.height_at(feet[:, 0], feet[:, 1]))
    return np.array(out)


def test_generation_is_deterministic_per_seed_and_differs_across_seeds():
    cfg = TerrainConfig()  # the default grid
    a, b, c = generate_terrain(cfg, 0), generate_terrain(cfg, 0), generate_terrain(cfg, 1)
    assert a.shape == cfg.grid_shape == (10 * 80 + 41, 5 * 80 + 41)
    assert np.array_equal(a.data, b.data) and np.array_equal(a.heights, b.heights)
    assert not np.array_equal(a.heights, c.heights)
    # only the rough tiles are random: the pyramids are the same whatever the seed
    assert np.array_equal(tile(a, 1, 9), tile(c, 1, 9)) and not np.array_equal(tile(a, 0, 9), tile(c, 0, 9))
    # a terrain seed of its own overrides the env's; the env's model holds exactly the generated data
    fixed = dataclasses.replace(SMALL, seed=5)
    e1, e2, e3 = make_env(2, fixed, seed=0), make_env(2, fixed, seed=1), make_env(2, SMALL, seed=1)
    assert np.array_equal(e1.quadruped.mj.hfield_data, e2.quadruped.mj.hfield_data)
    assert not np.array_equal(e1.quadruped.mj.hfield_data, e3.quadruped.mj.hfield_data)
    assert np.array_equal(e1.quadruped.mj.hfield_data, e1.terrain.data.ravel())


def test_each_tile_lies_in_its_range_and_rises_with_the_row():
    cfg = TerrainConfig(rows=5, tile_size=4.0, border=1.0, platform_size=2.0, spawn_half_width=0.5)
    terrain = generate_terrain(cfg, 0)
    n, res = cfg.tile_cells, cfg.resolution
    run = (n - round(cfg.platform_size / res)) // 2  # cells from a tile's edge to its platform
    slopes, steps, rough = [], [], []
    for row in range(cfg.rows):
        d = cfg.difficulty(row)
        by_type = {t: tile(terrain, c, row) for c, t in enumerate(cfg.types)}
        if row == 0:  # difficulty 0: flat ground in every column
            assert all(np.abs(h).max() < 1e-9 for h in by_type.values())
        # the slope, measured on a face from the edge to the platform, along the tile's middle
        face = by_type["slope"][n // 2, : run + 1]
        gradient = np.diff(face) / res
        assert np.ptp(gradient) < 1e-5  # planar
        slopes.append(math.atan(gradient.mean()))
        assert slopes[-1] == pytest.approx(cfg.parameter("slope", d), abs=1e-5)
        # the stairs: every rise along the same line is one step height, flat treads between
        rises = np.diff(by_type["steps"][n // 2, : run + 1])
        risers = rises[np.abs(rises) > 1e-6]
        step = risers.mean() if risers.size else 0.0
        assert (np.ptp(risers) if risers.size else 0) < 1e-6
        assert step == pytest.approx(cfg.parameter("steps", d), abs=1e-6)
        assert risers.size == (run // round(cfg.step_width / res) if d > 0 else 0)
        steps.append(step)
        rough.append(np.ptp(by_type["rough"]))
        assert rough[-1] <= cfg.parameter("rough", d) + 1e-6 and rough[-1] >= 0.8 * cfg.parameter("rough", d)
        # the inverted pyramids are the same shapes upside down
        for kind in ("slope", "steps"):
            assert np.allclose(by_type[f"{kind}_inverted"], -by_type[kind], atol=1e-6)
    assert np.all(np.diff(slopes) > 0) and np.all(np.diff(steps) > 0) and np.all(np.diff(rough) > 0)
    assert slopes[-1] == pytest.approx(0.40, abs=1e-5) and steps[-1] == pytest.approx(0.15, abs=1e-6)
    assert rough[-1] == pytest.approx(0.10, abs=0.02)


def test_placement_on_the_requested_tile_above_the_ground_and_standing():
    env = make_env(15, reset_noise=0.0)  # the keyframe's pose exactly: its feet's clearance is flat ground's
    off = torch.stack((torch.full((15,), 0.3), torch.where(ALL_TILES[:, 1] > 0.6, -0.2, 0.2)), 1)
    request = ALL_TILES + off  # off by less than half a type and half a row
    td = env.reset(TensorDict(terrain=request, batch_size=[15]))
    assert torch.equal(td["terrain"], ALL_TILES)  # the nearest tiles: what a curriculum reads back
    col, row = env.terrain.tile_at(env.sim.qpos[:, 0], env.sim.qpos[:, 1])
    assert col.tolist() == ALL_TILES[:, 0].int().tolist() and (row / 2).tolist() == ALL_TILES[:, 1].tolist()
    cx, cy = env.terrain.tile_center(col, row)  # inside the tile's spawn square
    assert np.abs(env.sim.qpos[:, 0] - cx).max() <= SMALL.spawn_half_width
    assert np.abs(env.sim.qpos[:, 1] - cy).max() <= SMALL.spawn_half_width
    flat = make_env(1, None, reset_noise=0.0)
    flat.reset()
    stand = feet_clearance(SimpleNamespace(quadruped=flat.quadruped, sim=flat.sim,
                                           terrain=SimpleNamespace(height_at=lambda x, y: 0 * x)))
    clearance = feet_clearance(env)
    level = (ALL_TILES[:, 0] != 0).numpy()  # every tile but the rough ones is level under a robot at its centre
    assert np.abs(clearance[level] - stand).max() < 1e-6  # stands on it as on flat ground
    assert (clearance[~level] >= stand - 1e-6).all()  # on rough ground, above the highest point under it
    assert torch.allclose(td["base_height"][torch.from_numpy(level)], torch.tensor(0.30), atol=1e-6)
    td["action"] = torch.zeros(15, 12)
    for _ in range(50):
        td = env.step(td)["next"].set("action", torch.zeros(15, 12))
        assert not td["done"].any(), f"fell: {td['done'].squeeze(-1).nonzero().tolist()}"
    assert td["base_height"].min() > 0.25 and torch.equal(td["terrain"], ALL_TILES)
    assert env.unstable_total == 0


def test_without_a_request_tiles_are_drawn_uniformly_from_the_reset_generator():
    env = make_env(40)
    state = env.rng_state()
    td = env.reset()
    tiles, qpos = td["terrain"].clone(), env.sim.qpos.copy()
    assert len(set(tiles[:, 0].tolist())) == 5 and len(set(tiles[:, 1].tolist())) == 3
    col, row = env.terrain.tile_at(qpos[:, 0], qpos[:, 1])
    assert torch.equal(torch.tensor(np.stack((col, row / 2), 1), dtype=torch.float32), tiles)
    env.set_rng_state(state)  # a checkpoint's RNG state: the same tiles and spots again
    assert torch.equal(env.reset()["terrain"], tiles) and np.array_equal(env.sim.qpos, qpos)


def test_a_partial_reset_places_only_the_envs_reset_and_an_instability_keeps_the_tile():
    env = make_env(4)
    td = env.reset(TensorDict(terrain=ALL_TILES[:4], batch_size=[4]))
    qpos = env.sim.qpos.copy()
    mask = torch.tensor([False, True, False, True])
    out = env.reset(TensorDict(_reset=mask[:, None], terrain=ALL_TILES[[14, 14, 14, 13]], batch_size=[4]))
    assert torch.equal(out["terrain"][mask], ALL_TILES[[14, 13]])  # (TorchRL keeps the input's other rows)
    assert np.array_equal(env.sim.qpos[[0, 2]], qpos[[0, 2]])
    assert torch.equal(torch.from_numpy(env.sim.tiles), ALL_TILES[[0, 14, 2, 13]])  # the others stayed put
    env.sim.qvel[2, 7] = np.nan  # env 2 goes unstable: reset at once, on the tile it was on
    td = env.step(out.set("action", torch.zeros(4, 12)))["next"]
    assert td["unstable"].squeeze(-1).tolist() == [False, False, True, False]
    assert torch.equal(td["terrain"], ALL_TILES[[0, 14, 2, 13]])
    assert [int(v) for v in env.terrain.tile_at(env.sim.qpos[2, 0], env.sim.qpos[2, 1])] == [0, 2]


class TileRequests(Transform):
    """A task's way to choose tiles (what a terrain curriculum will do): writes ``terrain`` into
    every reset's input, so that TorchRL's partial resets, which strip state, still carry it."""

    fast_path_safe = True  # no inverse; its _reset writes nothing, its preprocess only the request

    def __init__(self, tiles):
        super().__init__(in_keys=[], out_keys=[])
        self.tiles = tiles

    def _reset_env_preprocess(self, tensordict):
        if tensordict is None:
            tensordict = TensorDict(batch_size=self.tiles.shape[:1])
        return tensordict.set("terrain", self.tiles)

    def _reset(self, tensordict, tensordict_reset):
        return tensordict_reset


def test_fast_reset_equals_torchrls_path_on_terrain_and_keeps_the_requested_tiles():
    tiles = ALL_TILES[[0, 4, 8, 10, 13, 14]]
    terrain = dataclasses.replace(SMALL, height_scan=True)

    def rollout(fast):
        base = make_env(6, terrain, episode_steps=7)
        base.sim.batch.expand("opt.timestep")[1] = 0.2  # env 1 blows up again and again
        env = (FastResetEnv if fast else TransformedEnv)(base, VelocityCommand(UniformCommands(CommandSpace(), seed=1)))
        env.append_transform(TileRequests(tiles))
        generator = torch.Generator().manual_seed(0)

        class Policy:
            def __call__(self, td):
                return td.set("action", torch.rand(6, 12, generator=generator) * 2 - 1)

        return env, env.rollout(40, Policy(), break_when_any_done=False)

    (fast, a), (_, b) = rollout(True), rollout(False)
    assert fast.fast_reset_applies
    assert a["next", "done"].sum() >= 30 and a["next", "unstable"].any()
    keys = sorted(a.keys(True, True), key=str)
    assert keys == sorted(b.keys(True, True), key=str)
    for key in keys:
        assert torch.equal(a[key], b[key]), key
    assert torch.equal(a["terrain"], tiles[:, None].expand(6, 40, 2))  # every episode on its env's tile


def test_base_height_is_relative_to_the_terrain_for_the_reward_and_the_fall_rule():
    env = make_env(2)
    slope = torch.tensor([[1.0, 1.0], [1.0, 1.0]])  # the steepest slope tile: its platform stands high
    td = env.reset(TensorDict(terrain=slope, batch_size=[2]))
    top = float(env.terrain.height_at(env.sim.qpos[0, 0], env.sim.qpos[0, 1]))
    assert top == pytest.approx(math.tan(0.4) * 1.0, abs=1e-6)  # 1 m of face at 0.4 rad
    assert env.sim.qpos[0, 2] == pytest.approx(top + 0.30) and float(td["base_height"][0]) == pytest.approx(0.30)
    # over a face, its height above the face under it; 10 cm above the platform is a fall (below
    # fall_height, 0.12 m) though its world z is 0.52 m
    cx, cy = env.terrain.tile_center(1, 2)
    env.sim.qpos[0, :3] = (cx + 1.5, cy, 1.0)
    env.sim.qpos[1, 2] = top + 0.10
    env.sim.forward()
    block = env.sim.features_block()
    expected = 1.0 - env.terrain.height_at(cx + 1.5, cy)
    assert block[0, COLUMNS["base_height"].start] == pytest.approx(expected, abs=1e-6) and 0.4 < expected < 0.9
    assert block[1, COLUMNS["base_height"].start] == pytest.approx(0.10, abs=1e-6)
    assert env.sim.fallen(block).tolist() == [False, True] and not env.sim.base_contact().any()


def test_the_interpolation_matches_mj_ray_within_the_heightfield_error():
    """MuJoCo's surface is two triangles a cell; ours bilinear. On planar cells they agree to
    rounding (1e-9 m here); elsewhere by at most a quarter of the cell's twist, which bounds the
    difference between any triangulation of a cell and the bilinear patch over it."""
    env = make_env(1)
    terrain, rng = env.terrain, np.random.default_rng(0)
    x = rng.uniform(terrain.x0, -terrain.x0, 400)
    y = rng.uniform(terrain.y0, -terrain.y0, 400)
    error = np.abs(ray_heights(env.quadruped.mj, x, y) - terrain.height_at(x, y))
    assert np.all(error <= terrain.interpolation_bound(x, y) + 1e-9)
    assert error.max() > 1e-4  # the rough tiles do differ: the bound is used, not trivially met
    # on the steepest slope tile's faces (planar cells), exact
    cx, cy = terrain.tile_center(1, 2)
    fx, fy = cx + rng.uniform(1.05, 1.95, 100), cy + rng.uniform(-0.9, 0.9, 100)
    assert terrain.interpolation_bound(fx, fy).max() < 1e-12
    assert np.abs(ray_heights(env.quadruped.mj, fx, fy) - terrain.height_at(fx, fy)).max() < 1e-9


def test_the_height_scan_is_the_base_height_above_mj_rays_ground_turned_with_the_yaw():
    terrain = dataclasses.replace(SMALL, height_scan=True)
    env = make_env(3, terrain)
    td = env.reset(TensorDict(terrain=ALL_TILES[[2, 5, 8]], batch_size=[3]))  # rough, slope, steps at d = 1
    points = terrain.scan_points
    assert points == 77 and env.observation_dim == OBSERVATION_DIM + points
    assert env.observation_layout[-1] == ("height_scan", 77)
    assert td["observation"].shape == (3, 122) and torch.equal(td["observation"][:, 45:], td["height_scan"])
    # turn each base (yaw) and put it near its platform's edge, so that the scan spans a face
    yaw = np.array([0.3, -1.2, 2.5])
    env.sim.qpos[:, 3:7] = np.stack((np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)), 1)
    cx, cy = env.terrain.tile_center(np.array([0, 1, 2]), 2)
    env.sim.qpos[:, 0], env.sim.qpos[:, 1] = cx + 0.9, cy
    env.sim.forward()
    scan = env.sim.height_scan()
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    ox, oy = env.terrain.scan_offsets.T
    px, py = env.sim.qpos[:, :1] + c * ox - s * oy, env.sim.qpos[:, 1:2] + s * ox + c * oy
    expected = env.sim.qpos[:, 2:3] - ray_heights(env.quadruped.mj, px, py)
    bound = env.terrain.interpolation_bound(px, py)
    assert np.all(np.abs(scan - expected) <= bound + 1e-5)  # 1e-5: the scan is float32
    assert np.ptp(expected[1]) > 0.1  # the slope's scan does see the slope
    # the policy's networks and the export take the observation's size from the env
    from mol_torchrl.export import DeterministicActor, _example, metadata
    from mol_torchrl.ppo import make_actor_critic

    task = TransformedEnv(env, VelocityCommand())
    actor, critic, _ = make_actor_critic(task.action_spec, env.observation_dim)
    rollout = task.rollout(3, actor, break_when_any_done=False)
    assert critic(rollout)["state_value"].shape == (3, 3, 1)
    assert [t.shape for t in _example(DeterministicActor.of(actor, env.observation_dim), 2)] == [(2, 122), (2, 3)]
    assert metadata(task)["inputs"]["observation"] == [None, 122]


def test_observation_noise_covers_the_height_scan():
    env = make_env(2, dataclasses.replace(SMALL, height_scan=True), robustness=Robustness(observation_noise=1.0))
    td = env.reset()
    gap = td["observation"][:, 45:] - td["height_scan"]
    assert td["observation"].shape == (2, 122) and 0.05 < gap.std() < 0.2  # legged_gym's 0.1 m


def test_flat_ground_is_unchanged_by_the_terrain_code():
    from mol_torchrl.export import model_xml

    assert QuadrupedConfig(terrain=None) == QuadrupedConfig()
    plain, none = QuadrupedEnv(3, "limited", seed=2), QuadrupedEnv(3, "limited", seed=2,
                                                                  config=QuadrupedConfig(terrain=None))
    xml = model_xml(SimpleNamespace(base_env=none))
    assert xml == model_xml(SimpleNamespace(base_env=plain)) and "hfield" not in xml
    reference = load_quadruped(scenario=get_scenario("limited"))  # the model without the terrain argument
    for env in (plain, none):
        assert env.terrain is None and env.quadruped.mj.nhfield == 0 and env.sim.tiles is None
        assert mujoco.mj_sizeModel(env.quadruped.mj) == mujoco.mj_sizeModel(reference.mj)
        assert np.array_equal(env.quadruped.mj.geom_type, reference.mj.geom_type)
        assert "terrain" not in env.observation_spec.keys() and len(list(env.state_spec.keys())) == 0
        assert env.observation_dim == OBSERVATION_DIM
    # a flat reset draws only the reset noise: joints then velocities, nothing for a placement
    expected = np.random.default_rng(2)
    plain.reset()
    expected.uniform(size=(3, 12)), expected.uniform(size=(3, plain.sim.qvel.shape[1]))
    assert plain.rng_state() == expected.bit_generator.state
    torch.manual_seed(0)
    a = plain.rollout(30, break_when_any_done=False)
    torch.manual_seed(0)
    none.reset()
    b = none.rollout(30, break_when_any_done=False)
    assert all(torch.equal(a[k], b[k]) for k in a.keys(True, True))


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: TerrainConfig(rows=1), r"rows=1: expected an integer >= 2"),
        (lambda: TerrainConfig(rows=2.5), r"rows=2.5"),
        (lambda: TerrainConfig(types=("rough", "lava")), r"types=\('rough', 'lava'\).*unknown: \['lava'\]"),
        (lambda: TerrainConfig(types=()), r"types=\(\): expected distinct names"),
        (lambda: TerrainConfig(types=("slope", "slope")), r"types=\('slope', 'slope'\)"),
        (lambda: TerrainConfig(tile_size=-1.0), r"tile_size=-1.0: expected a finite number > 0"),
        (lambda: TerrainConfig(resolution=0.0), r"resolution=0.0"),
        (lambda: TerrainConfig(tile_size=8.03), r"tile_size=8.03: expected a whole multiple of resolution=0.1"),
        (lambda: TerrainConfig(border=-1.0), r"border=-1.0: expected a finite number >= 0"),
        (lambda: TerrainConfig(platform_size=8.0), r"platform_size=8.0: expected less than tile_size=8.0"),
        (lambda: TerrainConfig(spawn_half_width=2.0), r"spawn_half_width=2.0: expected at most platform_size / 2"),
        (lambda: TerrainConfig(slope_angle=(0.0, 1.6)), r"slope_angle=\(0.0, 1.6\).*high < 1.571"),
        (lambda: TerrainConfig(rough_height=(0.1, 0.0)), r"rough_height=\(0.1, 0.0\).*low <= high"),
        (lambda: TerrainConfig(step_height=(0.0, float("nan"))), r"step_height=\(0.0, nan\)"),
        (lambda: TerrainConfig(seed=-1), r"seed=-1: expected None"),
        (lambda: TerrainConfig(scan_size=(0, 3)), r"scan_size=\(0, 3\)"),
        (lambda: TerrainConfig(scan_spacing=0.0), r"scan_spacing=0.0"),
        (lambda: TerrainConfig(height_scan="yes"), r"height_scan='yes': expected True or False"),
        (lambda: TerrainConfig(rows=400, resolution=0.01), r"vertices; expected at most"),
        (lambda: QuadrupedConfig(terrain="rough"), r"terrain='rough': expected None \(flat ground\) or a Terrain"),
    ],
)
def test_invalid_terrain_configs_are_refused_clearly(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_invalid_tile_requests_are_refused_clearly():
    env = make_env(2)
    for request, message in (([[5.0, 0.0], [0.0, 0.0]], r"\[\[5.0, 0.0\]\] \(rows \[0\]\).*type index in \[0, 4\]"),
                             ([[0.0, 0.0], [1.0, 1.5]], r"\[\[1.0, 1.5\]\] \(rows \[1\]\).*difficulty in \[0, 1\]"),
                             ([[float("nan"), 0.0], [0.0, 0.0]], r"\[\[nan, 0.0\]\].*finite"),
                             ([[0.0, 0.0, 0.0]] * 2, r"terrain has shape \(2, 3\); expected \(2, 2\)")):
        with pytest.raises(ValueError, match=message):
            env.reset(TensorDict(terrain=torch.tensor(request), batch_size=[2]))


def test_the_warp_backend_refuses_terrain_before_importing_warp(monkeypatch):
    import mol_torchrl.envs.physics.warp as warp_backend

    def no_import():
        raise AssertionError("warp was imported before the terrain was refused")

    monkeypatch.setattr(warp_backend, "import_warp", no_import)
    with pytest.raises(ValueError, match=r"terrain=TerrainConfig\(.*WarpQuadrupedSim has no terrain yet; "
                                         r"use backend='cpu'"):
        QuadrupedEnv(2, backend="warp", device="cpu", config=QuadrupedConfig(terrain=SMALL))


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_every_scenario_runs_on_terrain(scenario):
    env = QuadrupedEnv(3, scenario, seed=0, config=QuadrupedConfig(terrain=SMALL), nthread=1)
    check_env_specs(env)
    td = env.rollout(20, break_when_any_done=False)
    assert td["terrain"].shape == (3, 20, 2) and torch.isfinite(td["next", "observation"]).all()


def test_go2_stands_on_terrain_and_the_gym_env_takes_the_same_config():
    from mol_torchrl.envs import QuadrupedGymEnv

    env = QuadrupedEnv(3, robot="go2", seed=0, config=QuadrupedConfig(terrain=SMALL), nthread=1)
    td = env.reset(TensorDict(terrain=ALL_TILES[[1, 5, 14]], batch_size=[3]))
    for _ in range(50):
        td = env.step(td.set("action", torch.zeros(3, 12)))["next"]
        assert not td["done"].any()
    assert td["base_height"].min() > 0.15
    gym_env = QuadrupedGymEnv(config=QuadrupedConfig(terrain=dataclasses.replace(SMALL, height_scan=True)))
    obs, info = gym_env.reset(seed=0, options={"terrain": (3, 1.0)})
    assert obs.shape == gym_env.observation_space.shape == (45 + 77 + 3,)
    assert info["terrain"].tolist() == [3.0, 1.0]
    assert np.array_equal(obs[45:122], gym_env.sim.height_scan()[0])
    obs, *_ = gym_env.step(np.zeros(12, dtype=np.float32))
    assert np.isfinite(obs).all()
