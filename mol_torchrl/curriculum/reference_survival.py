"""NSGA-III's survival by reference directions (Deb & Jain 2014), vectorized in torch.

Objectives are maximised here, as everywhere in the curriculum; the rules are pymoo's
(``pymoo.algorithms.moo.nsga3``: ``HyperplaneNormalization``, ``get_extreme_points_c``,
``get_nadir_point``, ``associate_to_niches``, ``niching``), which minimise: pymoo's F is ``-f``,
so its ideal point (the best seen) is our maximum, its worst point our minimum, and every
translated value ``F - ideal`` is our ``ideal - f`` (>= 0).

- :class:`HyperplaneNormalization` keeps the ideal point, the worst point and the extreme points
  across generations (pymoo's ``ReferenceDirectionSurvival`` keeps them; Deb & Jain recompute
  them from each generation's population): each update takes the ideal and worst points over the
  pool, and re-picks the extreme points, one per objective, among the old ones and the pool's
  non-dominated points, by the achievement scalarising function (ASF: Deb & Jain's weight 1e-6 on
  the other objectives, pymoo's factor 1e6; translated values below 1e-3 count as 0). The
  hyperplane through the extreme points gives intercepts and so the nadir point; where it is
  degenerate (singular, a solution that does not reproduce the right-hand side, an intercept
  <= 1e-6) the nadir point falls back to the worst of the front; it is never beyond the worst point
  seen; an objective whose range is <= 1e-6 takes the worst of the pool.
- :func:`associate` normalises by the ideal point and the intercepts and associates each point
  with its nearest reference direction by perpendicular distance.
- :func:`niching` fills the last front's places one reference direction at a time: the least
  crowded direction (fewest survivors; ties at random), and in it the closest point when it has
  no survivor yet, a random one otherwise (pymoo's batched form: every least-crowded direction
  gets one pick per pass, which draws the same as one at a time).
- :func:`reference_direction_survival` sorts into fronts, keeps whole fronts while they fit and
  niches the front that does not.
"""

from __future__ import annotations

import torch

from mol_torchrl.curriculum.pareto import check_objectives, fast_non_dominated_sort

ASF_WEIGHT = 1e6  # pymoo's ASF: a direction's other objectives count a million times
ASF_ZERO = 1e-3  # translated values below this count as 0 in the ASF (pymoo's)
INTERCEPT_MIN = 1e-6  # a smaller intercept, or range, is degenerate (pymoo's)


def extreme_points(objectives: torch.Tensor, ideal: torch.Tensor, previous: torch.Tensor | None = None
                   ) -> torch.Tensor:
    """The extreme points [m, m]: row k is the point, of the ``previous`` extreme points then
    ``objectives`` [n, m], of smallest ASF along objective k (the first on ties), as pymoo's
    ``get_extreme_points_c``."""
    points = objectives if previous is None else torch.cat((previous, objectives))
    translated = ideal - points
    translated = torch.where(translated < ASF_ZERO, 0.0, translated)
    m = points.shape[1]
    weights = torch.full((m, m), ASF_WEIGHT, dtype=points.dtype, device=points.device).fill_diagonal_(1.0)
    asf = (translated.unsqueeze(0) * weights.unsqueeze(1)).amax(-1)  # [m directions, points]
    return points[asf.argmin(1)]


def nadir_point(extremes: torch.Tensor, ideal: torch.Tensor, worst: torch.Tensor, worst_of_front: torch.Tensor,
                worst_of_population: torch.Tensor) -> torch.Tensor:
    """The nadir point [m] from the hyperplane through the ``extremes`` [m, m], with pymoo's
    fallbacks (``get_nadir_point``); ``worst`` and the others are per-objective minima."""
    translated = ideal - extremes  # pymoo's extreme_points - ideal_point
    ones = torch.ones_like(ideal)
    plane, info = torch.linalg.solve_ex(translated, ones)
    intercepts = 1.0 / plane
    sound = (int(info) == 0 and torch.allclose(translated @ plane, ones)
             and not bool((intercepts <= INTERCEPT_MIN).any()))
    if sound:
        nadir = torch.maximum(ideal - intercepts, worst)  # never beyond the worst seen
    else:
        nadir = worst_of_front.clone()
    flat = ideal - nadir <= INTERCEPT_MIN
    return torch.where(flat, worst_of_population, nadir)


class HyperplaneNormalization:
    """The normalisation's state across generations: ideal, worst and extreme points, and the nadir
    point of the last update (pymoo's ``HyperplaneNormalization``, maximised)."""

    def __init__(self, num_objectives: int, device: torch.device | str = "cpu"):
        self.ideal = torch.full((num_objectives,), -torch.inf, dtype=torch.float64, device=device)
        self.worst = torch.full((num_objectives,), torch.inf, dtype=torch.float64, device=device)
        self.extremes: torch.Tensor | None = None
        self.nadir: torch.Tensor | None = None

    def update(self, objectives: torch.Tensor, front: torch.Tensor) -> None:
        """Take a pool [n, m] (float64) and the indices of its non-dominated points."""
        self.ideal = torch.maximum(self.ideal, objectives.amax(0))
        self.worst = torch.minimum(self.worst, objectives.amin(0))
        self.extremes = extreme_points(objectives[front], self.ideal, self.extremes)
        self.nadir = nadir_point(self.extremes, self.ideal, self.worst, objectives[front].amin(0),
                                 objectives.amin(0))

    def state_dict(self) -> dict:
        return {"ideal": self.ideal, "worst": self.worst, "extremes": self.extremes, "nadir": self.nadir}

    def load_state_dict(self, state: dict) -> None:
        device = self.ideal.device
        for key, value in state.items():
            setattr(self, key, None if value is None else value.to(device, torch.float64))


