"""The paper's comparison, aggregated: per method and scenario mean +- std, Welch t-tests of each
MOL method against each baseline and against the best baseline, relative error reductions, a
markdown report and figures (distance bars, grid distance against simulations with std bands).

A method is a label: ``nsga2``, ``moead``, ``adr``, ``random``, or a variant of one of them
(``nsga2:P-08-S-10``, ``nsga2+magnitude``): a label counts as MOL when its algorithm (the part
before ``:`` or ``+``) is NSGA-II or MOEA/D, as a baseline when it is ADR or Random.
"""

from __future__ import annotations

import itertools
import math
import re
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy import stats

from mol_torchrl.metrics import command_grid
from mol_torchrl.plots import plt

MOL = ("nsga2", "moead")
BASELINES = ("random", "adr")
METRICS = (("grid_mean_distance", "grid distance"), ("population_mean_distance", "population distance"),
           ("quadrant_density", "quadrant density"), ("grid_falls", "grid falls (of 125)"))
LOWER_IS_BETTER = ("grid_mean_distance", "population_mean_distance", "grid_falls")
# the curriculum's diagnostics (mol_torchrl/diagnostics.py), averaged over each trial's second half
# of generations, when the population has settled
# (key, label, decimals)
DIAGNOSTICS = (("curriculum/cxy_q50", "trained |c_xy| median", 2), ("curriculum/cxy_q90", "trained |c_xy| q90", 2),
               ("curriculum/grid_coverage", "grid coverage", 3), ("curriculum/survivor_age_mean", "survivors' age", 1))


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


def summary(trials: list[dict]) -> dict[tuple[str, str], dict[str, tuple[float, float, int]]]:
    """(method, scenario) -> metric -> (mean, std (ddof 1), n)."""
    out = {}
    for key, runs in group(trials).items():
        out[key] = {}
        for metric, _ in METRICS:
            if not all(metric in r["metrics"] for r in runs):
                continue
            v = values(runs, metric)
            out[key][metric] = (float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0, len(v))
    return out


def welch(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Welch's t-test (t, p), NaN where it is undefined (one run, or no spread on either side)."""
    if len(x) > 1 and len(y) > 1 and (x.std() > 0 or y.std() > 0):
        t, p = stats.ttest_ind(x, y, equal_var=False)
        return float(t), float(p)
    return math.nan, math.nan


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


def _logs_per_command(metrics: dict) -> bool:
    """Whether a trial logged its distance and fall at each of the 125 grid commands."""
    size = len(command_grid())
    return all(len(metrics.get(key, ())) == size for key in ("grid_distance_per_command", "grid_fell_per_command"))


def _logs_no_age(run: dict) -> bool:
    """A trial whose survivors' age is 0 at every generation did not measure it: code before
    2026-12-14 (diagnostics.py) logged 0 for populations without an ``age`` key (MOEA/D's kept
    solutions, Random's and ADR's archive selections), where any population that keeps a command
    for a generation has a positive age."""
    curve = run["metrics"].get("curriculum_curve") or []
    return not any(row.get("curriculum/survivor_age_max", 0.0) for row in curve)


def diagnostics_table(trials: list[dict]) -> list[str]:
    """Per method and scenario: the grid error at fast and slow commands, and what the curriculum
    trained on (second-half means of the diagnostics), each a mean +- std over the seeds that
    logged it (n/a where none did)."""
    size = len(command_grid())
    usable = [t for t in trials if _logs_per_command(t["metrics"])]
    if not usable:
        return []
    fast = fast_and_slow(usable[0]["metrics"])["fast_commands"]
    columns = [("fast_distance", f"grid distance, |c_xy| > 1 ({fast})", 2), ("fast_falls", "falls at |c_xy| > 1", 1),
               ("slow_distance", f"grid distance, |c_xy| <= 1 ({size - fast})", 2),
               ("slow_falls", "falls at |c_xy| <= 1", 1), *DIAGNOSTICS]
    lines = ["| method | scenario | n | " + " | ".join(_escape(label) for _, label, _ in columns) + " |",
             "|---|---|---|" + "---|" * len(columns)]
    for (method, scenario), runs in sorted(group(usable).items(), key=lambda kv: (kv[0][1], kv[0][0])):
        rows = [{**fast_and_slow(r["metrics"]), **{k: second_half_mean(r["metrics"], k) for k, _, _ in DIAGNOSTICS}}
                for r in runs]
        for run, row in zip(runs, rows):
            if _logs_no_age(run):
                row["curriculum/survivor_age_mean"] = math.nan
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
    shown = [d for d in DIAGNOSTICS if d[0] in ("curriculum/cxy_q50", "curriculum/grid_coverage")]
    columns = [("grid distance", lambda m: m.get("grid_mean_distance", math.nan), 3),
               ("grid falls", lambda m: m.get("grid_falls", math.nan), 0),
               ("grid distance, |c_xy| > 1",
                lambda m: fast_and_slow(m)["fast_distance"] if _logs_per_command(m) else math.nan, 2),
               ("population distance", lambda m: m.get("population_mean_distance", math.nan), 3),
               *((label, lambda m, key=key: second_half_mean(m, key), digits) for key, label, digits in shown)]
    lines = ["| scenario | method | seed | " + " | ".join(_escape(label) for label, _, _ in columns) + " |",
             "|---|---|---|" + "---|" * len(columns)]
    for t in sorted(trials, key=lambda t: (t["scenario"], t["method"], t["seed"])):
        cells = [(value(t["metrics"]), digits) for _, value, digits in columns]
        text = ["n/a" if not math.isfinite(v) else f"{v:.{digits}f}" for v, digits in cells]
        lines.append(f"| {t['scenario']} | {t['method']} | {t['seed']} | " + " | ".join(text) + " |")
    return lines


PREDICTORS = (("curriculum/grid_coverage", "grid coverage"), ("curriculum/cxy_q50", "trained |c_xy| median"))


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
                 for key, _ in PREDICTORS}
        by_method = defaultdict(list)
        for r, pair in zip(runs, pairs[PREDICTORS[0][0]]):
            by_method[(r["method"], r["scenario"])].append(pair)
        cells = [_rank_cell(pairs[PREDICTORS[0][0]]), _within_methods_cell(by_method),
                 *(_rank_cell(pairs[key]) for key, _ in PREDICTORS[1:])]
        measured |= any(cell != "n/a" for cell in cells)
        rows.append(f"| {scenario} | " + " | ".join(cells) + " |")
    if not measured:
        return []
    labels = [f"{PREDICTORS[0][1]}: rho (p, trials)", f"{PREDICTORS[0][1]} within methods: mean rho (negative, p)",
              *(f"{label}: rho (p, trials)" for _, label in PREDICTORS[1:])]
    header = " | ".join(map(_escape, labels))
    return [f"| scenario | {header} |", "|---|" + "---|" * len(labels), *rows]


