"""Env throughput: QuadrupedEnv against MuJoCo's own batched stepping and what users would otherwise use.

In one run, for N in {1, 16, 64, 256} envs, at the default control period (0.02 s) and at the
paper's (0.1 s):
  (a) raw ``mujoco.batch.Batch`` stepping of the same model with constant controls (the standing
      targets), restarted from the env's reset state every 400 steps: the limit;
  (a') raw ``Batch`` fed the same random position targets as (b), restarted likewise: nearer the
       physics regime of (b) (flailing robots make more contacts than standing ones; (b) also
       resets each robot when it falls, a settling transient (a') does not pay);
  (b) QuadrupedEnv with random actions (uniform in [-1, 1]), auto-resetting fallen robots;
  (b0) QuadrupedEnv with action 0 (the physics regime of (a): isolates the env's overhead);
and, at 0.02 s, against what a user would otherwise write, all doing the same work per env step
(physics, observation and the tracking reward):
  (b+t) the stack users run, ``TransformedEnv(QuadrupedEnv, VelocityCommand)``, random actions;
  (c) TorchRL ``ParallelEnv`` with 2 workers, each a ``SerialEnv`` of our gymnasium env (``GymEnv``);
  (d) gymnasium ``AsyncVectorEnv`` of our gymnasium env (one process per env).
Methods run in short blocks interleaved round-robin and report the median block, since absolute
speed drifts on a shared machine; (c) and (d) are each measured beside (b+t) with no other
simulation alive. Figures go to benchmarks/README.md.

    python benchmarks/env_throughput.py [--sizes 1 16 64 256] [--rounds 5]

With ``--warp`` it measures instead the mujoco-warp backend on ``--device`` (a GPU) against the CPU
backend, both QuadrupedEnv with random actions at the same N, interleaved likewise:

    python benchmarks/env_throughput.py --warp --device cuda --sizes 1024 4096 16384
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium
import mujoco
import numpy as np
import torch
from mujoco.batch import Batch
from torchrl.envs import GymEnv, ParallelEnv, SerialEnv, TransformedEnv

from mol_torchrl import ENV_ID
from mol_torchrl.cli import first_paragraph
from mol_torchrl.envs import QuadrupedConfig, QuadrupedEnv
from mol_torchrl.task import UniformCommands, VelocityCommand

try:
    from benchmarks.report import write_section
except ImportError:  # run as a script from the repository root
    from report import write_section

BLOCK_SECONDS = 0.25


class Raw:
    name = "(a) raw mujoco.batch"

    def __init__(self, n, period):
        # A Batch of the same model on all cores, from the same noisy reset as the env's, restored
        # every 400 steps as the env's episodes restart: settling after a reset costs the solver
        # more than standing at rest, so a batch that never resets would not be the same work.
        env = QuadrupedEnv(n, seed=0, config=QuadrupedConfig(control_period=period))
        env.reset()
        self.substeps, self.episode_steps, self.t = env.sim.substeps, env.episode_steps, 0
        self.batch = Batch(env.quadruped.mj, n, os.cpu_count())
        self.start = (env.sim.qpos.copy(), env.sim.qvel.copy())
        self.qpos, self.qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self.batch.bind("ctrl")[:] = env.quadruped.mj.key_ctrl[env.quadruped.keyframe]
        self.restart()

    def restart(self):
        self.qpos[:], self.qvel[:] = self.start
        self.batch.forward()

    def run(self, steps):
        for _ in range(steps):
            self.batch.step(nstep=self.substeps)
            self.t += 1
            if self.t % self.episode_steps == 0:
                self.restart()


def random_actions(n):
    g = torch.Generator().manual_seed(0)
    return torch.rand(64, n, 12, generator=g) * 2 - 1


class RawRandom(Raw):
    name = "(a') raw mujoco.batch, random targets"

    def __init__(self, n, period):
        super().__init__(n, period)
        q = QuadrupedEnv(1).quadruped
        self.targets = np.clip(q.stand + 0.5 * random_actions(n).numpy(), q.ctrl_low, q.ctrl_high)
        self.ctrl = self.batch.bind("ctrl")

    def run(self, steps):
        for t in range(steps):
            self.ctrl[:] = self.targets[t % 64]
            self.batch.step(nstep=self.substeps)
            self.t += 1
            if self.t % self.episode_steps == 0:
                self.restart()


class Ours:
    def __init__(self, n, period, amplitude, task=False):
        self.name = {
            (True, False): "(b) QuadrupedEnv, random actions",
            (False, False): "(b0) QuadrupedEnv, action 0",
            (True, True): "(b+t) TransformedEnv(QuadrupedEnv, VelocityCommand), random actions",
        }[(bool(amplitude), task)]
        self.env = QuadrupedEnv(n, seed=0, config=QuadrupedConfig(control_period=period))
        self.substeps = self.env.sim.substeps
        if task:  # the stack users run: the task's commands and reward on top of the env
            self.env = TransformedEnv(self.env, VelocityCommand(UniformCommands(seed=1)))
        self.actions = random_actions(n) * amplitude
        self.td = self.env.reset()

    def run(self, steps):
        td = self.td
        for t in range(steps):
            td["action"] = self.actions[t % 64]
            _, td = self.env.step_and_maybe_reset(td)
        self.td = td


class TorchRLParallel:
    def __init__(self, n, period):
        workers = 2 if n >= 2 else 1  # one env cannot be split: at N = 1, one worker
        self.name = f"(c) TorchRL ParallelEnv({workers}) of GymEnv"
        per_worker = n // workers
        make = lambda: SerialEnv(per_worker, lambda: GymEnv(ENV_ID, config=QuadrupedConfig(control_period=period)))  # noqa: E731
        self.env = ParallelEnv(workers, make, mp_start_method="fork")
        self.substeps = round(period / 0.005)
        self.td = self.env.reset()
        self.n = n

    def run(self, steps):
        td = self.td
        for _ in range(steps):
            td["action"] = torch.rand(td.batch_size + (12,)) * 2 - 1
            _, td = self.env.step_and_maybe_reset(td)
        self.td = td

    def close(self):
        self.env.close()


class GymAsync:
    name = "(d) gymnasium AsyncVectorEnv"

    def __init__(self, n, period):
        self.env = gymnasium.vector.AsyncVectorEnv(
            [lambda: gymnasium.make(ENV_ID, config=QuadrupedConfig(control_period=period))] * n, context="fork"
        )
        self.env.reset(seed=0)
        self.substeps = round(period / 0.005)
        self.n = n

    def run(self, steps):
        for _ in range(steps):
            self.env.step(np.random.uniform(-1, 1, (self.n, 12)).astype(np.float32))

    def close(self):
        self.env.close()


class OnBackend:
    """QuadrupedEnv with random actions on a backend; actions are made on the env's device."""

    def __init__(self, n, backend, device):
        self.name = f"QuadrupedEnv backend={backend} device={device}"
        self.env = QuadrupedEnv(n, seed=0, backend=backend, device=device)
        self.actions = random_actions(n).to(device)
        self.td = self.env.reset()
        self.device = torch.device(device)

    def run(self, steps):
        td = self.td
        for t in range(steps):
            td["action"] = self.actions[t % 64]
            td, nxt = self.env.step_and_maybe_reset(td)
            td = nxt
        if self.device.type == "cuda":
            torch.cuda.synchronize(self.device)
        self.td = td


