"""The terrain for Rerun: the heightfield as one triangle mesh, and the grid of its tiles in the
(type, difficulty) plane where a population of tasks is drawn.

The mesh is the heights MuJoCo collides with (:attr:`~mol_torchrl.envs.terrain.Terrain.heights`,
world coordinates), every ``stride``-th vertex along each axis so that it stays under
``MAX_MESH_VERTICES`` (the default terrain's 0.1 m field at 0.2 m: the rough tiles' own lattice),
two triangles a cell, coloured by height. It is logged once, as static data.
"""

from __future__ import annotations

import math

import numpy as np

from mol_torchrl.viz.lazy import rr

MAX_MESH_VERTICES = 200_000  # ~5 MB of positions and colours in a recording, logged once


def terrain_mesh(terrain, max_vertices: int = MAX_MESH_VERTICES) -> rr.Mesh3D:
    """The heightfield of ``terrain`` (a :class:`~mol_torchrl.envs.terrain.Terrain`) as a Mesh3D."""
    import matplotlib

    nrow, ncol = terrain.shape
    stride = max(1, math.ceil(math.sqrt(nrow * ncol / max_vertices)))
    rows, cols = np.arange(0, nrow, stride), np.arange(0, ncol, stride)
    heights = terrain.heights[np.ix_(rows, cols)]
    x, y = np.meshgrid(terrain.x0 + cols * terrain.resolution, terrain.y0 + rows * terrain.resolution)
    positions = np.stack((x, y, heights), -1).reshape(-1, 3).astype(np.float32)
    n, m = len(rows), len(cols)
    corner = (np.arange(n - 1)[:, None] * m + np.arange(m - 1)[None, :]).ravel()  # each cell's (i, j) vertex
    triangles = np.concatenate((np.stack((corner, corner + 1, corner + m), 1),
                                np.stack((corner + 1, corner + m + 1, corner + m), 1))).astype(np.uint32)
    span = max(float(np.ptp(heights)), 1e-6)
    colors = matplotlib.colormaps["terrain"](0.25 + 0.6 * (heights.ravel() - heights.min()) / span)[:, :3]
    return rr.Mesh3D(vertex_positions=positions, triangle_indices=triangles,
                     vertex_colors=(colors * 255).astype(np.uint8))


def tile_points(terrain) -> tuple[np.ndarray, list[str]]:
    """The (type index, difficulty) of every tile [types x rows, 2] and their labels."""
    cfg = terrain.config
    points = np.array([[c, cfg.difficulty(r)] for c in range(len(cfg.types)) for r in range(cfg.rows)],
                      dtype=np.float32)
    return points, [f"{cfg.types[int(c)]} {d:.2f}" for c, d in points]
