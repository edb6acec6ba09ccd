"""The comparison's statistics, each written once over plain arrays: Welch's test and interval, the
Holm-Bonferroni correction, percentile bootstrap intervals, and rliable's few-run aggregates
(Agarwal et al. 2021, "Deep Reinforcement Learning at the Edge of the Statistical Precipice": the
interquartile mean and the probability of improvement with stratified bootstrap intervals, and
performance profiles). The ``rliable`` package ships as an sdist that pulls ``arch`` and
``seaborn``; its estimators are short, so they are written here and tested against hand
computations (tests/test_statistics.py).

Scores here are distances: **lower is better**. A task is a scenario; a run is a trial (a seed).

Examples:
    >>> holm([0.01, 0.04, 0.03])
    [0.03, 0.06, 0.06]
    >>> probability_of_improvement({"run": [1.0, 2.0]}, {"run": [1.5, 3.0]})
    0.75
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy import stats

RESAMPLES = 10_000


def welch(x: Sequence[float], y: Sequence[float]) -> tuple[float, float]:
    """Welch's two-sided t-test (t, p); NaN where it is undefined (one run, or no spread on either side)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) > 1 and len(y) > 1 and (x.std() > 0 or y.std() > 0):
        t, p = stats.ttest_ind(x, y, equal_var=False)
        return float(t), float(p)
    return math.nan, math.nan


def welch_interval(x: Sequence[float], y: Sequence[float], confidence: float = 0.95) -> tuple[float, float, float]:
    """mean(x) - mean(y) with its Welch-Satterthwaite interval (NaN bounds where undefined)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    diff = float(x.mean() - y.mean())
    if len(x) < 2 or len(y) < 2:
        return diff, math.nan, math.nan
    vx, vy = x.var(ddof=1) / len(x), y.var(ddof=1) / len(y)
    if vx + vy == 0:
        return diff, diff, diff
    df = (vx + vy) ** 2 / (vx**2 / (len(x) - 1) + vy**2 / (len(y) - 1))
    half = float(stats.t.ppf(0.5 + confidence / 2, df) * math.sqrt(vx + vy))
    return diff, diff - half, diff + half


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm-Bonferroni adjusted p-values, in the order given: the k-th smallest of m is multiplied by
    (m - k + 1), made monotone, capped at 1. A NaN (an undefined test) counts in m, sorts last, and
    stays NaN."""
    p = np.asarray(pvalues, dtype=float)
    m = len(p)
    order = sorted(range(m), key=lambda i: (math.isnan(p[i]), p[i]))
    adjusted, running = [math.nan] * m, 0.0
    for rank, i in enumerate(order):
        if math.isnan(p[i]):
            continue
        running = max(running, min(1.0, (m - rank) * p[i]))
        adjusted[i] = round(float(running), 12)  # (m - rank) * p in floating point: 3 * 0.01 is 0.030000000000000002
    return adjusted


def iqm(x) -> float:
    """The interquartile mean: the mean of the middle 50% of the values (rliable's, scipy's trim_mean 0.25)."""
    return float(stats.trim_mean(np.asarray(x, dtype=float).reshape(-1), 0.25))


def bootstrap_interval(x: Sequence[float], statistic: Callable[[np.ndarray], float] = np.mean,
                       confidence: float = 0.95, resamples: int = RESAMPLES, seed: int = 0
                       ) -> tuple[float, float, float]:
    """``statistic`` of ``x`` and its percentile bootstrap interval (runs drawn with replacement)."""
    x = np.asarray(x, dtype=float)
    point = float(statistic(x))
    if len(x) < 2:
        return point, math.nan, math.nan
    rng = np.random.default_rng(seed)
    draws = [statistic(x[rng.integers(0, len(x), len(x))]) for _ in range(resamples)]
    low, high = np.quantile(draws, [0.5 - confidence / 2, 0.5 + confidence / 2])
    return point, float(low), float(high)