def measure_warp(sizes, rounds, device) -> tuple[str, list[str]]:
    """The warp backend on ``device`` against the CPU backend at each N (0.02 s control period)."""
    rows = []
    for n in sizes:
        warp, cpu = OnBackend(n, "warp", device), OnBackend(n, "cpu", "cpu")
        rates = measure([warp, cpu], rounds)
        rows.append((n, rates[warp] * n, rates[cpu] * n))
        print(f"N={n:6d} warp {rates[warp] * n:12,.0f} env-steps/s  cpu {rates[cpu] * n:10,.0f}  "
              f"ratio {rates[warp] / rates[cpu]:.1f}x", flush=True)
        del warp, cpu
    name = torch.cuda.get_device_name(device) if torch.device(device).type == "cuda" else "Warp's CPU device"
    table = ["| N | warp env steps/s | cpu backend env steps/s | warp / cpu |", "|---|---|---|---|"]
    table += [f"| {n} | {w:,.0f} | {c:,.0f} | {w / c:.1f}x |" for n, w, c in rows]
    return name, table


def measure(methods, rounds):
    """Steps/s of each method: median over ``rounds`` interleaved blocks of ~BLOCK_SECONDS."""
    steps = {}
    for m in methods:  # calibrate the block length, which also warms up
        t = time.perf_counter()
        m.run(5)
        per_step = (time.perf_counter() - t) / 5
        steps[m] = max(5, int(BLOCK_SECONDS / per_step))
    rates = {m: [] for m in methods}
    for _ in range(rounds):
        for m in methods:
            t = time.perf_counter()
            m.run(steps[m])
            rates[m].append(steps[m] / (time.perf_counter() - t))
    return {m: statistics.median(r) for m, r in rates.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 64, 256])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--no-write", action="store_true", help="print only; leave benchmarks/README.md")
    parser.add_argument("--warp", action="store_true", help="the mujoco-warp backend against the cpu backend")
    parser.add_argument("--device", default="cuda", help="the warp backend's device (with --warp)")
    args = parser.parse_args()
    torch.set_num_threads(1)  # MuJoCo's pool owns the cores
    if args.warp:
        card, table = measure_warp(args.sizes, args.rounds, args.device)
        if not args.no_write:
            write_section("env_throughput_warp", f"Card: {card}; CPU backend on {os.cpu_count()} cores of the same "
                          "machine; 0.02 s control period, random actions, auto-reset.\n\n" + "\n".join(table))
        return

    rows, versus = [], []
    for period in (0.02, 0.1):
        for n in args.sizes:
            methods = [Raw(n, period), RawRandom(n, period), Ours(n, period, 1.0), Ours(n, period, 0.0)]
            rates = measure(methods, args.rounds)
            raw = rates[methods[0]]
            for m in methods:
                env_steps = rates[m] * n
                rows.append((period, n, m.name, env_steps, env_steps * m.substeps, rates[m] / raw))
                print(f"period {period} N={n:4d} {m.name:40s} {env_steps:9.0f} env-steps/s "
                      f"{env_steps * m.substeps:10.0f} physics steps/s  {rates[m] / raw:5.2f}x raw", flush=True)
            print(f"    (b) / (a') = {rates[methods[2]] / rates[methods[1]]:.2f}x", flush=True)
            del methods
    for n in args.sizes:
        ours = Ours(n, 0.02, 1.0, task=True)
        for make in (TorchRLParallel, GymAsync):
            other = make(n, 0.02)
            rates = measure([ours, other], args.rounds)
            other.close()
            versus.append((n, other.name, rates[ours] * n, rates[other] * n))
            print(f"N={n:4d} {ours.name}: {rates[ours] * n:9.0f} env-steps/s; {other.name}: "
                  f"{rates[other] * n:9.0f} env-steps/s; ratio {rates[ours] / rates[other]:.2f}x", flush=True)

    table = ["| control period (s) | N | method | env steps/s | physics steps/s | vs (a) raw |", "|---" * 6 + "|"]
    table += [f"| {p} | {n} | {name} | {s:,.0f} | {ps:,.0f} | {r:.2f}x |" for p, n, name, s, ps, r in rows]
    limits = []
    for p in (0.02, 0.1):
        for n in args.sizes:
            get = {name: s for pp, nn, name, s, _, _ in rows if nn == n and pp == p}
            random_ratio = get["(b) QuadrupedEnv, random actions"] / get[RawRandom.name]
            still_ratio = get["(b0) QuadrupedEnv, action 0"] / get[Raw.name]
            limits.append(f"| {p} | {n} | {random_ratio:.2f}x | {still_ratio:.2f}x |")
    limits = ["| control period (s) | N | (b) / (a') | (b0) / (a) |", "|---|---|---|---|"] + limits
    others = ["| N | (b+t) our env + task stack | alternative | its env steps/s | (b+t) / alternative |"]
    others.append("|---" * 5 + "|")
    others += [f"| {n} | {ours:,.0f} | {name} | {other:,.0f} | {ours / other:.2f}x |"
               for n, name, ours, other in versus]
    if not args.no_write:
        write_section(
            "env_throughput",
            f"Machine: {os.cpu_count()} cores, MuJoCo {mujoco.__version__}, torch {torch.__version__}; physics "
            f"timestep 0.005 s (4 substeps per 0.02 s, 20 per 0.1 s). Steps/s count env steps (N per batch step).\n\n"
            + "\n".join(table)
            + "\n\nThe env against the limit in its own physics regime:\n\n"
            + "\n".join(limits)
            + "\n\nAgainst the alternatives, same work per env step (0.02 s: physics, observation, the tracking "
            "reward; the gymnasium env also reports every reward term in its info):\n\n"
            + "\n".join(others),
        )


if __name__ == "__main__":
    main()
