"""The MOL variants' screening against the comparison's methods, all read at the same budget.

The screening (``recipes/compare.py --methods nsga2+magnitude ... --trial-args "--total-simulations
12000"``) runs each variant for the quick preset's first S simulations; the comparison's trials ran
the whole preset and evaluated their policy on the grid every 5 generations. Both are read here
from ``metrics.json``'s ``eval_curve`` at the last evaluation at or before S (MOEA/D's generations
are 56 simulations long, so its point is at 11 760 for S = 12 000), so that every method is
measured the same way at the same budget: grid distance and falls, per seed, and their mean; and,
for the screened variants, the diagnostics of their second half of generations (the trained
commands' median |c_xy| and the grid coverage, see ``mol_torchrl/diagnostics.py``).

    python benchmarks/screen_variants.py [--at 12000] [--seeds 0 1]
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from mol_torchrl.cli import first_paragraph
from mol_torchrl.reporting.comparison import second_half_mean, spearman
from mol_torchrl.reporting.metrics import PREDICTORS

try:
    from benchmarks.report import write_section
except ImportError:  # run as a script from the repository root
    from report import write_section

RESULTS = Path(__file__).parent / "results"


def at_budget(metrics: dict, budget: int) -> dict | None:
    """The last evaluation point at or before ``budget`` simulations (None if there is none)."""
    points = [p for p in metrics["eval_curve"] if p["simulations"] <= budget]
    return points[-1] if points else None


def second_half(metrics: dict, key: str, budget: int) -> float:
    return second_half_mean(metrics, f"curriculum/{key}", budget)


def rows(trials: Path, scenario: str, seeds: list[int], budget: int) -> dict[str, list[tuple[int, dict, dict]]]:
    found: dict[str, list] = {}
    for metrics_file in sorted(trials.glob(f"*-{scenario}-seed*/metrics.json")):
        method, seed = metrics_file.parent.name.rsplit(f"-{scenario}-seed", 1)
        if not seed.isdigit() or int(seed) not in seeds:
            continue
        metrics = json.loads(metrics_file.read_text())
        point = at_budget(metrics, budget)
        if point is not None:
            found.setdefault(method, []).append((int(seed), point, metrics))
    return found


def plot(found: dict[str, list], budget: int, path: Path) -> Path:
    """Grid distance against simulations up to ``budget``, mean over seeds, per method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for method, runs in sorted(found.items()):
        curves = [[(p["simulations"], p["grid_distance"]) for p in m["eval_curve"] if p["simulations"] <= budget]
                  for _, _, m in runs]
        length = min(len(c) for c in curves)
        x = [c[0] for c in curves[0][:length]]
        y = [statistics.fmean(c[i][1] for c in curves) for i in range(length)]
        ax.plot(x, y, label=f"{method} ({len(runs)})", linestyle="-" if "+" in method else "--")
    ax.set_xlabel("simulations")
    ax.set_ylabel("grid mean distance (mean over seeds)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def predictors(found: dict[str, list], budget: int) -> str:
    """What goes with a low grid distance across every (method, seed): Spearman's rank correlation
    of the grid distance with each diagnostic of the curriculum's second half (the comparison
    report's predictors, read at the budget)."""
    runs = [(p["grid_distance"], m) for items in found.values() for _, p, m in items]
    lines = []
    for key, label, *_ in PREDICTORS:
        rho, p = spearman([d for d, _ in runs], [second_half_mean(m, key, budget) for _, m in runs])
        lines.append(f"{label}: Spearman rho {rho:+.2f} (p = {p:.2g})")
    return (f"Across all {len(runs)} (method, seed) trials, the grid distance against the curriculum's "
            f"second-half diagnostics: " + "; ".join(lines).replace("|", "\\|") + ".")


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--at", type=int, default=12_000, help="the budget, simulations")
    parser.add_argument("--scenario", default="limited")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--screen", default=str(RESULTS / "screen-limited" / "trials"))
    parser.add_argument("--comparison", default=str(RESULTS / "compare-quick" / "trials"))
    parser.add_argument("--no-write", action="store_true", help="print only; leave benchmarks/README.md alone")
    args = parser.parse_args()
    table = [f"| method | seeds | grid distance at <= {args.at:,} simulations (per seed) | mean "
             "| grid falls (per seed) | trained \\|c_xy\\| median, 2nd half | grid coverage, 2nd half |",
             "|---" * 7 + "|"]
    found = {}
    for source in (Path(args.comparison), Path(args.screen)):
        found.update(rows(source, args.scenario, args.seeds, args.at))
    for method, runs in found.items():
        runs.sort(key=lambda r: r[0])
        distances = [p["grid_distance"] for _, p, _ in runs]
        median = ", ".join(f"{second_half(m, 'cxy_q50', args.at):.2f}" for _, _, m in runs)
        coverage = ", ".join(f"{second_half(m, 'grid_coverage', args.at):.3f}" for _, _, m in runs)
        table.append(f"| {method} | {', '.join(str(s) for s, _, _ in runs)} | "
                     f"{', '.join(f'{d:.3f}' for d in distances)} | {statistics.fmean(distances):.3f} | "
                     f"{', '.join(str(p['grid_falls']) for _, p, _ in runs)} | {median} | {coverage} |")
    correlations = predictors(found, args.at)
    markdown = (f"Scenario {args.scenario}; the comparison's trials (quick preset, read at their evaluation "
                f"at or before {args.at:,} simulations) and the screened variants' (the same preset run to "
                f"{args.at:,}); 125 grid commands, standing still scores about 1.18.\n\n" + "\n".join(table))
    markdown += "\n\n" + correlations
    figure = plot(found, args.at, Path(args.screen).parent / "eval_curves.png")
    markdown += f"\n\n![screening eval curves]({figure.relative_to(Path(__file__).parent)})"
    print(markdown)
    if not args.no_write:
        write_section("screen_variants", markdown)


if __name__ == "__main__":
    main()