def report(trials: list[dict], title: str) -> str:
    """A markdown report: the summary table and the t-tests on both distances."""
    s = summary(trials)
    shown = [(m, label) for m, label in METRICS if any(m in v for v in s.values())]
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
    for metric, label in METRICS[:2]:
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


def methods_in(trials: list[dict]) -> list[str]:
    """The methods present, MOL first (the paper's order), then baselines, variants after their algorithm."""
    present = sorted({t["method"] for t in trials})
    order = {name: i for i, name in enumerate((*MOL, *BASELINES))}
    return sorted(present, key=lambda m: (order.get(algorithm(m), len(order)), m != algorithm(m), m))


FIGURES = ("grid_vs_coverage", "grid_by_speed", "eval_curves", "reward_curves")  # besides METRICS' bars


def figures(trials: list[dict], out: Path) -> list[Path]:
    """Distance, density and falls bars per scenario; grid distance against coverage and against
    the command's speed; grid distance against simulations (the evaluations during training) and
    reward curves, mean +- std over seeds. Each call first removes the figures an earlier one drew:
    a figure with nothing to draw is then absent, never stale (compare.py embeds what is there)."""
    out.mkdir(parents=True, exist_ok=True)
    path = {name: out / f"{name}.png" for name in (*(m for m, _ in METRICS), *FIGURES)}  # each name once
    for old in path.values():
        old.unlink(missing_ok=True)
    s, groups = summary(trials), group(trials)
    methods = methods_in(trials)
    scenarios = sorted({k[1] for k in s})
    paths = []
    for metric, label in METRICS:
        if not any(metric in v for v in s.values()):
            continue
        fig, ax = plt.subplots(figsize=(7, 3.5), dpi=120)
        width = 0.8 / max(len(methods), 1)
        for i, method in enumerate(methods):
            cell = [s.get((method, sc), {}).get(metric, (np.nan, 0.0, 0)) for sc in scenarios]
            ax.bar(np.arange(len(scenarios)) + i * width, [c[0] for c in cell], width, yerr=[c[1] for c in cell],
                   capsize=3, label=method)
        ax.set_xticks(np.arange(len(scenarios)) + width * (len(methods) - 1) / 2, scenarios)
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        fig.savefig(path[metric])
        plt.close(fig)
        paths.append(path[metric])
    for drawn in (_coverage_scatter(trials, methods, scenarios, path["grid_vs_coverage"]),
                  _speed_profiles(trials, methods, scenarios, path["grid_by_speed"])):
        if drawn is not None:
            paths.append(drawn)
    for name, ylabel in (("eval_curves", "grid mean distance"), ("reward_curves", "mean reward per step")):
        fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 3.2), dpi=120, squeeze=False)
        drew = False
        for ax, scenario in zip(axes[0], scenarios):
            for method in methods:
                runs = groups.get((method, scenario), [])
                curve = _eval_curves(runs) if name == "eval_curves" else _reward_curves(runs)
                if curve is None:
                    continue
                x, mean, std = curve
                ax.plot(x, mean, label=f"{method} ({len(runs)})", lw=1.2)
                ax.fill_between(x, mean - std, mean + std, alpha=0.15)
                drew = True
            ax.set_title(scenario)
            ax.set_xlabel("simulations")
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel(ylabel)
        axes[0][0].legend(fontsize=7)
        fig.tight_layout()
        if drew:
            fig.savefig(path[name])
            paths.append(path[name])
        plt.close(fig)
    return paths


