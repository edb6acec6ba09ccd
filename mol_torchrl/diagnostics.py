"""What a curriculum trained on, per generation: command magnitudes, grid coverage, fitness
staleness and where the falls were.

These read a collected batch [n, T] and the curriculum's population; they answer "does this
curriculum train where it is evaluated?" with figures:

- ``|c_xy|`` and ``|wz|`` quantiles (10, 50, 90 %) of the commands simulated in the generation;
- grid coverage: the fraction of the 5x5x5 evaluation grid with a simulated command within
  ``COVERAGE_RADIUS`` (L-infinity, in the command space's units) of it. The grid's spacing is
  0.5, so 0.25 is "the nearest grid point is this one" (cells are half as wide at the bounds): 50
  uniform commands cover 32 % of it on average (measured over 200 draws), 300 cover 83 %;
- survivors' age: generations since a surviving command was simulated (NSGA-II keeps parents'
  fitness and their ``age``; MOEA/D keeps a subproblem's solution until an offspring beats it, its
  age read from the generation it was simulated in; 0 for curricula that simulate their whole
  population every generation);
- falls per magnitude bin: episodes ended by a fall in the rollout, by the command's |c| bin.

Examples:
    >>> import torch
    >>> from mol_torchrl.diagnostics import falls_by_magnitude, grid_coverage
    >>> from mol_torchrl.metrics import command_grid
    >>> round(grid_coverage(torch.zeros(5, 3), command_grid()), 4)  # only the centre cell: 1 of 125
    0.008
    >>> falls_by_magnitude(torch.tensor([[0.1, 0, 0], [1.2, 0, 0]]), torch.tensor([2, 1]))
    {'0-0.5': 2, '0.5-1': 0, '1-1.5': 1, '1.5+': 0}
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

COVERAGE_RADIUS = 0.25
QUANTILES = (0.1, 0.5, 0.9)
MAGNITUDE_BINS = (0.0, 0.5, 1.0, 1.5)  # |c| bin edges; the last bin is open


def magnitude_bin_labels() -> list[str]:
    edges = list(MAGNITUDE_BINS)
    return [f"{lo:g}-{hi:g}" for lo, hi in zip(edges, edges[1:])] + [f"{edges[-1]:g}+"]


def grid_coverage(commands: torch.Tensor, grid: torch.Tensor, radius: float = COVERAGE_RADIUS) -> float:
    """Fraction of ``grid`` [g, d] points with a command of ``commands`` [n, d] within ``radius`` (L-inf)."""
    gap = (grid[:, None, :] - commands[None, :, :].to(grid.dtype)).abs().amax(-1)  # [g, n]
    return float((gap <= radius + 1e-6).any(1).float().mean())


def falls_by_magnitude(commands: torch.Tensor, fell: torch.Tensor) -> dict[str, int]:
    """Falls counted per |command| bin: ``commands`` [n, d], ``fell`` [n] (falls per env)."""
    edges = torch.tensor(MAGNITUDE_BINS[1:], dtype=commands.dtype)
    bins = torch.bucketize(commands.norm(dim=-1).cpu(), edges, right=True)
    counts = torch.zeros(len(MAGNITUDE_BINS), dtype=torch.long).index_add_(0, bins, fell.cpu().long())
    return dict(zip(magnitude_bin_labels(), counts.tolist()))


def generation_diagnostics(batch: TensorDictBase, population: TensorDictBase, grid: torch.Tensor,
                           told_generation: int | None = None) -> dict[str, float]:
    """The diagnostics of one rollout ``batch`` [n, T] and the curriculum's ``population`` after it
    was told generation ``told_generation`` (which dates survivors that carry no ``age``)."""
    commands = batch["command"][:, 0].cpu()
    xy, wz = commands[:, :2].norm(dim=-1), commands[:, 2].abs()
    out = {}
    for name, values in (("cxy", xy), ("wz", wz)):
        for q, v in zip(QUANTILES, torch.quantile(values, torch.tensor(QUANTILES)).tolist()):
            out[f"{name}_q{round(100 * q)}"] = v
    out["grid_coverage"] = grid_coverage(commands, grid.cpu())
    age = population.get("age", None)
    if age is None and told_generation is not None and "generation" in population.keys():  # kept (MOEA/D)
        age = (told_generation - population.get("generation")).clamp(min=0)
    out["survivor_age_mean"] = float(age.float().mean()) if age is not None else 0.0
    out["survivor_age_max"] = float(age.max()) if age is not None else 0.0
    falls = batch["next", "terminated"].reshape(batch.shape[0], -1).sum(-1)
    out.update({f"falls_{label}": count for label, count in falls_by_magnitude(commands, falls).items()})
    return out
