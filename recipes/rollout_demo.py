"""A short demo rollout of the batched quadruped: what `make train` runs until the PPO recipe lands.

    python recipes/rollout_demo.py [--num-envs 64] [--steps 400] [--scenario nominal]

Steps every scenario's robots with the standing action plus small noise, through a TorchRL
Collector, and prints throughput, falls and unstable resets per scenario.
"""

from __future__ import annotations

import argparse
import time

import torch
from torchrl.collectors import Collector
from tqdm import tqdm

from mol_torchrl.envs import SCENARIOS, QuadrupedEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--steps", type=int, default=400, help="control steps per env and scenario")
    parser.add_argument("--scenario", choices=sorted(SCENARIOS), nargs="*", default=sorted(SCENARIOS))
    args = parser.parse_args()
    torch.set_num_threads(1)

    for name in args.scenario:
        env = QuadrupedEnv(args.num_envs, name, seed=0)
        def policy(td, n=args.num_envs):
            return td.set("action", (0.1 * torch.randn(n, 12)).clamp(-1, 1))

        collector = Collector(env, policy, frames_per_batch=args.num_envs * 50, total_frames=args.num_envs * args.steps)
        falls, start = 0, time.perf_counter()
        for batch in tqdm(collector, desc=f"{name:8s}", unit="batch"):
            falls += int(batch["next", "terminated"].sum())
        elapsed = time.perf_counter() - start
        collector.shutdown()
        print(f"{name:8s}: {args.num_envs * args.steps / elapsed:8.0f} env steps/s, {falls} falls, "
              f"{env.unstable_total} unstable resets")


if __name__ == "__main__":
    main()
