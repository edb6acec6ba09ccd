"""The comparison's markdown report: per method and scenario mean +- std, the interquartile
mean, Welch t-tests of each MOL method against each baseline and the best baseline with the
relative error reduction the paper reports, where the grid error is, what goes with a low one,
and every trial."""

from __future__ import annotations

import itertools
import math
from collections import defaultdict

import numpy as np
from scipy import stats

from mol_torchrl.metrics import command_grid
from mol_torchrl.reporting.metrics import DIAGNOSTICS, FINAL, PREDICTORS
from mol_torchrl.reporting.statistics import welch
from mol_torchrl.reporting.trials import BASELINES, group, is_mol, values


def summary(trials: list[dict]) -> dict[tuple[str, str], dict[str, tuple[float, float, int]]]:
    """(method, scenario) -> metric -> (mean, std (ddof 1), n)."""
    out = {}
    for key, runs in group(trials).items():
        out[key] = {}
        for metric in (m.key for m in FINAL):
            if not all(metric in r["metrics"] for r in runs):
                continue
            v = values(runs, metric)
            out[key][metric] = (float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0, len(v))
    return out

def welch_tests(trials: list[dict], metric: str = "grid_mean_distance") -> list[dict]:
    """Each MOL method against each baseline and against the best baseline (lowest mean), per
    scenario: Welch's t-test on ``metric`` and the relative error reduction
    (baseline mean - MOL mean) / baseline mean, as the paper reports."""
    groups, rows = group(trials), []
    for scenario in sorted({s for _, s in groups}):
        mols = sorted(m for m, s in groups if s == scenario and is_mol(m))
        bases = [b for b in BASELINES if (b, scenario) in groups]
        if not bases:
            continue
        best = min(bases, key=lambda b: values(groups[(b, scenario)], metric).mean())
        for mol in mols:
            x = values(groups[(mol, scenario)], metric)
            for base in [*bases, "best baseline"]:
                name = best if base == "best baseline" else base
                y = values(groups[(name, scenario)], metric)
                t, p = welch(x, y)
                rows.append({"scenario": scenario, "mol": mol, "baseline": name, "best": base == "best baseline",
                             "metric": metric, "mol_mean": float(x.mean()), "baseline_mean": float(y.mean()),
                             "reduction": float((y.mean() - x.mean()) / y.mean()), "t": t, "p": p,
                             "n": (len(x), len(y))})
    return rows