def associate(objectives: torch.Tensor, directions: torch.Tensor, ideal: torch.Tensor, nadir: torch.Tensor,
              chunk_elements: int = 2**22) -> tuple[torch.Tensor, torch.Tensor]:
    """Each point's nearest reference direction [n] (int64) and its perpendicular distance [n], after
    normalising by the ideal point and the intercepts (a zero range divides by 1e-12), as pymoo's
    ``associate_to_niches``. The squared distance to a unit direction u is ``|p|^2 - (p . u)^2``, so
    the nearest is the one of largest ``|p . u|`` (the first on ties), summed one objective at a
    time over chunks of about ``chunk_elements`` products: no [n, R, m] temporary, and no matrix
    product, which at a population's sizes costs a thread-pool wake-up (milliseconds on a busy
    2-core machine). The distance to it is then pymoo's ``|p - (p . u) u|``."""
    scale = ideal - nadir
    scale = torch.where(scale == 0, 1e-12, scale)
    normalised = (ideal - objectives) / scale
    unit = directions / directions.norm(dim=1, keepdim=True)
    niche = []
    for p in normalised.split(max(1, chunk_elements // unit.shape[0])):
        dot = p[:, :1] * unit[:, 0]  # [chunk, R]
        for k in range(1, unit.shape[1]):
            dot.addcmul_(p[:, k : k + 1], unit[:, k])
        niche.append(dot.abs_().argmax(1))
    niche = torch.cat(niche)
    u = unit[niche]
    distance = (normalised - (normalised * u).sum(1, keepdim=True) * u).norm(dim=1)
    return niche, distance


def niching(niche: torch.Tensor, distance: torch.Tensor, niche_count: torch.Tensor, n_remaining: int,
            generator: torch.Generator | None = None) -> torch.Tensor:
    """Indices of ``n_remaining`` of the last front's points, given their ``niche`` [L] and
    ``distance`` [L] and the survivors' count per direction, ``niche_count`` [R] (not changed)."""
    device = niche.device
    count = niche_count.clone()
    available = torch.ones(niche.shape[0], dtype=torch.bool, device=device)
    chosen, n_chosen = [], 0
    while n_chosen < n_remaining:
        candidates = niche[available].unique()
        least = candidates[count[candidates] == count[candidates].min()]
        least = least[torch.randperm(least.numel(), generator=generator).to(device)[: n_remaining - n_chosen]]
        members = (available & torch.isin(niche, least)).nonzero().flatten()
        # one member per niche: the closest where the niche has no survivor yet, else any; ties at random
        members = members[torch.randperm(members.numel(), generator=generator).to(device)]
        key = torch.where(count[niche[members]] == 0, distance[members], 0.0)
        members = members[torch.sort(key, stable=True).indices]
        members = members[torch.sort(niche[members], stable=True).indices]
        first = torch.ones_like(members, dtype=torch.bool)
        first[1:] = niche[members[1:]] != niche[members[:-1]]
        picks = members[first]
        available[picks] = False
        count[niche[picks]] += 1  # one pick per niche: no repeated index
        chosen.append(picks)
        n_chosen += picks.numel()
    return torch.cat(chosen) if chosen else torch.zeros(0, dtype=torch.int64, device=device)


def reference_direction_survival(
    objectives: torch.Tensor, n_survive: int, directions: torch.Tensor, normalization: HyperplaneNormalization,
    generator: torch.Generator | None = None, *, backend: str = "auto",
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """NSGA-III survival of ``objectives`` [n, m] (maximised) to ``n_survive``: the survivors'
    indices (whole fronts first, in index order, then the last front's picks), and every point's
    rank and reference direction (niche; -1 past the last front that takes part, which pymoo does
    not associate either). Updates ``normalization``."""
    objectives = check_objectives(objectives).double()
    n = objectives.shape[0]
    if not 0 < n_survive <= n:
        raise ValueError(f"n_survive={n_survive}: expected 1 .. {n} (the number of points).")
    ranks = fast_non_dominated_sort(objectives, backend=backend)
    normalization.update(objectives, (ranks == 0).nonzero().flatten())
    # the fronts that take part: up to the first one at which n_survive points are ranked (pymoo's)
    last = int((torch.bincount(ranks).cumsum(0) >= n_survive).nonzero()[0])
    taking_part = (ranks <= last).nonzero().flatten()
    associated, distance = associate(objectives[taking_part], directions.to(objectives), normalization.ideal,
                                     normalization.nadir)
    niche = torch.full_like(ranks, -1)
    niche[taking_part] = associated
    before = (ranks < last).nonzero().flatten()
    split = (ranks == last).nonzero().flatten()
    n_remaining = n_survive - before.numel()
    if n_remaining == split.numel():
        return taking_part, ranks, niche
    niche_count = torch.bincount(niche[before], minlength=directions.shape[0])
    in_split = ranks[taking_part] == last
    picks = niching(niche[split], distance[in_split], niche_count, n_remaining, generator)
    return torch.cat((before, split[picks])), ranks, niche
