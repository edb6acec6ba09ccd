"""The paper's comparison, aggregated: per method and scenario mean +- std, Welch t-tests of each
MOL variant against each baseline, relative error reductions, a markdown report and figures."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy import stats

from mol_torchrl.plots import plt

MOL = ("nsga2", "moead")
BASELINES = ("random", "adr")
METRICS = (("grid_mean_distance", "grid distance"), ("population_mean_distance", "population distance"),
           ("quadrant_density", "quadrant density"))


def group(trials: list[dict]) -> dict[tuple[str, str], list[dict]]:
    """Trials by (method, scenario); each trial is {"method", "scenario", "seed", "metrics"}."""
    out = defaultdict(list)
    for t in trials:
        out[(t["method"], t["scenario"])].append(t)
    for runs in out.values():
        runs.sort(key=lambda t: t["seed"])
    return dict(out)


def summary(trials: list[dict]) -> dict[tuple[str, str], dict[str, tuple[float, float, int]]]:
    """(method, scenario) -> metric -> (mean, std (ddof 1), n)."""
    out = {}
    for key, runs in group(trials).items():
        out[key] = {}
        for metric, _ in METRICS:
            values = np.array([r["metrics"][metric] for r in runs], dtype=float)
            std = float(values.std(ddof=1)) if len(values) > 1 else 0.0
            out[key][metric] = (float(values.mean()), std, len(values))
    return out


def welch_tests(trials: list[dict], metric: str = "grid_mean_distance") -> list[dict]:
    """Each MOL variant against each baseline, per scenario: Welch's t-test on ``metric`` and the
    relative error reduction (baseline mean - MOL mean) / baseline mean, as the paper reports."""
    groups, rows = group(trials), []
    scenarios = sorted({s for _, s in groups})
    for scenario in scenarios:
        for mol in MOL:
            for base in BASELINES:
                a, b = groups.get((mol, scenario)), groups.get((base, scenario))
                if not a or not b:
                    continue
                x = np.array([r["metrics"][metric] for r in a])
                y = np.array([r["metrics"][metric] for r in b])
                if len(x) > 1 and len(y) > 1 and (x.std() > 0 or y.std() > 0):
                    t, p = stats.ttest_ind(x, y, equal_var=False)
                else:
                    t, p = math.nan, math.nan
                rows.append({"scenario": scenario, "mol": mol, "baseline": base, "metric": metric,
                             "mol_mean": float(x.mean()), "baseline_mean": float(y.mean()),
                             "reduction": float((y.mean() - x.mean()) / y.mean()), "t": float(t), "p": float(p)})
    return rows


def report(trials: list[dict], title: str) -> str:
    """A markdown report: the summary table and the t-tests on both distances."""
    s = summary(trials)
    lines = [f"# {title}", "", f"{len(trials)} trials.", "",
             "| method | scenario | n | " + " | ".join(label for _, label in METRICS) + " |",
             "|---|---|---|" + "---|" * len(METRICS)]
    for (method, scenario), metrics in sorted(s.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        n = next(iter(metrics.values()))[2]
        cells = " | ".join(f"{m:.3f} +- {sd:.3f}" for m, sd, _ in metrics.values())
        lines.append(f"| {method} | {scenario} | {n} | {cells} |")
    for metric, label in METRICS[:2]:
        lines += ["", f"## Welch t-tests on the {label} (lower is better)", "",
                  "| scenario | MOL | baseline | MOL mean | baseline mean | error reduction | t | p |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in welch_tests(trials, metric):
            lines.append(f"| {r['scenario']} | {r['mol']} | {r['baseline']} | {r['mol_mean']:.3f} | "
                         f"{r['baseline_mean']:.3f} | {r['reduction']:+.0%} | {r['t']:.2f} | {r['p']:.3g} |")
    return "\n".join(lines) + "\n"


def figures(trials: list[dict], out: Path) -> list[Path]:
    """The paper's figures: distance bars (grid and population), density bars, reward curves with std bands."""
    out.mkdir(parents=True, exist_ok=True)
    s, groups = summary(trials), group(trials)
    methods = [m for m in (*MOL, *BASELINES) if any(k[0] == m for k in s)]
    scenarios = sorted({k[1] for k in s})
    paths = []
    for metric, label in METRICS:
        fig, ax = plt.subplots(figsize=(7, 3.5), dpi=120)
        width = 0.8 / max(len(methods), 1)
        for i, method in enumerate(methods):
            means = [s.get((method, sc), {}).get(metric, (np.nan, 0, 0))[0] for sc in scenarios]
            stds = [s.get((method, sc), {}).get(metric, (0, 0, 0))[1] for sc in scenarios]
            ax.bar(np.arange(len(scenarios)) + i * width, means, width, yerr=stds, capsize=3, label=method)
        ax.set_xticks(np.arange(len(scenarios)) + width * (len(methods) - 1) / 2, scenarios)
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        path = out / f"{metric}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 3.2), dpi=120, squeeze=False)
    for ax, scenario in zip(axes[0], scenarios):
        for method in methods:
            runs = groups.get((method, scenario))
            if not runs:
                continue
            length = min(len(r["metrics"]["mean_reward_curve"]) for r in runs)
            curves = np.array([r["metrics"]["mean_reward_curve"][:length] for r in runs])
            mean, std = curves.mean(0), curves.std(0)
            x = np.arange(1, length + 1)
            ax.plot(x, mean, label=method, lw=1.2)
            ax.fill_between(x, mean - std, mean + std, alpha=0.2)
        ax.set_title(scenario)
        ax.set_xlabel("rollout")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("mean reward per step")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    path = out / "reward_curves.png"
    fig.savefig(path)
    plt.close(fig)
    return [*paths, path]
