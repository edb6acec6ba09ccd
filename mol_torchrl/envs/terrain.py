"""Procedural heightfield terrain: a grid of square tiles, rows of rising difficulty, one column per
terrain type, as one MuJoCo ``hfield`` in place of the flat floor.

The layout is legged_gym's (``legged_gym/utils/terrain.py``, ``Terrain.curiculum``: one tile per
(difficulty, type), the difficulty rising row by row, a flat border around the grid) and so are
the terrain shapes, from Isaac Gym's ``terrain_utils`` (``random_uniform_terrain`` on a coarse
lattice, ``pyramid_sloped_terrain``, ``pyramid_stairs_terrain``; the ``_inverted`` variants are
Isaac Lab's ``inverted`` flag: the pyramid upside down, so that a robot leaving the centre climbs).
Two departures: the slope is a true pyramid (four planar faces of the stated angle; legged_gym's
is the product of two ramps, whose gradient varies across a face), and row ``r`` of ``rows``
has difficulty ``d = r / (rows - 1)``, so that the first row is flat and the last the hardest
(legged_gym's ``r / rows`` never reaches 1).

Every parameter is linear in ``d``: ``value = low + d * (high - low)``, ``(low, high)`` from
:class:`TerrainConfig` (defaults below). At ``d = 0`` every type is flat ground.

| type | parameter | at d = 0 | at d = 1 |
|---|---|---|---|
| ``rough`` | peak-to-peak height of the bumps | 0.0 m | 0.10 m |
| ``slope`` | face angle of a pyramid | 0.0 rad | 0.40 rad |
| ``slope_inverted`` | face angle of an inverted pyramid | 0.0 rad | 0.40 rad |
| ``steps`` | step height of pyramid stairs | 0.0 m | 0.15 m |
| ``steps_inverted`` | step height of inverted pyramid stairs | 0.0 m | 0.15 m |

``rough``: heights uniform in ``[-a/2, a/2]`` on a 0.2 m lattice (legged_gym's
``downsampled_scale``), bilinear between its points. ``slope``/``steps``: the tile's edge at
ground level, a flat square platform of ``platform_size`` at the centre (the top, or the bottom
when inverted), steps ``step_width`` deep. Robots start on the central ``2 spawn_half_width``
square, on that platform. The first stairs above flat ground (row 1 of the default 10) are 1.7 cm,
a twelfth of our robot's 0.2 m calf, so that a curriculum can start where walking already works.
The tiles' rows lie along the world's y axis and the columns along x, as the
hfield's own rows and columns (legged_gym lays its rows along x); the grid is centred on the
world's origin.

The heights are generated once, in numpy, from a seed (the same seed gives the same heights, bit
for bit), stored in MuJoCo's float32 hfield, and read back from it: :meth:`Terrain.height_at`
interpolates exactly the data MuJoCo collides with. MuJoCo's surface is two triangles a cell, the
interpolation here bilinear: the two agree on planar cells (the slope's faces, flat ground) and
differ elsewhere by at most a quarter of the cell's twist ``|h00 - h10 - h01 + h11|``
(:meth:`Terrain.interpolation_bound`; ``tests/test_terrain.py`` holds ``mj_ray`` to it).

Examples:
    >>> import torch
    >>> from tensordict import TensorDict
    >>> from mol_torchrl.envs import QuadrupedConfig, QuadrupedEnv, TerrainConfig
    >>> env = QuadrupedEnv(2, config=QuadrupedConfig(terrain=TerrainConfig(rows=3, height_scan=True)), seed=0)
    >>> td = env.reset(TensorDict(terrain=torch.tensor([[1.0, 1.0], [3.2, 0.4]]), batch_size=[2]))
    >>> td["terrain"].tolist(), td["observation"].shape  # the tiles (slope, d = 1; slope_inverted, d = 0.5)
    ([[1.0, 1.0], [3.0, 0.5]], torch.Size([2, 122]))
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

# the types, in their default column order; each maps d -> its heights (see the table above)
TERRAIN_TYPES = ("rough", "slope", "steps", "slope_inverted", "steps_inverted")
ROUGH_LATTICE = 0.2  # m between the random heights of a rough tile (legged_gym's downsampled_scale)
MAX_VERTICES = 1 << 25  # a heightfield beyond this (128 MiB of float32) is refused as a mistake
HFIELD_BASE = 0.5  # m of solid MuJoCo puts under the lowest point of the hfield
TERRAIN_NAME = "terrain"  # the hfield asset and its geom


def _pair(name: str, value, *, upper: float = math.inf) -> tuple[float, float]:
    low, high = (float(v) for v in value)
    if not (math.isfinite(low) and math.isfinite(high) and 0 <= low <= high < upper):
        raise ValueError(f"{name}={value}: expected (at d=0, at d=1), finite, 0 <= low <= high"
                         + (f" < {upper:.4g}." if math.isfinite(upper) else "."))
    return low, high


def _positive(name: str, value, *, zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or not (
            value > 0 or (zero and value == 0)):
        raise ValueError(f"{name}={value!r}: expected a finite number {'>=' if zero else '>'} 0 (metres).")
    return float(value)


def _cells(name: str, value: float, resolution: float) -> int:
    """``value`` in vertices of ``resolution``; it must be a whole multiple of the resolution."""
    cells = round(value / resolution)
    if abs(cells * resolution - value) > 1e-9 * max(1.0, value):
        raise ValueError(f"{name}={value}: expected a whole multiple of resolution={resolution} m.")
    return cells


@dataclass(frozen=True)
class TerrainConfig:
    """The terrain of :class:`~mol_torchrl.envs.QuadrupedEnv` (``QuadrupedConfig.terrain``; None
    there is flat ground). See the module's docstring for the shapes and their ranges.

    Attributes:
        rows: difficulty levels (>= 2): row ``r`` has ``d = r / (rows - 1)``.
        types: the columns, names of ``TERRAIN_TYPES``; column ``c`` is ``types[c]``.
        tile_size: side of a square tile (m).
        resolution: distance between heightfield vertices (m; legged_gym's horizontal_scale);
            ``tile_size``, ``border``, ``platform_size`` and ``step_width`` are whole multiples of
            it. Finer is dearer: a foot on the field touches more of its triangles, and each
            contact is a row for the solver (``benchmarks/terrain_cost.py``).
        border: flat ground around the grid (m).
        seed: the terrain's own seed; None: the env's seed (``QuadrupedEnv(seed=...)``; the gym
            env, built before its first ``reset(seed=...)``, then takes 0). Give one to share a
            terrain between envs of different seeds (a training and an evaluation env).
        platform_size: side of the flat square at the centre of a slope or steps tile (m).
        step_width: depth of a step (m).
        spawn_half_width: a robot starts uniformly in the square of this half-width around its
            tile's centre (m); it lies inside the platform.
        rough_height, slope_angle, step_height: (at d=0, at d=1) of the rough tiles' peak-to-peak
            height (m), the slope's face angle (rad), the step height (m).
        height_scan: add the terrain's heights around the base to the policy's observation.
        scan_size: (along the base's x, along its y) points of the scan grid, centred on the base;
            the default 11 x 7 at 0.1 m spans 1.0 m x 0.6 m: legged_gym's 17 x 11 (1.6 m x 1.0 m)
            cut to our robot, about half ANYmal's length.
        scan_spacing: distance between scan points (m).
    """

    rows: int = 10
    types: tuple[str, ...] = TERRAIN_TYPES
    tile_size: float = 8.0
    resolution: float = 0.1
    border: float = 2.0
    seed: int | None = None
    platform_size: float = 3.0
    step_width: float = 0.3
    spawn_half_width: float = 1.0
    rough_height: tuple[float, float] = (0.0, 0.10)
    slope_angle: tuple[float, float] = (0.0, 0.40)
    step_height: tuple[float, float] = (0.0, 0.15)
    height_scan: bool = False
    scan_size: tuple[int, int] = (11, 7)
    scan_spacing: float = 0.1

    def __post_init__(self):
        if isinstance(self.rows, bool) or not isinstance(self.rows, int) or self.rows < 2:
            raise ValueError(f"rows={self.rows!r}: expected an integer >= 2 (difficulty levels 0 to 1).")
        types = (self.types,) if isinstance(self.types, str) else tuple(self.types)
        unknown = [t for t in types if t not in TERRAIN_TYPES]
        if not types or unknown or len(set(types)) != len(types):
            raise ValueError(f"types={self.types!r}: expected distinct names among {list(TERRAIN_TYPES)}"
                             + (f" (unknown: {unknown})." if unknown else ", at least one."))
        object.__setattr__(self, "types", types)
        res = _positive("resolution", self.resolution)
        tile = _positive("tile_size", self.tile_size)
        n = _cells("tile_size", tile, res)
        if n < 4:
            raise ValueError(f"tile_size={tile}: expected at least 4 vertices of resolution={res} m a tile.")
        _cells("border", _positive("border", self.border, zero=True), res)
        platform = _positive("platform_size", self.platform_size, zero=True)
        _cells("platform_size", platform, res)
        if platform >= tile:
            raise ValueError(f"platform_size={platform}: expected less than tile_size={tile} m.")
        _cells("step_width", _positive("step_width", self.step_width), res)
        spawn = _positive("spawn_half_width", self.spawn_half_width, zero=True)
        if spawn > platform / 2:
            raise ValueError(f"spawn_half_width={spawn}: expected at most platform_size / 2 = {platform / 2} m "
                             "(robots start on the flat platform).")
        if self.seed is not None and (isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0):
            raise ValueError(f"seed={self.seed!r}: expected None (the env's seed) or an integer >= 0.")
        object.__setattr__(self, "rough_height", _pair("rough_height", self.rough_height))
        object.__setattr__(self, "slope_angle", _pair("slope_angle", self.slope_angle, upper=math.pi / 2))
        object.__setattr__(self, "step_height", _pair("step_height", self.step_height))
        if not isinstance(self.height_scan, bool):
            raise ValueError(f"height_scan={self.height_scan!r}: expected True or False.")
        size = tuple(self.scan_size)
        if len(size) != 2 or any(isinstance(s, bool) or not isinstance(s, int) or s < 1 for s in size):
            raise ValueError(f"scan_size={self.scan_size!r}: expected (points along x, points along y), integers >= 1.")
        object.__setattr__(self, "scan_size", size)
        _positive("scan_spacing", self.scan_spacing)
        vertices = self.grid_shape[0] * self.grid_shape[1]
        if vertices > MAX_VERTICES:
            raise ValueError(f"rows={self.rows}, {len(types)} types, tile_size={tile}, resolution={res}: a heightfield "
                             f"of {vertices} vertices; expected at most {MAX_VERTICES} (coarsen the resolution).")

    @property
    def tile_cells(self) -> int:
        """Heightfield cells along a tile's side."""
        return round(self.tile_size / self.resolution)

    @property
    def border_cells(self) -> int:
        return round(self.border / self.resolution)

    @property
    def grid_shape(self) -> tuple[int, int]:
        """(vertices along y, along x): the hfield's (nrow, ncol)."""
        n, b = self.tile_cells, self.border_cells
        return self.rows * n + 2 * b + 1, len(self.types) * n + 2 * b + 1

    @property
    def scan_points(self) -> int:
        """Points of the height scan (0 when off)."""
        return self.scan_size[0] * self.scan_size[1] if self.height_scan else 0

    def difficulty(self, row):
        """The difficulty of row ``row`` (an int or an array)."""
        return row / (self.rows - 1)

    def parameter(self, terrain_type: str, difficulty: float) -> float:
        """The tile's parameter (the table's column: m or rad) at ``difficulty``."""
        low, high = {"rough": self.rough_height, "slope": self.slope_angle, "steps": self.step_height}[
            terrain_type.removesuffix("_inverted")]
        return low + difficulty * (high - low)


# ------------------------------------------------------------------------------------ shapes
def _edge_distance(n: int) -> np.ndarray:
    """[n, n] integer distance (in cells) of each vertex of a tile to the tile's nearest edge;
    vertex ``n`` of a side belongs to the next tile, so a side holds ``0 .. n - 1``."""
    k = np.arange(n)
    side = np.minimum(k, n - k)
    return np.minimum(side[:, None], side[None, :])


def _rough(cfg: TerrainConfig, amplitude: float, rng: np.random.Generator) -> np.ndarray:
    n, h = cfg.tile_cells, cfg.resolution
    lattice = max(1, round(ROUGH_LATTICE / h))  # vertices between lattice points
    points = -(-n // lattice) + 1
    knots = rng.uniform(-amplitude / 2, amplitude / 2, (points, points))
    s = np.arange(n) / lattice  # lattice coordinates of the tile's vertices
    i = np.minimum(s.astype(int), points - 2)
    f = s - i
    rows = knots[i] * (1 - f)[:, None] + knots[i + 1] * f[:, None]  # along the first axis, then the second
    return rows[:, i] * (1 - f) + rows[:, i + 1] * f


def _pyramid(cfg: TerrainConfig, rise_per_cell: float, step_cells: int | None) -> np.ndarray:
    """Height rising from 0 at the tile's edge to the platform: linearly (a slope) or by a step every
    ``step_cells`` (stairs); ``rise_per_cell`` is the rise per cell, or per step."""
    n = cfg.tile_cells
    run = (n - round(cfg.platform_size / cfg.resolution)) // 2  # cells from the edge to the platform
    e = np.minimum(_edge_distance(n), run)
    if step_cells is None:
        return rise_per_cell * e
    return rise_per_cell * (e // step_cells)


def tile_heights(cfg: TerrainConfig, terrain_type: str, difficulty: float, rng: np.random.Generator) -> np.ndarray:
    """The [tile_cells, tile_cells] heights (m) of one tile, (y, x) as the hfield."""
    value = cfg.parameter(terrain_type, difficulty)
    if terrain_type == "rough":
        return _rough(cfg, value, rng)
    if terrain_type.startswith("slope"):
        heights = _pyramid(cfg, math.tan(value) * cfg.resolution, None)
    else:
        heights = _pyramid(cfg, value, round(cfg.step_width / cfg.resolution))
    return -heights if terrain_type.endswith("_inverted") else heights


def terrain_rng(seed: int | None) -> np.random.Generator:
    """The terrain's generator: a child of ``seed``'s sequence, independent of ``default_rng(seed)``
    (the env's reset noise); None: fresh entropy."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])


def generate_terrain(cfg: TerrainConfig, seed: int | None) -> Terrain:
    """The terrain of ``cfg``: its heights from ``cfg.seed``, else ``seed`` (None: fresh entropy)."""
    rng = terrain_rng(cfg.seed if cfg.seed is not None else seed)
    heights = np.zeros(cfg.grid_shape)
    n, b = cfg.tile_cells, cfg.border_cells
    for row in range(cfg.rows):
        for col, terrain_type in enumerate(cfg.types):
            y, x = b + row * n, b + col * n
            heights[y:y + n, x:x + n] = tile_heights(cfg, terrain_type, cfg.difficulty(row), rng)
    return Terrain(cfg, heights)


# ------------------------------------------------------------------------------------ the terrain
class Terrain:
    """Generated heights and the lookups the env makes on them (all in numpy, vectorised).

    ``heights`` [nrow, ncol] holds the world z (m) of the hfield's vertices exactly as MuJoCo holds
    them (float32 normalised data times the elevation, plus the geom's z); vertex ``[i, j]`` lies at
    ``x = x0 + j * resolution``, ``y = y0 + i * resolution``.
    """

    def __init__(self, config: TerrainConfig, heights: np.ndarray):
        self.config = config
        low, high = float(heights.min()), float(heights.max())
        self.elevation = max(high - low, 1e-3)  # MuJoCo wants a positive elevation, even for a flat field
        self.low = low
        self.data = ((heights - low) / self.elevation).astype(np.float32)  # what the hfield asset holds
        self.heights = self.data.astype(np.float64) * self.elevation + low
        self._flat = self.heights.ravel()
        self.shape = self.heights.shape
        self.resolution = config.resolution
        self.x0 = -(self.shape[1] - 1) * self.resolution / 2
        self.y0 = -(self.shape[0] - 1) * self.resolution / 2
        self.num_types = len(config.types)
        size = config.scan_size
        ox = (np.arange(size[0]) - (size[0] - 1) / 2) * config.scan_spacing
        oy = (np.arange(size[1]) - (size[1] - 1) / 2) * config.scan_spacing
        # the scan's points in the base's yaw frame: x (forward) the slow index, y the fast one
        self.scan_offsets = np.stack(np.meshgrid(ox, oy, indexing="ij"), -1).reshape(-1, 2)

    # ---------------------------------------------------------------- the MuJoCo model
    def attach(self, spec: mujoco.MjSpec) -> None:
        """Replace the flat floor of ``spec`` (the world body's first plane, whose contact and look
        the terrain keeps; every other plane goes too) by this terrain's hfield and geom."""
        planes = [g for g in spec.worldbody.geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE]
        nrow, ncol = self.shape
        spec.add_hfield(name=TERRAIN_NAME, nrow=nrow, ncol=ncol, userdata=self.data.ravel(),
                        size=[(ncol - 1) * self.resolution / 2, (nrow - 1) * self.resolution / 2, self.elevation,
                              HFIELD_BASE])
        geom = spec.worldbody.add_geom(name=TERRAIN_NAME, type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=TERRAIN_NAME,
                                       pos=[0.0, 0.0, self.low])
        if planes:
            floor = planes[0]
            for attr in ("contype", "conaffinity", "condim", "friction", "solref", "solimp", "priority", "margin",
                         "gap", "group", "material", "rgba"):
                setattr(geom, attr, getattr(floor, attr))
        for plane in planes:
            spec.delete(plane)

    # ---------------------------------------------------------------- lookups
    def _cell(self, x, y):
        """Flat index of each point's cell corner and the fractions inside the cell (points off the
        field are clamped to its edge)."""
        u = np.clip((np.asarray(x) - self.x0) / self.resolution, 0, self.shape[1] - 1)
        v = np.clip((np.asarray(y) - self.y0) / self.resolution, 0, self.shape[0] - 1)
        j = np.minimum(u.astype(np.int64), self.shape[1] - 2)
        i = np.minimum(v.astype(np.int64), self.shape[0] - 2)
        return i * self.shape[1] + j, u - j, v - i

    def height_at(self, x, y) -> np.ndarray:
        """Bilinear terrain height (world z, m) at the points (x, y), any shape."""
        k, fu, fv = self._cell(x, y)
        h, ncol = self._flat, self.shape[1]
        low = h[k] + fu * (h[k + 1] - h[k])
        high = h[k + ncol] + fu * (h[k + ncol + 1] - h[k + ncol])
        return low + fv * (high - low)

    def interpolation_bound(self, x, y) -> np.ndarray:
        """The most :meth:`height_at` can differ from MuJoCo's triangulated surface at (x, y): a
        quarter of the twist of the point's cell (0 on planar cells)."""
        k, _, _ = self._cell(x, y)
        h, ncol = self._flat, self.shape[1]
        return np.abs(h[k] - h[k + 1] - h[k + ncol] + h[k + ncol + 1]) / 4

    def scan(self, base_pos: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """[N, scan points] float32: the base's height above the terrain at each point of the scan
        grid, the grid centred on the base and turned with its yaw (legged_gym's measured heights,
        without their offset and clip). Point ``i * scan_size[1] + j`` is the ``i``-th along the
        base's x (from behind to ahead) and the ``j``-th along its y (from right to left)."""
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        ox, oy = self.scan_offsets[:, 0], self.scan_offsets[:, 1]
        x = base_pos[:, :1] + c * ox - s * oy
        y = base_pos[:, 1:2] + s * ox + c * oy
        return (base_pos[:, 2:3] - self.height_at(x, y)).astype(np.float32)

    # ---------------------------------------------------------------- tiles
    def tile_center(self, col, row) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of the centre of tile (column, row)."""
        n, b, h = self.config.tile_cells, self.config.border_cells, self.resolution
        return self.x0 + (b + (np.asarray(col) + 0.5) * n) * h, self.y0 + (b + (np.asarray(row) + 0.5) * n) * h

    def tile_at(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(column, row) of the tile under each point; -1 on the border or off the field."""
        n, b, h = self.config.tile_cells, self.config.border_cells, self.resolution
        col = np.floor(((np.asarray(x) - self.x0) / h - b) / n).astype(np.int64)
        row = np.floor(((np.asarray(y) - self.y0) / h - b) / n).astype(np.int64)
        off = (col < 0) | (col >= self.num_types) | (row < 0) | (row >= self.config.rows)
        return np.where(off, -1, col), np.where(off, -1, row)

    def tiles_of(self, requests) -> tuple[np.ndarray, np.ndarray]:
        """(column, row) of the tile nearest each request (type index, difficulty) [n, 2]: column
        ``round(type)``, the row nearest the difficulty. Refused, naming the rows, outside
        ``[0, types - 1] x [0, 1]`` (a type may be off by less than half) or not finite."""
        requests = np.asarray(requests, dtype=np.float64).reshape(-1, 2)
        col = np.floor(requests[:, 0] + 0.5)
        d = requests[:, 1]
        bad = ~(np.isfinite(requests).all(1) & (col >= 0) & (col < self.num_types) & (d >= 0) & (d <= 1))
        if bad.any():
            rows = np.flatnonzero(bad)
            raise ValueError(f"terrain requests {requests[rows[:4]].tolist()} (rows {rows[:8].tolist()}): expected "
                             f"(type index in [0, {self.num_types - 1}], difficulty in [0, 1]), finite.")
        return col.astype(np.int64), np.floor(d * (self.config.rows - 1) + 0.5).astype(np.int64)

    def sample_tiles(self, rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
        """(column, row) of ``count`` tiles drawn uniformly."""
        return rng.integers(0, self.num_types, count), rng.integers(0, self.config.rows, count)

    def tile_values(self, col, row) -> np.ndarray:
        """[n, 2] float32 (type index, difficulty) of tiles: what the env reports under ``"terrain"``."""
        return np.stack((np.asarray(col, dtype=np.float64), self.config.difficulty(np.asarray(row))), -1).astype(
            np.float32)
