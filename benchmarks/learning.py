"""Learning: the quick preset on ``nominal`` with NSGA-II (2 seeds) and Random, end to end.

Each run is ``recipes/ppo_mol.py --preset quick`` in its own process, one after the other (so
each has the machine to itself). Reports the 125-grid mean distance against the standing-still
baseline, wall time, and the share of time in physics (collection), PPO and the curriculum;
the reward curves go to benchmarks/results/learning_curves.png and the figures to
benchmarks/README.md.

    python benchmarks/learning.py [--runs nsga2:0 nsga2:1 random:0] [--extra "--advantage nstep"]
    python benchmarks/learning.py --backend warp --device cuda --runs nsga2:0 --section learning_warp
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

from report import write_section  # this folder's: the script's own folder is first on sys.path

from mol_torchrl.cli import first_paragraph
from mol_torchrl.plots import plot_curves

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--runs", nargs="+", default=["nsga2:0", "nsga2:1", "random:0"], help="curriculum:seed")
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--scenario", default="nominal")
    parser.add_argument("--backend", default="cpu", choices=["cpu", "warp"], help="the physics backend")
    parser.add_argument("--device", default="cpu", help="the recipe's --device (cuda with the warp backend)")
    parser.add_argument("--extra", default="", help="more recipe flags, quoted")
    parser.add_argument("--out", default="runs/learning")
    parser.add_argument("--section", default="learning", help="the benchmarks/README.md section to write")
    args = parser.parse_args()

    results = {}
    for run in args.runs:
        curriculum, seed = run.split(":")
        out = Path(args.out) / f"{curriculum}-{args.scenario}-seed{seed}"
        metrics_file = out / "metrics.json"
        if not metrics_file.exists():
            command = [sys.executable, str(ROOT / "recipes" / "ppo_mol.py"), "--preset", args.preset,
                       "--curriculum", curriculum, "--scenario", args.scenario, "--seed", seed, "--out", str(out),
                       "--backend", args.backend, "--device", args.device, *shlex.split(args.extra)]
            if (out / "checkpoints").exists():
                command.append("--resume")
            print("$", " ".join(command), flush=True)
            subprocess.run(command, check=True)
        results[run] = json.loads(metrics_file.read_text())

    rows = ["| run | grid mean distance | / standing still | population distance | quadrant density | wall time (min) "
            "| physics / PPO / curriculum |", "|---|---|---|---|---|---|---|"]
    for run, m in results.items():
        share = m["time_share"]
        rows.append(
            f"| {run} | {m['grid_mean_distance']:.3f} | {m['grid_mean_distance'] / m['standing_still_distance']:.2f}x "
            f"| {m['population_mean_distance']:.3f} | {m['quadrant_density']:.2f} | {m['wall_time_s'] / 60:.1f} "
            f"| {share['collect']:.0%} / {share['ppo']:.0%} / {share['curriculum']:.0%} |"
        )
    figure = ROOT / "benchmarks" / "results" / f"{args.section}_curves.png"
    plot_curves({run: m["mean_reward_curve"] for run, m in results.items()}, figure,
                title=f"{args.preset} preset, {args.scenario}: mean reward per step of each rollout")
    standing = next(iter(results.values()))["standing_still_distance"]
    text = (
        f"`--preset {args.preset}` on `{args.scenario}` {args.extra}; the standing-still policy's grid mean distance "
        f"is {standing:.3f}. Physics share = collection (env stepping, the policy's forward pass, the transform).\n\n"
        + "\n".join(rows) + f"\n\n![reward curves](results/{figure.name})"
    )
    print(text)
    write_section(args.section, text)


if __name__ == "__main__":
    main()