def _stratified(scores: Mapping[str, Sequence[float]], rng) -> dict[str, np.ndarray]:
    """One stratified bootstrap draw: each task's runs drawn with replacement, tasks apart."""
    out = {}
    for task, values in scores.items():
        values = np.asarray(values, dtype=float)
        out[task] = values[rng.integers(0, len(values), len(values))]
    return out


def stratified_iqm(scores: Mapping[str, Sequence[float]], confidence: float = 0.95, resamples: int = RESAMPLES,
                   seed: int = 0) -> tuple[float, float, float]:
    """The IQM over every (task, run) score, with rliable's stratified bootstrap interval."""
    pooled = lambda s: iqm(np.concatenate([np.asarray(v, dtype=float) for v in s.values()]))  # noqa: E731
    rng = np.random.default_rng(seed)
    draws = [pooled(_stratified(scores, rng)) for _ in range(resamples)]
    low, high = np.quantile(draws, [0.5 - confidence / 2, 0.5 + confidence / 2])
    return pooled(scores), float(low), float(high)


def probability_of_improvement(x: Mapping[str, Sequence[float]], y: Mapping[str, Sequence[float]]) -> float:
    """P(X < Y) averaged over the tasks both have: for a task, the share of (x run, y run) pairs in
    which x's distance is lower (ties count half): the Mann-Whitney U statistic over n m."""
    tasks = sorted(set(x) & set(y))
    if not tasks:
        raise ValueError("probability_of_improvement: the two methods share no task.")
    per_task = []
    for task in tasks:
        a, b = np.asarray(x[task], dtype=float)[:, None], np.asarray(y[task], dtype=float)[None, :]
        per_task.append(float(((a < b) + 0.5 * (a == b)).mean()))
    return float(np.mean(per_task))


def probability_of_improvement_interval(x: Mapping[str, Sequence[float]], y: Mapping[str, Sequence[float]],
                                        confidence: float = 0.95, resamples: int = RESAMPLES, seed: int = 0
                                        ) -> tuple[float, float, float]:
    """:func:`probability_of_improvement` with a stratified bootstrap interval (each method's runs
    drawn with replacement within each task)."""
    rng = np.random.default_rng(seed)
    draws = [probability_of_improvement(_stratified(x, rng), _stratified(y, rng)) for _ in range(resamples)]
    low, high = np.quantile(draws, [0.5 - confidence / 2, 0.5 + confidence / 2])
    return probability_of_improvement(x, y), float(low), float(high)


def performance_profile(distances, thresholds: Sequence[float]) -> np.ndarray:
    """For each threshold tau, the fraction of ``distances`` (every command of every run) at or
    below tau: the lower-is-better form of rliable's performance profile."""
    d = np.asarray(distances, dtype=float).reshape(-1)
    return np.array([float((d <= tau).mean()) for tau in thresholds])


def performance_profile_interval(runs, thresholds: Sequence[float], confidence: float = 0.95,
                                 resamples: int = RESAMPLES, seed: int = 0
                                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`performance_profile` of ``runs`` (a row of per-command distances per run, the same
    commands in each) with rliable's percentile bootstrap band: the runs drawn with replacement,
    the commands of a drawn run kept together (they share its policy). NaN bands for one run."""
    d = np.asarray(runs, dtype=float)
    if d.ndim != 2 or not d.size:
        raise ValueError(f"performance_profile_interval: runs of shape {d.shape}; expected (runs, commands).")
    tau = np.asarray(thresholds, dtype=float)
    per_run = (d[:, :, None] <= tau[None, None, :]).mean(1)  # (runs, thresholds)
    point = per_run.mean(0)
    if len(d) < 2:
        return point, np.full_like(point, math.nan), np.full_like(point, math.nan)
    draws = per_run[np.random.default_rng(seed).integers(0, len(d), (resamples, len(d)))].mean(1)
    low, high = np.quantile(draws, [0.5 - confidence / 2, 0.5 + confidence / 2], axis=0)
    return point, low, high
