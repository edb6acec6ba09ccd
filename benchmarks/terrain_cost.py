"""What terrain costs: generating it, and stepping on it against flat ground.

In one run:
  (a) the default terrain (``TerrainConfig()``): generation alone (numpy), and the env's build
      with it against the flat env's build (the heightfield's compile included);
  (b) env steps/s at N envs (default 50), the recipe's stack (``FastResetEnv(QuadrupedEnv,
      VelocityCommand)``, 0.02 s control period) with small random actions (uniform in +-0.3,
      so that robots walk about and fall now and then), on flat ground, on the default terrain,
      and on it with the height scan; the three run in short blocks interleaved round-robin, the
      median block of each reported, split into the time inside MuJoCo's step (the heightfield's
      collisions) and the rest (the env's Python: the heights under the bases, the scan).
      The three take the same actions from the same seed: the two terrain envs simulate the same
      trajectories, so any gap between them is the scan's cost or the machine's noise.
The terrain's robots start on uniformly drawn tiles (a fifth of them rough, the rest on the
platforms of slopes and stairs, their faces a few metres off). Ratios are against flat ground in
the same run; absolute figures move with the machine and its load. Figures go to
benchmarks/README.md.

    python benchmarks/terrain_cost.py [--num-envs 50] [--rounds 21] [--block-steps 100]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import torch

from mol_torchrl.envs import FastResetEnv, QuadrupedConfig, QuadrupedEnv, TerrainConfig, generate_terrain
from mol_torchrl.task import CommandSpace, UniformCommands, VelocityCommand

try:
    from benchmarks.report import write_section
except ImportError:  # run as a script from the repository root
    from report import write_section

VARIANTS = {"flat": None, "terrain": TerrainConfig(), "terrain + height scan": TerrainConfig(height_scan=True)}


def build(terrain: TerrainConfig | None, n: int, seed: int = 0) -> FastResetEnv:
    base = QuadrupedEnv(n, seed=seed, config=QuadrupedConfig(terrain=terrain))
    return FastResetEnv(base, VelocityCommand(UniformCommands(CommandSpace(), seed=seed)))


def median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        tick = time.perf_counter()
        fn()
        times.append(time.perf_counter() - tick)
    return statistics.median(times)


class Stepper:
    """One env and its random actions, stepped in blocks; steps/s and the time per step inside and
    outside MuJoCo's step, per block."""

    def __init__(self, terrain, n: int):
        self.env, self.n = build(terrain, n), n
        self.generator = torch.Generator().manual_seed(0)
        self.td = self.env.reset()
        self.rates, self.physics, self.rest = [], [], []

    def block(self, steps: int) -> None:
        env, td = self.env, self.td
        physics = env.base_env.physics_seconds
        tick = time.perf_counter()
        for _ in range(steps):
            td.set("action", (torch.rand(self.n, 12, generator=self.generator) * 2 - 1) * 0.3)
            _, td = env.step_and_maybe_reset(td)
        wall = time.perf_counter() - tick
        self.td = td
        physics = env.base_env.physics_seconds - physics
        self.rates.append(steps * self.n / wall)
        self.physics.append(physics / steps)
        self.rest.append((wall - physics) / steps)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=50)
    parser.add_argument("--rounds", type=int, default=21)
    parser.add_argument("--block-steps", type=int, default=100)
    parser.add_argument("--no-write", action="store_true", help="print only, leave benchmarks/README.md alone")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)  # MuJoCo's pool owns the cores
    load_start = os.getloadavg()[0]

    cfg = TerrainConfig()
    generation = median_seconds(lambda: generate_terrain(cfg, 0), 5)
    flat_build = median_seconds(lambda: QuadrupedEnv(args.num_envs, seed=0), 3)
    terrain_build = median_seconds(lambda: QuadrupedEnv(args.num_envs, seed=0, config=QuadrupedConfig(terrain=cfg)), 3)

    steppers = {name: Stepper(terrain, args.num_envs) for name, terrain in VARIANTS.items()}
    for stepper in steppers.values():  # warm-up: caches, first resets
        stepper.block(args.block_steps // 4)
        stepper.rates.clear(), stepper.physics.clear(), stepper.rest.clear()
    for _ in range(args.rounds):
        for stepper in steppers.values():
            stepper.block(args.block_steps)

    med = statistics.median
    flat = steppers["flat"]
    rows = []
    for name, stepper in steppers.items():
        rate, physics, rest = med(stepper.rates), med(stepper.physics), med(stepper.rest)
        rows.append((name, rate, rate / med(flat.rates), physics * 1e3, physics / med(flat.physics), rest * 1e3,
                     rest / med(flat.rest)))
    nrow, ncol = cfg.grid_shape
    lines = [
        f"Default terrain: {cfg.rows} rows x {len(cfg.types)} types of {cfg.tile_size:g} m tiles at "
        f"{cfg.resolution:g} m ({nrow} x {ncol} = {nrow * ncol / 1e6:.2f} M vertices, "
        f"{nrow * ncol * 4 / 2**20:.1f} MiB of float32). On {os.cpu_count()} cores, one run, the 1-minute load "
        f"average {load_start:.1f} at its start and {os.getloadavg()[0]:.1f} at its end (other work shared the "
        "cores): the ratios are what to read, not the absolute speeds.",
        "",
        "| what | median seconds | vs flat |",
        "|---|---|---|",
        f"| generate the heights (numpy) | {generation:.3f} | |",
        f"| build QuadrupedEnv({args.num_envs}), flat | {flat_build:.3f} | 1.00 |",
        f"| build QuadrupedEnv({args.num_envs}) on the terrain | {terrain_build:.3f} "
        f"| {terrain_build / flat_build:.2f} |",
        "",
        f"Env steps/s at N = {args.num_envs} (FastResetEnv + VelocityCommand, random actions in +-0.3; median of "
        f"{args.rounds} interleaved blocks of {args.block_steps} steps):",
        "",
        "| ground | env steps/s | vs flat | ms a step in MuJoCo | vs flat | ms a step outside | vs flat |",
        "|---|---|---|---|---|---|---|",
        *(f"| {name} | {rate:,.0f} | {ratio:.2f} | {physics:.2f} | {physics_ratio:.2f} | {rest:.2f} | "
          f"{rest_ratio:.2f} |" for name, rate, ratio, physics, physics_ratio, rest, rest_ratio in rows),
    ]
    markdown = "\n".join(lines)
    print(markdown)
    if not args.no_write:
        write_section("terrain_cost", markdown)
    return {"generation_s": generation, "build_ratio": terrain_build / flat_build,
            **{f"{row[0]}_vs_flat": row[2] for row in rows}}


if __name__ == "__main__":
    main()
