"""Env steps per second of each robot the env knows by name, side by side in one run.

The same ``QuadrupedEnv`` (N envs, one physics thread, the default 0.02 s control period) steps
each robot's model with random position targets through ``step_and_maybe_reset``, the robots
interleaved round by round; the median of the rounds, and each robot's ratio to the project's own
quadruped. What a robot costs is its model's physics: Menagerie's Go2 keeps its elliptic friction
cones, condim-6 feet and impratio 100.

    python benchmarks/robot_speed.py [--envs 50] [--steps 200] [--rounds 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from mol_torchrl.cli import first_paragraph
from mol_torchrl.envs import QuadrupedEnv
from mol_torchrl.envs.robots import ROBOTS

try:
    from benchmarks.report import write_section
except ImportError:  # run as a script from the repository root
    from report import write_section


def steps_per_second(env: QuadrupedEnv, steps: int, generator: torch.Generator) -> float:
    td = env.reset()
    start = time.perf_counter()
    for _ in range(steps):
        td["action"] = torch.rand(env.action_spec.shape, generator=generator) * 0.6 - 0.3
        _, td = env.step_and_maybe_reset(td)
    return env.batch_size.numel() * steps / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--envs", type=int, default=50)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--no-write", action="store_true", help="print only; leave benchmarks/README.md alone")
    args = parser.parse_args(argv)
    envs = {name: QuadrupedEnv(num_envs=args.envs, robot=name, nthread=1, seed=0) for name in ROBOTS}
    generator = torch.Generator().manual_seed(0)
    rates = {name: [] for name in envs}
    for _ in range(args.rounds):
        for name, env in envs.items():
            rates[name].append(steps_per_second(env, args.steps, generator))
    reference = statistics.median(rates["quadruped"])
    rows = ["| robot | env steps/s (median of rounds) | vs quadruped |", "|---|---|---|"]
    for name, values in rates.items():
        rows.append(f"| {name} | {statistics.median(values):,.0f} | {statistics.median(values) / reference:.2f}x |")
    text = (f"{args.envs} envs, one physics thread, random position targets, {args.steps} steps a round, "
            f"{args.rounds} interleaved rounds.\n\n" + "\n".join(rows))
    print(text)
    if not args.no_write:
        write_section("robot_speed", text)
    return text


if __name__ == "__main__":
    main()
