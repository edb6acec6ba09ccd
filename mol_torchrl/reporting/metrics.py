"""The metric registry: every figure the reports show of a trial, once, with its label, which way
is better and how many decimals it is shown with. A new metric is one entry here."""

from __future__ import annotations

from typing import NamedTuple


class Metric(NamedTuple):
    """A figure of a trial: a metrics.json key, or a curriculum diagnostic of its log rows
    (``curriculum/...``, read as its mean over the second half of the trial's generations)."""

    key: str
    label: str
    lower_is_better: bool | None  # None: neither (a description, not a score)
    decimals: int = 3


# the final metrics (metrics.json) the summary table and the bars show
FINAL = (Metric("grid_mean_distance", "grid distance", True),
         Metric("population_mean_distance", "population distance", True),
         Metric("quadrant_density", "quadrant density", None),
         Metric("grid_falls", "grid falls (of 125)", True))
# the curriculum's diagnostics (mol_torchrl/diagnostics.py), averaged over each trial's second half
# of generations, when the population has settled
DIAGNOSTICS = (Metric("curriculum/cxy_q50", "trained |c_xy| median", None, 2),
               Metric("curriculum/cxy_q90", "trained |c_xy| q90", None, 2),
               Metric("curriculum/grid_coverage", "grid coverage", None, 3),
               Metric("curriculum/survivor_age_mean", "survivors' age", None, 1))
# the diagnostics a low grid distance is correlated with, the first also within methods
PREDICTORS = (DIAGNOSTICS[2], DIAGNOSTICS[0])
REGISTRY = {m.key: m for m in (*FINAL, *DIAGNOSTICS)}
