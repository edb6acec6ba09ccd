"""ADR's bounds over a run, from its metrics.json: the six bounds (low and high of vx, vy, wz) per
generation, one panel a run; and a table of where each ended.

    python benchmarks/adr_bounds.py RUN [RUN ...] --out benchmarks/results/adr-episodes-seed50/bounds.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from mol_torchrl.cli import first_paragraph  # noqa: E402

NAMES = ("vx", "vy", "wz")


def bounds_curve(metrics: dict) -> dict[str, list[float]]:
    """simulations and each bound per told generation (``curriculum/adr_{low,high}_{name}``)."""
    rows = metrics["curriculum_curve"]
    out = {"simulations": [row["simulations"] for row in rows]}
    for side in ("low", "high"):
        for name in NAMES:
            out[f"{side}_{name}"] = [row[f"curriculum/adr_{side}_{name}"] for row in rows]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    fig, axes = plt.subplots(1, len(args.runs), figsize=(5 * len(args.runs), 3.6), squeeze=False, sharey=True)
    print("| run | " + " | ".join(f"{side} {name}" for name in NAMES for side in ("low", "high")) + " |")
    print("|---|" + "---|" * 6)
    for ax, run in zip(axes[0], args.runs):
        metrics = json.loads((run / "metrics.json").read_text())
        config = json.loads((run / "config.json").read_text())
        curve = bounds_curve(metrics)
        for k, name in enumerate(NAMES):
            color = f"C{k}"
            ax.plot(curve["simulations"], curve[f"high_{name}"], color=color, label=name)
            ax.plot(curve["simulations"], curve[f"low_{name}"], color=color, linestyle="--")
        ax.axhline(0.5, color="grey", linewidth=0.6)
        ax.axhline(-0.5, color="grey", linewidth=0.6)
        ax.set_title(f"{config['curriculum']} / {config['scenario']} / seed {config['seed']}", fontsize=9)
        ax.set_xlabel("simulations")
        ax.set_ylim(-1.05, 1.05)
        ax.legend(fontsize=7, title="high (solid), low (dashed)", title_fontsize=7)
        last = "| " + " | ".join(f"{curve[f'{side}_{name}'][-1]:+.2f}" for name in NAMES for side in ("low", "high"))
        print(f"| {run.name} {last} |")
    axes[0][0].set_ylabel("bound (command units)")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
