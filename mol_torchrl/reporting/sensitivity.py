"""The budget sensitivity of ``benchmarks/protocol.md`` (exploratory, no test declared): trials of
the declared family resumed from their final checkpoints to a longer budget, each in a copy of its
directory. A pair is one seed's trial at both budgets (the family's, and its extension); the
report puts the primary metric at each budget side by side, per method and scenario, with the
difference between the two methods at each budget: does the ranking hold when training goes on?

Examples:
    >>> CELLS[:3], len(CELLS)
    ([('random', 'run', 0), ('nsga2', 'run', 0), ('random', 'run', 1)], 12)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mol_torchrl.plots import plt
from mol_torchrl.reporting.family import PRIMARY
from mol_torchrl.reporting.figures import eval_curve_band
from mol_torchrl.reporting.pooling import cell_provenance, check_poolable
from mol_torchrl.reporting.statistics import welch_interval
from mol_torchrl.reporting.trials import group, methods_in

METHODS = ("random", "nsga2")
SCENARIOS = ("run", "limited")  # run first: the protocol keeps the run half if compute runs short
SEEDS = (0, 1, 2)
TOTAL = 45_000  # the paper's simulations per trial
# the protocol's order: a scenario's seeds one by one, both methods at each (a partial queue stays balanced)
CELLS = [(method, scenario, seed) for scenario in SCENARIOS for seed in SEEDS for method in METHODS]

Pair = tuple[dict, dict]  # (the family's trial, its extension), each {"method", "scenario", "seed", "metrics"}


def _mean_std(x: np.ndarray) -> str:
    return f"{x.mean():.3f} +- {x.std(ddof=1):.3f}" if len(x) > 1 else (f"{x[0]:.3f}" if len(x) else "n/a")


def sensitivity_rows(pairs: list[Pair]) -> list[str]:
    """Per method and scenario: n, the primary metric at the short and the long budget (mean +-
    std over seeds), the change per seed (long - short), and the commits and hosts of the
    extensions (every process that trained them); a cell whose extensions come from different
    commits is refused, as the family's are."""
    short, long = group([s for s, _ in pairs]), group([x for _, x in pairs])
    check_poolable(long)
    rows = ["| method | scenario | n | at the family's budget | extended | change per seed (extended - family) | "
            "extensions' commits | hosts: seeds |", "|---|---|---|---|---|---|---|---|"]
    for method in methods_in([s for s, _ in pairs]):
        for scenario in SCENARIOS:
            a = np.array([r["metrics"][PRIMARY] for r in short.get((method, scenario), [])])
            b = np.array([r["metrics"][PRIMARY] for r in long.get((method, scenario), [])])
            if len(a):
                info = cell_provenance(long[(method, scenario)])
                hosts = "; ".join(f"{h}: {','.join(map(str, s))}" for h, s in info["seeds_by_host"].items())
                rows.append(f"| {method} | {scenario} | {len(a)} | {_mean_std(a)} | {_mean_std(b)} | "
                            f"{_mean_std(b - a)} | {', '.join(c[:7] for c in info['commits'])} | {hosts} |")
    return rows


def ranking_rows(pairs: list[Pair]) -> list[str]:
    """Per scenario, nsga2 - random at each budget: the difference of means with its Welch 95%
    interval (descriptive: n = 3 a side, nothing is tested)."""
    rows = ["| scenario | budget | nsga2 - random (Welch 95% interval) | lower |", "|---|---|---|---|"]
    for scenario in SCENARIOS:
        for label, side in (("family's", 0), ("extended", 1)):
            cells = group([p[side] for p in pairs])
            x, y = ([r["metrics"][PRIMARY] for r in cells.get((m, scenario), [])] for m in ("nsga2", "random"))
            if not x or not y:
                continue
            simulations = {r["metrics"]["simulations"] for m in ("nsga2", "random") for r in cells[(m, scenario)]}
            diff, low, high = welch_interval(x, y)
            interval = f"[{low:+.3f}, {high:+.3f}]" if np.isfinite(low) else "n/a"
            rows.append(f"| {scenario} | {label} ({' / '.join(f'{s:,}' for s in sorted(simulations))}) | "
                        f"{diff:+.3f} {interval} | {'nsga2' if diff < 0 else 'random' if diff > 0 else 'level'} |")
    return rows if len(rows) > 2 else []


def sensitivity_report(pairs: list[Pair], waiting: list[str], failed: list[str], lost: list[str] = (),
                       total: int = TOTAL) -> str:
    """The markdown report: the pairs' table, the ranking at each budget, and what is missing."""
    lines = ["Exploratory (benchmarks/protocol.md, \"Budget sensitivity\"): family trials resumed from their final "
             f"checkpoints to {total:,} simulations in a copy of their directories (`--resume --total-simulations "
             f"{total}`), by the frozen commit; primary metric `{PRIMARY}`, lower is better. n = 3 a cell at most: "
             "descriptive, no test.", ""]
    if waiting or failed or lost:
        lines += [f"**Partial: {len(pairs)} of {len(CELLS)} extensions finished.**" +
                  (f" Waiting: {', '.join(waiting)}." if waiting else "") +
                  (f" Failed three times (missing): {', '.join(failed)}." if failed else "") +
                  (f" No checkpoint to resume (neither on this machine nor archived; missing): {', '.join(lost)}."
                   if lost else ""), ""]
    if pairs:
        lines += [*sensitivity_rows(pairs), "", *ranking_rows(pairs), "",
                  "The figure: the extensions' evaluation curves (the training-time grid evaluation, mean +- std "
                  "over seeds; the family's budget dotted), each method's final primary metric marked at both "
                  "budgets (circle: the family's trial, square: its extension).", ""]
    return "\n".join(lines)


def sensitivity_figure(pairs: list[Pair], path: Path) -> Path | None:
    """The extended trials' evaluation curves (grid distance during training, mean +- std over
    seeds), a panel per scenario, a dotted line at the family's budget and each method's final
    primary metric at both budgets marked (circle: the family's, square: extended)."""
    if not pairs:
        path.unlink(missing_ok=True)
        return None
    long, short = group([x for _, x in pairs]), group([s for s, _ in pairs])
    scenarios = [sc for sc in SCENARIOS if any(k[1] == sc for k in long)]
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4.5 * len(scenarios), 3.2), dpi=120, squeeze=False,
                             sharey=True)
    for ax, scenario in zip(axes[0], scenarios):
        for i, method in enumerate(methods_in([x for _, x in pairs])):
            runs = long.get((method, scenario), [])
            if not runs:
                continue
            x, mean, std = eval_curve_band(runs)
            ax.plot(x, mean, lw=1.2, color=f"C{i}", label=f"{method} ({len(runs)})")
            ax.fill_between(x, mean - std, mean + std, color=f"C{i}", alpha=0.15)
            for marker, cell in (("o", short.get((method, scenario), [])), ("s", runs)):
                at = np.mean([r["metrics"]["simulations"] for r in cell])
                ax.plot(at, np.mean([r["metrics"][PRIMARY] for r in cell]), marker, color=f"C{i}", ms=5)
        budget = min(r["metrics"]["simulations"] for (_, sc), runs in short.items() if sc == scenario for r in runs)
        ax.axvline(budget, color="k", ls=":", lw=0.8)
        ax.set_title(scenario)
        ax.set_xlabel("simulations")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("grid mean distance")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
