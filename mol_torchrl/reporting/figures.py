"""The comparison's figures: bars of each final metric per scenario, the grid distance against
coverage and by planar speed, the performance profiles of the per-command distances, and the
evaluation and reward curves with std bands."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from mol_torchrl.metrics import command_grid
from mol_torchrl.plots import plt
from mol_torchrl.reporting.comparison import logs_per_command, planar_speed, second_half_mean, summary
from mol_torchrl.reporting.metrics import FINAL, PREDICTORS
from mol_torchrl.reporting.statistics import performance_profile_interval
from mol_torchrl.reporting.trials import group, methods_in

# besides the bars of each FINAL metric
FIGURES = ("grid_vs_coverage", "grid_by_speed", "performance_profiles", "eval_curves", "reward_curves")

def figures(trials: list[dict], out: Path) -> list[Path]:
    """Distance, density and falls bars per scenario; grid distance against coverage and against
    the command's speed; the performance profiles of the per-command grid distances; grid distance
    against simulations (the evaluations during training) and reward curves, mean +- std over seeds.
    Each call first removes the figures an earlier one drew: a figure with nothing to draw is then
    absent, never stale (compare.py embeds what is there)."""
    out.mkdir(parents=True, exist_ok=True)
    path = {name: out / f"{name}.png" for name in (*(m.key for m in FINAL), *FIGURES)}  # each name once
    for old in path.values():
        old.unlink(missing_ok=True)
    s, groups = summary(trials), group(trials)
    methods = methods_in(trials)
    scenarios = sorted({k[1] for k in s})
    paths = []
    for metric, label, *_ in FINAL:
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
                  _speed_profiles(trials, methods, scenarios, path["grid_by_speed"]),
                  _performance_profiles(trials, methods, scenarios, path["performance_profiles"])):
        if drawn is not None:
            paths.append(drawn)
    for name, ylabel in (("eval_curves", "grid mean distance"), ("reward_curves", "mean reward per step")):
        fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 3.2), dpi=120, squeeze=False)
        drew = False
        for ax, scenario in zip(axes[0], scenarios):
            for method in methods:
                runs = groups.get((method, scenario), [])
                curve = eval_curve_band(runs) if name == "eval_curves" else _reward_curves(runs)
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

def eval_curve_band(runs: list[dict]):
    """The runs' evaluation curves (grid distance during training) as (simulations, mean, std over
    runs), cut to the shortest; None unless every run has one."""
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
        x, y = second_half_mean(t["metrics"], PREDICTORS[0].key), t["metrics"]["grid_mean_distance"]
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
    if not runs or not all(logs_per_command(r["metrics"]) for r in runs):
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

def _performance_profiles(trials: list[dict], methods: list[str], scenarios: list[str], path: Path,
                          resamples: int = 2_000) -> Path | None:
    """rliable's performance profile over the final grid's per-command distances (draw 0): for each
    tau, the fraction of the grid's commands a method tracks within distance tau (higher is better),
    averaged over its runs, with a 95% bootstrap band over runs; a panel per scenario, and standing
    still's profile (its distance is |c|). No figure when no cell has every run's per-command results."""
    groups = group(trials)
    still = np.linalg.norm(command_grid().numpy(), axis=1)
    logged = [t["metrics"]["grid_distance_per_command"] for t in trials if logs_per_command(t["metrics"])]
    top = max([still.max(), *(max(d) for d in logged)])  # a policy that runs the wrong way may exceed |c|
    thresholds = np.linspace(0.0, math.ceil(top * 10) / 10, 91)
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 3.2), dpi=120, squeeze=False,
                             sharey=True)
    drew = False
    for ax, scenario in zip(axes[0], scenarios):
        for i, method in enumerate(methods):
            runs = groups.get((method, scenario), [])
            if not runs or not all(logs_per_command(r["metrics"]) for r in runs):
                continue
            distances = [r["metrics"]["grid_distance_per_command"] for r in runs]
            point, low, high = performance_profile_interval(distances, thresholds, resamples=resamples)
            ax.plot(thresholds, point, lw=1.2, color=f"C{i % 10}", label=f"{method} ({len(runs)})")
            if len(runs) > 1:
                ax.fill_between(thresholds, low, high, color=f"C{i % 10}", alpha=0.12)
            drew = True
        ax.plot(thresholds, [float((still <= tau).mean()) for tau in thresholds], "k--", lw=0.8,
                label="standing still")
        ax.set_title(scenario)
        ax.set_xlabel("distance tau")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    axes[0][0].set_ylabel("fraction of grid commands within tau")
    fig.tight_layout()
    if drew:
        fig.savefig(path)
    plt.close(fig)
    return path if drew else None
