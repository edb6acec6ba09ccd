"""The declared comparisons' reports: their cells with their provenance, and their test families,
run once, when every declared cell is complete. A :class:`Design` is what a protocol declares.

``FAMILY`` (``benchmarks/protocol.md``): family A, two-sided Welch tests of the primary metric,
{nsga2, moead} x {random, adr+episodes} x {limited, back, run}, Holm over the 12; family B,
``nsga2+magnitude+immigrants50`` against ``random`` in limited and back, Holm over the 2.
``ROUGH`` (``benchmarks/protocol_rough.md``): NSGA-III against the two terrain baselines on the
terrain test set, Holm over the 2. Each claim's plain answer: *reproduced* (or *supported*, for a
hypothesis of this project's: the adjusted test rejects at alpha in the claimed direction, the
claimed method's distance lower), *contradicted* (it rejects the other way) or *not shown*. Until
the cells are complete the report is descriptive: per cell n, mean +- std and a bootstrap interval
of the mean, no p-value.

Examples:
    >>> A[0], B[0], len(A), len(B)
    (('nsga2', 'random', 'limited'), ('nsga2+magnitude+immigrants50', 'random', 'limited'), 12, 2)
    >>> ROUGH.families["Family R (Holm over 2)"][1]
    ('nsga3', 'terrain-levels', 'rough')
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from mol_torchrl.reporting.pooling import cell_provenance, check_poolable, hosts_line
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
Test = tuple[str, str, str]  # (method, baseline, scenario): the method's distance lower is the claim


@dataclass(frozen=True)
class Design:
    """What a protocol declares for its report: the primary metric and its reference value, the
    scenarios the aggregates stratify over and the baseline they compare with, the test families
    (title -> tests), the word for a claim the tests bear out, and the secondary metric
    (exploratory) with the sentence that says what it measures."""

    title: str
    primary: str
    reference: str
    scenarios: tuple[str, ...]
    baseline: str
    families: dict[str, list[Test]]
    secondary: str
    secondary_note: str
    borne_out: str = "reproduced"
    by_tile: bool = False  # a table of the primary metric by terrain type and difficulty level


FAMILY = Design(
    title="The declared comparison", primary=PRIMARY, reference="standing still scores 1.18",
    scenarios=SCENARIOS, baseline="random",
    families={"Family A (Holm over 12)": A, "Family B (Holm over 2)": B}, secondary=SECONDARY,
    secondary_note="Secondary metric, exploratory (H-population): each method's final population (Random's "
                   "and ADR's: NSGA-II survival over the commands they told, as the paper does).")
ROUGH = Design(
    title="The rough-terrain comparison", primary="terrain_mean_distance_over_draws",
    reference="standing still scores 1.36: the 27 commands' mean norm", scenarios=("rough",),
    baseline="terrain-uniform",
    families={"Family R (Holm over 2)": [("nsga3", "terrain-uniform", "rough"), ("nsga3", "terrain-levels", "rough")]},
    secondary=PRIMARY, borne_out="supported", by_tile=True,
    secondary_note="Secondary metric, exploratory: the 125-command grid on flat tiles (difficulty 0).")
DESIGNS = {"family": FAMILY, "rough": ROUGH}

Declared = Mapping[tuple[str, str], Iterable[int]]  # (method, scenario) -> the seeds declared


def _scores(runs: list[dict], metric: str = PRIMARY) -> np.ndarray:
    return np.array([r["metrics"][metric] for r in runs], dtype=float)


def missing(trials: list[dict], declared: Declared, failed: Iterable[tuple[str, str, int]] = ()
            ) -> dict[tuple[str, str], list[int]]:
    """The declared seeds of each cell with no finished trial (cells with none missing left out);
    ``failed`` trials (declared missing after three failures, as the protocols allow) are not
    waited for."""
    done = {(t["method"], t["scenario"], t["seed"]) for t in trials} | {tuple(f) for f in failed}
    out = {cell: [s for s in seeds if (*cell, s) not in done] for cell, seeds in declared.items()}
    return {cell: seeds for cell, seeds in out.items() if seeds}


def family_tests(cells: Mapping[tuple[str, str], list[dict]], family: list[Test], metric: str = PRIMARY,
                 borne_out: str = "reproduced") -> list[dict]:
    """Each test of ``family`` on ``metric``: Welch's t and p, Holm's adjusted p over the family, the
    difference of means (method - baseline) with its Welch 95% interval, and the plain answer."""
    rows = []
    for method, baseline, scenario in family:
        x, y = (_scores(cells.get((m, scenario), []), metric) for m in (method, baseline))
        t, p = welch(x, y) if len(x) and len(y) else (math.nan, math.nan)
        diff, low, high = welch_interval(x, y) if len(x) and len(y) else (math.nan,) * 3
        rows.append(dict(method=method, baseline=baseline, scenario=scenario, n=(len(x), len(y)), t=t, p=p,
                         diff=diff, low=low, high=high))
    for row, adjusted in zip(rows, holm([r["p"] for r in rows])):
        row["holm"] = adjusted
        rejects = not math.isnan(adjusted) and adjusted < ALPHA
        row["answer"] = (borne_out if row["diff"] < 0 else "contradicted") if rejects else "not shown"
    return rows


def _cell_rows(cells: Mapping[tuple[str, str], list[dict]], declared: Declared, resamples: int,
               metric: str = PRIMARY, exploratory: Declared | None = None) -> list[str]:
    rows = ["| method | scenario | n (of declared) | mean +- std | 95% bootstrap interval of the mean | commits | "
            "hosts: seeds |", "|---|---|---|---|---|---|---|"]
    for (method, scenario), seeds in {**declared, **(exploratory or {})}.items():
        runs = cells.get((method, scenario), [])
        method = method if (method, scenario) in declared else f"{method} (exploratory)"
        x = _scores(runs, metric)
        spread = f"{x.mean():.3f} +- {x.std(ddof=1):.3f}" if len(x) > 1 else (f"{x[0]:.3f}" if len(x) else "n/a")
        interval = "[{:.3f}, {:.3f}]".format(*bootstrap_interval(x, resamples=resamples)[1:]) if len(x) > 1 else "n/a"
        info = cell_provenance(runs) if runs else {"commits": [], "seeds_by_host": {}}
        hosts = "; ".join(f"{h}: {','.join(map(str, s))}" for h, s in info["seeds_by_host"].items())
        commits = ", ".join(c[:7] for c in info["commits"])
        rows.append(f"| {method} | {scenario} | {len(x)} ({len(list(seeds))}) | {spread} | {interval} | "
                    f"{commits} | {hosts} |")
    return rows


def _secondary_rows(cells: Mapping[tuple[str, str], list[dict]], declared: Declared, design: Design) -> list[str]:
    """The design's secondary metric per cell, descriptive: n, mean +- std (no test: the protocol
    declares none)."""
    rows = []
    for cell in declared:
        runs = [r for r in cells.get(cell, []) if design.secondary in r["metrics"]]
        x = _scores(runs, design.secondary)
        if len(x):
            spread = f"{x.mean():.3f} +- {x.std(ddof=1):.3f}" if len(x) > 1 else f"{x[0]:.3f}"
            rows.append(f"| {cell[0]} | {cell[1]} | {len(x)} | {spread} |")
    if not rows:
        return []
    return [f"{design.secondary_note} `{design.secondary}`:", "",
            "| method | scenario | n | mean +- std |", "|---|---|---|---|", *rows, ""]


def _aggregate_rows(cells: Mapping[tuple[str, str], list[dict]], resamples: int, design: Design = FAMILY,
                    exploratory: Iterable[tuple[str, str]] = ()) -> list[str]:
    """rliable's aggregates of each method over the design's scenarios it shares with the baseline:
    the IQM with its stratified bootstrap interval beside the baseline's over the same scenarios
    (rows over different scenarios do not compare), and the probability of improvement over the
    baseline with its interval."""
    name, metric = design.baseline, design.primary
    baseline = {sc: _scores(cells[(name, sc)], metric) for sc in design.scenarios if cells.get((name, sc))}
    rows = []
    for method in dict.fromkeys(m for m, _ in cells):
        scores = {sc: _scores(cells[(method, sc)], metric) for sc in baseline if cells.get((method, sc))}
        if not scores or method == name:
            continue
        same = {sc: baseline[sc] for sc in scores}
        iqms = ["{:.3f} [{:.3f}, {:.3f}]".format(*stratified_iqm(s, resamples=resamples)) for s in (scores, same)]
        poi = "{:.2f} [{:.2f}, {:.2f}]".format(*probability_of_improvement_interval(scores, same, resamples=resamples))
        label = f"{method} (exploratory)" if any((method, sc) in exploratory for sc in scores) else method
        rows.append(f"| {label} | {', '.join(scores)} | {iqms[0]} | {iqms[1]} | {poi} |")
    if not rows:
        return []
    return ["Aggregates (rliable's estimators, stratified over the scenarios named; lower IQM is better):", "",
            f"| method | scenarios | IQM (95% stratified bootstrap) | {name}'s IQM, same scenarios | "
            f"P(improvement over {name}) (95%) |", "|---|---|---|---|---|", *rows, ""]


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


def _tile_rows(cells: Mapping[tuple[str, str], list[dict]], declared: Declared) -> list[str]:
    """The terrain test set by tile: per method, each terrain type's mean distance (over its levels)
    and each level's (over the types), mean +- std over the trials (exploratory)."""
    tiles = {cell: [r["metrics"]["terrain_tiles"] for r in cells.get(cell, []) if r["metrics"].get("terrain_tiles")]
             for cell in declared}
    first = next((t[0] for t in tiles.values() if t), None)
    if first is None:
        return []
    types, levels = list(dict.fromkeys(t["type"] for t in first)), sorted({t["difficulty"] for t in first})

    def by(runs, key, value) -> str:
        x = np.array([np.mean([t["mean_distance"] for t in run if t[key] == value]) for run in runs])
        return f"{x.mean():.3f} +- {x.std(ddof=1):.3f}" if len(x) > 1 else f"{x[0]:.3f}"

    rows = [f"| {m} | {sc} | {len(runs)} | " + " | ".join([*(by(runs, "type", k) for k in types),
                                                           *(by(runs, "difficulty", d) for d in levels)]) + " |"
            for (m, sc), runs in tiles.items() if runs]
    return ["By tile, exploratory (`terrain_tiles`: the primary metric over each type's levels, then over each "
            "level's types):",
            "", "| method | scenario | n | " + " | ".join([*types, *(f"level {d:.2f}" for d in levels)]) + " |",
            "|---" * (3 + len(types) + len(levels)) + "|", *rows, ""]