def _eval_curves(runs: list[dict]):
    curves = [r["metrics"].get("eval_curve") for r in runs]
    if not runs or not all(curves):
        return None
    length = min(len(c) for c in curves)
    x = np.array([p["simulations"] for p in curves[0][:length]])
    y = np.array([[p["grid_distance"] for p in c[:length]] for c in curves])
    return x, y.mean(0), y.std(0)


def _reward_curves(runs: list[dict]):
    if not runs:
        return None
    length = min(len(r["metrics"]["mean_reward_curve"]) for r in runs)
    y = np.array([r["metrics"]["mean_reward_curve"][:length] for r in runs])
    per_rollout = runs[0]["metrics"]["simulations"] / max(len(runs[0]["metrics"]["mean_reward_curve"]), 1)
    return np.arange(1, length + 1) * per_rollout, y.mean(0), y.std(0)


def coverage_points(trials: list[dict]) -> dict[tuple[str, str], list[tuple[float, float]]]:
    """(method, scenario) -> each trial's (second-half grid coverage, final grid distance), finite only."""
    out = defaultdict(list)
    for t in trials:
        x, y = second_half_mean(t["metrics"], PREDICTORS[0][0]), t["metrics"]["grid_mean_distance"]
        if math.isfinite(x) and math.isfinite(y):
            out[(t["method"], t["scenario"])].append((x, y))
    return dict(out)


def _coverage_scatter(trials: list[dict], methods: list[str], scenarios: list[str], path: Path) -> Path | None:
    """The predictors table's picture: each trial's grid distance against its grid coverage, a
    panel per scenario, a colour per method."""
    points = coverage_points(trials)
    if not points:
        return None
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 3.2), dpi=120, squeeze=False,
                             sharex=True, sharey=True)
    for ax, scenario in zip(axes[0], scenarios):
        for i, method in enumerate(methods):
            if (method, scenario) in points:
                ax.scatter(*zip(*points[(method, scenario)]), s=18, color=f"C{i % 10}", label=method)
        ax.set_title(scenario)
        ax.set_xlabel("grid coverage, 2nd half")
        ax.grid(alpha=0.3)
        if ax.collections:
            ax.legend(fontsize=6)
    axes[0][0].set_ylabel("grid mean distance")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def speed_profile(runs: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Where on the grid a method errs: the 125 grid commands grouped by their planar speed
    ``|c_xy|`` (6 values on the 5x5x5 grid), each group's mean grid distance, then its mean and std
    (ddof 0, as the evaluation curves' bands) over the runs; None unless every run logged its
    per-command distances."""
    if not runs or not all(_logs_per_command(r["metrics"]) for r in runs):
        return None
    speed = planar_speed()
    levels = np.unique(speed)
    per_run = np.array([[np.mean(np.asarray(r["metrics"]["grid_distance_per_command"])[speed == v]) for v in levels]
                        for r in runs])
    return levels, per_run.mean(0), per_run.std(0)


def _speed_profiles(trials: list[dict], methods: list[str], scenarios: list[str], path: Path) -> Path | None:
    """The diagnostics table's fast/slow split at each of the 6 |c_xy| values: grid distance against
    the command's |c_xy|, a panel per scenario, a line per method, and standing still's distance
    (the commands' mean |c|). No figure when no trial logged per command."""
    groups = group(trials)
    speed, grid = planar_speed(), command_grid().numpy()
    levels = np.unique(speed)
    still = [np.linalg.norm(grid[speed == v], axis=1).mean() for v in levels]
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 3.2), dpi=120, squeeze=False,
                             sharey=True)
    drew = False
    for ax, scenario in zip(axes[0], scenarios):
        for i, method in enumerate(methods):
            runs = groups.get((method, scenario), [])
            profile = speed_profile(runs)
            if profile is None:
                continue
            x, mean, std = profile
            ax.plot(x, mean, "o-", ms=3, lw=1.2, color=f"C{i % 10}", label=f"{method} ({len(runs)})")
            ax.fill_between(x, mean - std, mean + std, color=f"C{i % 10}", alpha=0.12)
            drew = True
        ax.plot(levels, still, "k--", lw=0.8, label="standing still")
        ax.set_title(scenario)
        ax.set_xlabel("|c_xy| of the grid command")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    axes[0][0].set_ylabel("grid distance")
    fig.tight_layout()
    if drew:
        fig.savefig(path)
    plt.close(fig)
    return path if drew else None
