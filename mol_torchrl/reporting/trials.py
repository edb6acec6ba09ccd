"""Trials and the methods they ran: a trial is ``{"method", "scenario", "seed", "metrics"}``
(its metrics.json). A method is a label: ``nsga2``, ``moead``, ``adr``, ``random``, or a variant
of one of them (``nsga2:P-08-S-10``, ``nsga2+magnitude``): a label counts as MOL when its algorithm
(the part before ``:`` or ``+``) is NSGA-II or MOEA/D, as a baseline when it is ADR or Random."""

from __future__ import annotations

import re
from collections import defaultdict

import numpy as np

MOL = ("nsga2", "moead")

BASELINES = ("random", "adr")

def algorithm(method: str) -> str:
    """The algorithm a method label runs: ``nsga2+magnitude`` -> ``nsga2``."""
    return re.split(r"[:+]", method, maxsplit=1)[0]

def is_mol(method: str) -> bool:
    return algorithm(method) in MOL

def group(trials: list[dict]) -> dict[tuple[str, str], list[dict]]:
    """Trials by (method, scenario); each trial is {"method", "scenario", "seed", "metrics"}."""
    out = defaultdict(list)
    for t in trials:
        out[(t["method"], t["scenario"])].append(t)
    for runs in out.values():
        runs.sort(key=lambda t: t["seed"])
    return dict(out)

def values(runs: list[dict], metric: str) -> np.ndarray:
    return np.array([r["metrics"][metric] for r in runs], dtype=float)

def methods_in(trials: list[dict]) -> list[str]:
    """The methods present, MOL first (the paper's order), then baselines, variants after their algorithm."""
    present = sorted({t["method"] for t in trials})
    order = {name: i for i, name in enumerate((*MOL, *BASELINES))}
    return sorted(present, key=lambda m: (order.get(algorithm(m), len(order)), m != algorithm(m), m))
