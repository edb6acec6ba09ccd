"""The declared comparison's report (``benchmarks/protocol.md``): its cells with their provenance,
and its two test families, run once, when every declared cell is complete.

Family A: two-sided Welch tests of the primary metric, {nsga2, moead} x {random, adr+episodes} x
{limited, back, run}, Holm over the 12; family B: ``nsga2+magnitude+immigrants50`` against
``random`` in limited and back, Holm over the 2. Each claim's plain answer: *reproduced* (the
adjusted test rejects at alpha in the paper's direction: the MOL method's distance is lower),
*contradicted* (it rejects the other way) or *not shown*. Until the family is complete the report
is descriptive: per cell n, mean +- std and a bootstrap interval of the mean, no p-value.

Examples:
    >>> A[0], B[0], len(A), len(B)
    (('nsga2', 'random', 'limited'), ('nsga2+magnitude+immigrants50', 'random', 'limited'), 12, 2)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from mol_torchrl.reporting.pooling import cell_provenance, check_poolable
from mol_torchrl.reporting.statistics import (
    RESAMPLES,
    bootstrap_interval,
    holm,
    probability_of_improvement_interval,
    stratified_iqm,
    welch,
    welch_interval,
)
from mol_torchrl.reporting.trials import group

FROZEN = "6c58a87c6bd40ad4b6f3d50f4b8841327cb5786d"  # the commit that added benchmarks/protocol.md
PRIMARY = "grid_mean_distance_over_draws"  # the protocol's primary metric (K = 5 draws)
SECONDARY = "population_mean_distance_over_draws"  # H-population's metric: exploratory, no test declared
SCENARIOS = ("limited", "back", "run")
A = [(mol, base, sc) for sc in SCENARIOS for mol in ("nsga2", "moead") for base in ("random", "adr+episodes")]
B = [("nsga2+magnitude+immigrants50", "random", sc) for sc in ("limited", "back")]
ALPHA = 0.05
PAPER = dict(simulations=45_000, control_period=0.1, episode_s=40.0)  # the paper's experiment

Declared = Mapping[tuple[str, str], Iterable[int]]  # (method, scenario) -> the seeds declared


def _scores(runs: list[dict], metric: str = PRIMARY) -> np.ndarray:
    return np.array([r["metrics"][metric] for r in runs], dtype=float)


def missing(trials: list[dict], declared: Declared) -> dict[tuple[str, str], list[int]]:
    """The declared seeds of each cell with no finished trial (cells with none missing left out)."""
    done = {(t["method"], t["scenario"], t["seed"]) for t in trials}
    out = {cell: [s for s in seeds if (*cell, s) not in done] for cell, seeds in declared.items()}
    return {cell: seeds for cell, seeds in out.items() if seeds}


def family_tests(cells: Mapping[tuple[str, str], list[dict]], family: list[tuple[str, str, str]]) -> list[dict]:
    """Each test of ``family``: Welch's t and p, Holm's adjusted p over the family, the difference
    of means (method - baseline) with its Welch 95% interval, and the plain answer."""
    rows = []
    for method, baseline, scenario in family:
        x, y = _scores(cells.get((method, scenario), [])), _scores(cells.get((baseline, scenario), []))
        t, p = welch(x, y) if len(x) and len(y) else (math.nan, math.nan)
        diff, low, high = welch_interval(x, y) if len(x) and len(y) else (math.nan,) * 3
        rows.append(dict(method=method, baseline=baseline, scenario=scenario, n=(len(x), len(y)), t=t, p=p,
                         diff=diff, low=low, high=high))
    for row, adjusted in zip(rows, holm([r["p"] for r in rows])):
        row["holm"] = adjusted
        rejects = not math.isnan(adjusted) and adjusted < ALPHA
        row["answer"] = ("reproduced" if row["diff"] < 0 else "contradicted") if rejects else "not shown"
    return rows


def _cell_rows(cells: Mapping[tuple[str, str], list[dict]], declared: Declared, resamples: int) -> list[str]:
    rows = ["| method | scenario | n (of declared) | mean +- std | 95% bootstrap interval of the mean | commits | "
            "hosts: seeds |", "|---|---|---|---|---|---|---|"]
    for (method, scenario), seeds in declared.items():
        runs = cells.get((method, scenario), [])
        x = _scores(runs)
        spread = f"{x.mean():.3f} +- {x.std(ddof=1):.3f}" if len(x) > 1 else (f"{x[0]:.3f}" if len(x) else "n/a")
        interval = "[{:.3f}, {:.3f}]".format(*bootstrap_interval(x, resamples=resamples)[1:]) if len(x) > 1 else "n/a"
        info = cell_provenance(runs) if runs else {"commits": [], "seeds_by_host": {}}
        hosts = "; ".join(f"{h}: {','.join(map(str, s))}" for h, s in info["seeds_by_host"].items())
        commits = ", ".join(c[:7] for c in info["commits"])
        rows.append(f"| {method} | {scenario} | {len(x)} ({len(list(seeds))}) | {spread} | {interval} | "
                    f"{commits} | {hosts} |")
    return rows


def _secondary_rows(cells: Mapping[tuple[str, str], list[dict]], declared: Declared) -> list[str]:
    """H-population's metric per cell, descriptive: n, mean +- std (no test: the protocol declares
    none; each method is scored on its own final population, so easy populations score low)."""
    rows = []
    for cell in declared:
        runs = [r for r in cells.get(cell, []) if SECONDARY in r["metrics"]]
        x = _scores(runs, SECONDARY)
        if len(x):
            spread = f"{x.mean():.3f} +- {x.std(ddof=1):.3f}" if len(x) > 1 else f"{x[0]:.3f}"
            rows.append(f"| {cell[0]} | {cell[1]} | {len(x)} | {spread} |")
    if not rows:
        return []
    return [f"Secondary metric, exploratory (H-population): `{SECONDARY}`, each method's final population "
            "(Random's and ADR's: NSGA-II survival over the commands they told, as the paper does).", "",
            "| method | scenario | n | mean +- std |", "|---|---|---|---|", *rows, ""]


def _aggregate_rows(cells: Mapping[tuple[str, str], list[dict]], resamples: int) -> list[str]:
    """rliable's aggregates of each method over the scenarios it shares with random: the IQM with its
    stratified bootstrap interval beside random's over the same scenarios (rows over different
    scenarios do not compare), and the probability of improvement over random with its interval."""
    baseline = {sc: _scores(cells[("random", sc)]) for sc in SCENARIOS if cells.get(("random", sc))}
    rows = []
    for method in dict.fromkeys(m for m, _ in cells):
        scores = {sc: _scores(cells[(method, sc)]) for sc in baseline if cells.get((method, sc))}
        if not scores or method == "random":
            continue
        random = {sc: baseline[sc] for sc in scores}
        iqms = ["{:.3f} [{:.3f}, {:.3f}]".format(*stratified_iqm(s, resamples=resamples)) for s in (scores, random)]
        poi = probability_of_improvement_interval(scores, random, resamples=resamples)
        poi = "{:.2f} [{:.2f}, {:.2f}]".format(*poi)
        rows.append(f"| {method} | {', '.join(scores)} | {iqms[0]} | {iqms[1]} | {poi} |")
    if not rows:
        return []
    return ["Aggregates (rliable's estimators, stratified over the scenarios named; lower IQM is better):", "",
            "| method | scenarios | IQM (95% stratified bootstrap) | random's IQM, same scenarios | "
            "P(improvement over random) (95%) |", "|---|---|---|---|---|", *rows, ""]


def budget_lines(trials: list[dict]) -> list[str]:
    """What fraction of the paper's experiment the trials are, read from their own records (each
    value once; two where trials differ; nothing where the records lack the fields)."""
    configs = [t["config"] for t in trials if {"control_period", "episode_steps"} <= set(t.get("config") or {})]
    simulations = [t["metrics"]["simulations"] for t in trials if "simulations" in t["metrics"]]
    told = [len(t["metrics"]["curriculum_curve"]) for t in trials if "curriculum_curve" in t["metrics"]]
    if not simulations or not told or not configs:
        return []

    def each(values, form: str = ",g") -> str:
        return " / ".join(dict.fromkeys(format(v, form) for v in sorted(values)))  # as printed, once each

    stages = "; ".join(f"stages at generations {at.replace(',', ', ')}, of which "
                       f"{', '.join(g for g in at.split(',') if int(g) < min(told))} reached"
                       for at in sorted({c["schedule_at"] for c in configs if c.get("schedule_at")}))
    fraction = each((x / PAPER["simulations"] for x in simulations), ".2f")
    return [f"**Budget**, from the trials' records: {each(simulations)} simulations (the paper's "
            f"{PAPER['simulations']:,}: {fraction} of it), {each(c['control_period'] for c in configs)} s control "
            f"period (the paper's {PAPER['control_period']:g} s), "
            f"{each(c['episode_steps'] * c['control_period'] for c in configs)} s episodes (the paper's "
            f"{PAPER['episode_s']:g} s), {each(told)} generations told the curriculum; its operator schedule has "
            f"{stages or '?'}. A stage never reached is a part of the paper's method these trials do not test.", ""]


def _test_rows(rows: list[dict]) -> list[str]:
    out = ["| method | baseline | scenario | n | difference (95% CI) | t | p | Holm p | answer |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['method']} | {r['baseline']} | {r['scenario']} | {r['n'][0]} vs {r['n'][1]} | "
                   f"{r['diff']:+.3f} [{r['low']:+.3f}, {r['high']:+.3f}] | {r['t']:.2f} | {r['p']:.4f} | "
                   f"{r['holm']:.4f} | {r['answer']} |")
    return out


def family_report(trials: list[dict], declared: Declared, frozen: str,
                  equivalent: Mapping[str, str] | None = None, resamples: int = RESAMPLES) -> str:
    """The markdown report of the declared family: ``declared`` its cells and seeds, ``frozen`` the
    commit the protocol names; trials of other commits are pooled only where ``equivalent`` maps
    them to it (checked by ``benchmarks/bit_identity.py``), else refused (``ValueError``);
    ``resamples`` of each bootstrap interval (the protocol's 10 000 by default)."""
    trials = [t for t in trials if (t["method"], t["scenario"]) in declared]
    cells = group(trials)
    check_poolable(cells, equivalent)
    others = sorted({c for runs in cells.values() for c in cell_provenance(runs)["commits"]} - {frozen})
    if any((equivalent or {}).get(c) != frozen for c in others):
        raise ValueError(f"trials of commits {others} beside the frozen {frozen[:7]}: not declared equivalent.")
    gaps = missing(trials, declared)
    total = sum(len(list(seeds)) for seeds in declared.values())
    lines = [f"# The declared comparison (frozen commit {frozen[:7]})", ""]
    if gaps:
        lines += [f"**Partial: {total - sum(map(len, gaps.values()))} of {total} declared trials finished. "
                  "Descriptive only: the declared tests run once, when every cell is complete.**", ""]
    lines += [f"Primary metric: `{PRIMARY}` (lower is better; standing still scores 1.18).", "",
              *_cell_rows(cells, declared, resamples), ""]
    lines += [*_aggregate_rows(cells, resamples), *_secondary_rows(cells, declared), *budget_lines(trials)]
    if not gaps:
        lines += ["## Family A (Holm over 12)", "", *_test_rows(family_tests(cells, A)), "",
                  "## Family B (Holm over 2)", "", *_test_rows(family_tests(cells, B)), ""]
    return "\n".join(lines)