def unstable_lines(trials: list[dict]) -> list[str]:
    """The unstable simulations (each env reset and counted, never a crash): the training envs', and
    the evaluation envs' where the records have them (an unstable evaluation episode ends there, its
    remaining steps at zero velocity, as a fall's)."""
    counts = [t["metrics"]["unstable_resets"] for t in trials if "unstable_resets" in t["metrics"]]
    if not counts:
        return []
    hit = [c for c in counts if c]
    line = (f"Unstable simulations in training (each env reset and counted): {sum(counts)} in {len(hit)} of "
            f"{len(counts)} trials" + (f" (at most {max(hit)} in one)" if hit else ""))
    evaluation = [t["metrics"]["evaluation_unstable_resets"] for t in trials
                  if "evaluation_unstable_resets" in t["metrics"]]
    if evaluation:
        final = [sum(e["draws"]) for e in evaluation]
        line += (f"; in the final evaluations {sum(final)} episodes so ended, in {sum(map(bool, final))} of "
                 f"{len(final)} trials; the training curve's env reset {sum(e['curve_env'] for e in evaluation)} times")
    if len(evaluation) < len(trials):
        line += (f"; the evaluations' counts are not in {len(trials) - len(evaluation)} trials' records (their commit "
                 "predates that count)")
    resumed = sum(bool(t["metrics"].get("provenance_resumed")) for t in trials)
    if resumed:
        line += (f". {resumed} of {len(trials)} trials resumed: their training (and training-curve) counts start at "
                 "their last resume")
    return [line + ".", ""]