def iqm_interval(x: np.ndarray, confidence: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    """The interquartile mean of ``x`` with a percentile bootstrap interval: rliable's estimator
    for few-run comparisons (Agarwal et al., 2021), computed with scipy (rliable itself ships as an
    sdist with arch and seaborn). With fewer than 3 runs the interval is the range of the values.

    Examples:
        >>> iqm_interval(np.array([0.1, 0.2, 0.3, 0.4, 10.0]))[0]  # the outlier trimmed
        0.3
    """
    x = np.asarray(x, dtype=float)
    iqm = float(stats.trim_mean(x, 0.25))
    if len(x) < 3 or np.ptp(x) == 0:
        return iqm, float(x.min()), float(x.max())
    boot = stats.bootstrap((x,), lambda v, axis: stats.trim_mean(v, 0.25, axis=axis), confidence_level=confidence,
                           n_resamples=2000, method="percentile", random_state=np.random.default_rng(seed))
    return iqm, float(boot.confidence_interval.low), float(boot.confidence_interval.high)

def second_half_mean(metrics: dict, key: str, budget: int | None = None) -> float:
    """The mean of a curriculum diagnostic over the second half of a trial's generations (those up to
    ``budget`` simulations, if given); NaN if the trial logged none."""
    curve = [row for row in metrics.get("curriculum_curve") or [] if budget is None or row["simulations"] <= budget]
    half = [row[key] for row in curve[len(curve) // 2:] if key in row]
    return float(np.mean(half)) if half else math.nan

def planar_speed() -> np.ndarray:
    """|c_xy| of each of the paper's 125 grid commands, in ``command_grid()``'s order (rounded, so
    that equal speeds compare equal: 6 values on the 5x5x5 grid)."""
    return np.linalg.norm(command_grid().numpy()[:, :2], axis=1).round(6)

def _escape(text: str) -> str:
    """A label as a markdown table cell: its | escaped."""
    return text.replace("|", "\\|")

def fast_and_slow(metrics: dict, speed: float = 1.0) -> dict[str, float]:
    """The grid distance and falls of a trial split at ``|c_xy| = speed`` over the paper's 125-grid
    (``grid_distance_per_command`` is in ``command_grid()``'s order): where the error is."""
    distance = np.asarray(metrics["grid_distance_per_command"], dtype=float)
    fell = np.asarray(metrics["grid_fell_per_command"], dtype=float)
    planar = planar_speed()
    if distance.shape != planar.shape:
        raise ValueError(f"grid_distance_per_command has {distance.size} values; "
                         f"expected {planar.size} (the 5x5x5 grid).")
    fast = planar > speed
    return {"fast_distance": float(distance[fast].mean()), "fast_falls": float(fell[fast].sum()),
            "slow_distance": float(distance[~fast].mean()), "slow_falls": float(fell[~fast].sum()),
            "fast_commands": int(fast.sum())}

def logs_per_command(metrics: dict) -> bool:
    """Whether a trial logged its distance and fall at each of the 125 grid commands."""
    size = len(command_grid())
    return all(len(metrics.get(key, ())) == size for key in ("grid_distance_per_command", "grid_fell_per_command"))

def diagnostics_table(trials: list[dict]) -> list[str]:
    """Per method and scenario: the grid error at fast and slow commands, and what the curriculum
    trained on (second-half means of the diagnostics), each a mean +- std over the seeds that
    logged it (n/a where none did)."""
    size = len(command_grid())
    usable = [t for t in trials if logs_per_command(t["metrics"])]
    if not usable:
        return []
    fast = fast_and_slow(usable[0]["metrics"])["fast_commands"]
    columns = [("fast_distance", f"grid distance, |c_xy| > 1 ({fast})", 2), ("fast_falls", "falls at |c_xy| > 1", 1),
               ("slow_distance", f"grid distance, |c_xy| <= 1 ({size - fast})", 2),
               ("slow_falls", "falls at |c_xy| <= 1", 1), *((d.key, d.label, d.decimals) for d in DIAGNOSTICS)]
    lines = ["| method | scenario | n | " + " | ".join(_escape(label) for _, label, _ in columns) + " |",
             "|---|---|---|" + "---|" * len(columns)]
    for (method, scenario), runs in sorted(group(usable).items(), key=lambda kv: (kv[0][1], kv[0][0])):
        rows = [{**fast_and_slow(r["metrics"]), **{d.key: second_half_mean(r["metrics"], d.key) for d in DIAGNOSTICS}}
                for r in runs]
        cells = []
        for key, _, digits in columns:
            v = np.array([row[key] for row in rows])
            v = v[~np.isnan(v)]
            std = v.std(ddof=1) if len(v) > 1 else 0.0
            cells.append("n/a" if not len(v) else f"{v.mean():.{digits}f} +- {std:.{digits}f}"
                         + (f" ({len(v)})" if len(v) < len(rows) else ""))
        lines.append(f"| {method} | {scenario} | {len(runs)} | " + " | ".join(cells) + " |")
    return lines

def trials_table(trials: list[dict]) -> list[str]:
    """One row a trial, by scenario, method and seed: the final grid distance and falls, the grid
    distance at the fast commands, the population distance and what the curriculum trained on
    (second-half means of two diagnostics): the seeds behind each mean."""
    if not trials:
        return []
    shown = [d for d in DIAGNOSTICS if d.key in ("curriculum/cxy_q50", "curriculum/grid_coverage")]
    columns = [("grid distance", lambda m: m.get("grid_mean_distance", math.nan), 3),
               ("grid falls", lambda m: m.get("grid_falls", math.nan), 0),
               ("grid distance, |c_xy| > 1",
                lambda m: fast_and_slow(m)["fast_distance"] if logs_per_command(m) else math.nan, 2),
               ("population distance", lambda m: m.get("population_mean_distance", math.nan), 3),
               *((label, lambda m, key=key: second_half_mean(m, key), digits) for key, label, _, digits in shown)]
    lines = ["| scenario | method | seed | " + " | ".join(_escape(label) for label, _, _ in columns) + " |",
             "|---|---|---|" + "---|" * len(columns)]
    for t in sorted(trials, key=lambda t: (t["scenario"], t["method"], t["seed"])):
        cells = [(value(t["metrics"]), digits) for _, value, digits in columns]
        text = ["n/a" if not math.isfinite(v) else f"{v:.{digits}f}" for v, digits in cells]
        lines.append(f"| {t['scenario']} | {t['method']} | {t['seed']} | " + " | ".join(text) + " |")
    return lines

def spearman(x, y) -> tuple[float, float]:
    """Spearman's rho and its two-sided p-value: exact (over every pairing of the ranks) up to 9
    points, where scipy's t approximation is rough, that approximation above."""
    rx, ry = stats.rankdata(x), stats.rankdata(y)
    rho = float(np.corrcoef(rx, ry)[0, 1])
    if len(rx) > 9:
        return rho, float(stats.spearmanr(x, y).pvalue)
    pairings = np.array(list(itertools.permutations(rx)))
    a, b = pairings - pairings.mean(1, keepdims=True), ry - ry.mean()
    null = a @ b / (np.linalg.norm(a, axis=1) * np.linalg.norm(b))
    return rho, float(np.mean(np.abs(null) >= abs(rho) - 1e-12))

def _rankable(pairs: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The finite pairs, or none where either side is constant among them (nothing to rank). Both
    sides are rounded to 6 decimals first: two second-half means of the same float32 figures differ
    in the 9th (MOEA/D's run coverages 0.2216000016 and 0.2216000020) and must tie, not rank."""
    pairs = [(round(d, 6), round(x, 6)) for d, x in pairs if math.isfinite(d) and math.isfinite(x)]
    return pairs if min(len({d for d, _ in pairs}), len({x for _, x in pairs})) >= 2 else []

def _rank_cell(pairs: list[tuple[float, float]]) -> str:
    """A table cell: rho (p, count) of the rankable pairs, n/a under 4."""
    pairs = _rankable(pairs)
    if len(pairs) < 4:
        return "n/a"
    rho, p = spearman(*zip(*pairs))
    return f"{rho:+.2f} (p = {p:.2g}, {len(pairs)})"

def _within_methods_cell(pairs_by_method: dict) -> str:
    """A table cell: how the seeds of each method rank against each other (Spearman's rho of each
    method's own (distance, diagnostic) pairs, methods of >= 2 trials): their mean, how many
    methods are negative and a two-sided sign test over the methods (each method one independent
    unit, so that two seeds a method cannot pass for twice the evidence)."""
    rhos = []
    for pairs in map(_rankable, pairs_by_method.values()):
        if pairs:  # two or more, both sides varying
            rhos.append(spearman(*zip(*pairs))[0])
    if len(rhos) < 2:
        return "n/a"
    negative, signed = sum(r < 0 for r in rhos), sum(r != 0 for r in rhos)
    p = stats.binomtest(negative, signed).pvalue if signed else 1.0
    return f"{np.mean(rhos):+.2f} ({negative} of {len(rhos)} negative, p = {p:.2g})"

def predictors_table(trials: list[dict]) -> list[str]:
    """What goes with a low grid distance, per scenario and over every trial: Spearman's rank
    correlation of each trial's final grid distance with its curriculum's second-half diagnostics,
    over the trials of every method (ADR's and Random's too: they log the same diagnostics; p treats
    the trials as independent, and the pooled rho mostly ranks the methods), and for the coverage
    also within methods (do a method's seeds that cover more err less?)."""
    rows, measured = [], False
    for scenario in [*sorted({t["scenario"] for t in trials}), "all"]:
        runs = [t for t in trials if scenario == "all" or t["scenario"] == scenario]
        pairs = {key: [(r["metrics"]["grid_mean_distance"], second_half_mean(r["metrics"], key)) for r in runs]
                 for key, *_ in PREDICTORS}
        by_method = defaultdict(list)
        for r, pair in zip(runs, pairs[PREDICTORS[0].key]):
            by_method[(r["method"], r["scenario"])].append(pair)
        cells = [_rank_cell(pairs[PREDICTORS[0].key]), _within_methods_cell(by_method),
                 *(_rank_cell(pairs[key]) for key, *_ in PREDICTORS[1:])]
        measured |= any(cell != "n/a" for cell in cells)
        rows.append(f"| {scenario} | " + " | ".join(cells) + " |")
    if not measured:
        return []
    first = PREDICTORS[0].label
    labels = [f"{first}: rho (p, trials)", f"{first} within methods: mean rho (negative, p)",
              *(f"{p.label}: rho (p, trials)" for p in PREDICTORS[1:])]
    header = " | ".join(map(_escape, labels))
    return [f"| scenario | {header} |", "|---|" + "---|" * len(labels), *rows]

def report(trials: list[dict], title: str) -> str:
    """A markdown report: the summary table and the t-tests on both distances."""
    s = summary(trials)
    shown = [(m.key, m.label) for m in FINAL if any(m.key in v for v in s.values())]
    lines = [f"# {title}", "", f"{len(trials)} trials.", "",
             "| method | scenario | n | " + " | ".join(label for _, label in shown) + " |",
             "|---|---|---|" + "---|" * len(shown)]
    for (method, scenario), metrics in sorted(s.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        n = next(iter(metrics.values()))[2]
        cells = " | ".join(f"{metrics[m][0]:.3f} +- {metrics[m][1]:.3f}" if m in metrics else "-" for m, _ in shown)
        lines.append(f"| {method} | {scenario} | {n} | {cells} |")
    lines += ["", "## Interquartile mean of the grid distance, 95% bootstrap interval (rliable's estimator)", "",
              "| method | scenario | n | IQM | interval (n < 3: the range) |", "|---|---|---|---|---|"]
    for (method, scenario), runs in sorted(group(trials).items(), key=lambda kv: (kv[0][1], kv[0][0])):
        iqm, low, high = iqm_interval(values(runs, "grid_mean_distance"))
        lines.append(f"| {method} | {scenario} | {len(runs)} | {iqm:.3f} | [{low:.3f}, {high:.3f}] |")
    for metric, label, *_ in FINAL[:2]:
        lines += ["", f"## Welch t-tests on the {label} (lower is better)", "",
                  "| scenario | MOL | baseline | n | MOL mean | baseline mean | error reduction | t | p |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in welch_tests(trials, metric):
            base = f"{r['baseline']} (best)" if r["best"] else r["baseline"]
            lines.append(f"| {r['scenario']} | {r['mol']} | {base} | {r['n'][0]} vs {r['n'][1]} | "
                         f"{r['mol_mean']:.3f} | {r['baseline_mean']:.3f} | {r['reduction']:+.0%} | "
                         + (f"{r['t']:.2f} | {r['p']:.3g} |" if math.isfinite(r["p"]) else "n/a | n/a |"))
    table = diagnostics_table(trials)
    if table:
        lines += ["", "## Where the grid error is, and what each curriculum trained on", "",
                  "Grid distance and falls at the fast grid commands (|c_xy| > 1: the 12 diagonal (vx, vy) "
                  "pairs, with every yaw rate; a full-speed single-axis command has |c_xy| = 1 and counts as "
                  "slow) and at the others; the curriculum's diagnostics averaged over each trial's second half "
                  "of generations (grid coverage: the share of the 125 grid commands with a trained command "
                  "within 0.25 in every axis; survivors' age: generations since a command of the population was "
                  "simulated, for Random and ADR their archive's selection, n/a for trials that did not log it). "
                  "Mean +- std over seeds (a count in brackets where fewer seeds logged it).", "", *table]
    table = predictors_table(trials)
    if table:
        lines += ["", "## What goes with a low grid distance", "",
                  "Spearman's rank correlation of the final grid distance with the curriculum's second-half grid "
                  "coverage and trained |c_xy| median (negative: more coverage, or faster trained commands, with "
                  "less grid error; figure `grid_vs_coverage.png`): over the trials of every method (mostly a "
                  "ranking of the methods; p treats the trials as independent, exact up to 9 trials), and for the "
                  "coverage within methods too: each method's seeds ranked against each other, the mean of those "
                  "rhos, how many methods are negative and a sign test over the methods.", "", *table]
    table = trials_table(trials)
    if table:
        lines += ["", "## Per trial", "", "<details><summary>Every finished trial (grid and population distance at the "
                  "end; trained |c_xy| median and grid coverage over the second half of its generations)</summary>",
                  "", *table, "", "</details>"]
    return "\n".join(lines) + "\n"