def _test_rows(rows: list[dict]) -> list[str]:
    out = ["| method | baseline | scenario | n | difference (95% CI) | t | p | Holm p | answer |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['method']} | {r['baseline']} | {r['scenario']} | {r['n'][0]} vs {r['n'][1]} | "
                   f"{r['diff']:+.3f} [{r['low']:+.3f}, {r['high']:+.3f}] | {r['t']:.2f} | {r['p']:.4f} | "
                   f"{r['holm']:.4f} | {r['answer']} |")
    return out


def family_report(trials: list[dict], declared: Declared, frozen: str,
                  equivalent: Mapping[str, str] | None = None, resamples: int = RESAMPLES,
                  design: Design = FAMILY, failed: Iterable[tuple[str, str, int]] = (),
                  exploratory: Declared | None = None) -> str:
    """The markdown report of a declared comparison: ``declared`` its cells and seeds, ``frozen``
    the commit its protocol names, ``design`` what the protocol declares (the family's by
    default), ``failed`` the declared trials reported missing after three failures (the tests
    then run without them, saying so), ``exploratory`` cells shown beside the declared ones
    (labelled, in the tables and aggregates; the tests never wait for them); trials of other
    commits are pooled only where ``equivalent`` maps them to it (checked by
    ``benchmarks/bit_identity.py``), else refused (``ValueError``); ``resamples`` of each
    bootstrap interval (the protocol's 10 000 by default)."""
    trials = [t for t in trials if (t["method"], t["scenario"]) in {**declared, **(exploratory or {})}]
    done = {(t["method"], t["scenario"], t["seed"]) for t in trials}
    wanted = {(*cell, seed) for cell, seeds in declared.items() for seed in seeds}
    failed = sorted((set(map(tuple, failed)) & wanted) - done)  # declared, not finished after all, once each
    cells = group(trials)
    check_poolable(cells, equivalent)
    others = sorted({c for runs in cells.values() for c in cell_provenance(runs)["commits"]} - {frozen})
    if any((equivalent or {}).get(c) != frozen for c in others):
        raise ValueError(f"trials of commits {others} beside the frozen {frozen[:7]}: not declared equivalent.")
    gaps = missing(trials, declared, failed)
    total = sum(len(list(seeds)) for seeds in declared.values())
    lines = [f"# {design.title} (frozen commit {frozen[:7]})", ""]
    if gaps:
        lines += [f"**Partial: {len(done & wanted)} of {total} declared trials finished. Descriptive only: the "
                  "declared tests run once, when every cell is complete.**", ""]
    if failed:
        lines += ["Missing (failed three times, never replaced by another seed): "
                  + ", ".join(f"{m} {sc} seed {seed}" for m, sc, seed in failed) + ".", ""]
    lines += [f"Primary metric: `{design.primary}` (lower is better; {design.reference}).", "",
              *_cell_rows(cells, declared, resamples, design.primary, exploratory), "", *hosts_line(trials),
              *unstable_lines(trials)]
    shown = {**declared, **(exploratory or {})}
    lines += [*_aggregate_rows(cells, resamples, design, exploratory or {}),
              *(_tile_rows(cells, shown) if design.by_tile else []), *_secondary_rows(cells, shown, design),
              *budget_lines(trials)]
    for title, family in design.families.items() if not gaps else ():
        lines += [f"## {title}", "", *_test_rows(family_tests(cells, family, design.primary, design.borne_out)), ""]
    return "\n".join(lines)
