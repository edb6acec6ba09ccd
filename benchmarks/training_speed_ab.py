"""The recipe's training iteration, this checkout against another (an earlier commit's worktree),
interleaved rollout by rollout: steps/s, and what a batch step costs outside physics and PPO.

Each checkout runs in a worker process of its own (its ``recipes/ppo_mol.py`` and its package, by
``PYTHONPATH``), built at the recipe's defaults but N and ``--threads``, warmed up by one rollout
(which compiles the PPO step). Then, round by round, each worker in turn (the order alternating)
runs one iteration of the recipe's loop body (one rollout, the norm update, the PPO update, the
per-rollout log row) while the other waits: the two never compete for the cores. Inside both,
``mujoco.batch.Batch.step`` is timed the same way (a wrapper on the class), so "physics" is the
same measurement in both; "other" is wall minus physics minus the PPO update.

    python benchmarks/training_speed_ab.py --base /path/to/worktree [--rounds 12] [--threads 1] [--num-envs 50]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from mol_torchrl.cli import first_paragraph

ROOT = Path(__file__).resolve().parents[1]

WORKER = r'''
import importlib.util, json, sys, tempfile, time
import torch
from mujoco.batch import Batch

physics = [0.0]
_step = Batch.step
def timed_step(self, *args, **kwargs):
    tick = time.perf_counter()
    try:
        return _step(self, *args, **kwargs)
    finally:
        physics[0] += time.perf_counter() - tick
Batch.step = timed_step

root, threads, num_envs = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
import mol_torchrl
assert mol_torchrl.__file__.startswith(root), f"{mol_torchrl.__file__} is not {root}'s package"
try:
    from mol_torchrl.run import Config, build, rollout_record
    row = lambda *args: rollout_record(*args).row()
except ImportError:  # a checkout from before mol_torchrl.run: its recipe held them
    spec = importlib.util.spec_from_file_location("ppo_mol", f"{root}/recipes/ppo_mol.py")
    ppo_mol = sys.modules["ppo_mol"] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ppo_mol)
    Config, build, row = ppo_mol.Config, ppo_mol.build, ppo_mol.rollout_row
settings = dict(threads=threads, num_envs=num_envs, eval_every=0, out=tempfile.mkdtemp())
cfg = Config.from_flags(**settings) if hasattr(Config, "from_flags") else Config(**settings)  # flat before the sections
run = build(cfg)
rollouts = iter(run.collector)

def iteration():
    physics[0] = 0.0
    tick = time.perf_counter()
    rollout = next(rollouts)
    batch = rollout.batch
    run.norm.update(torch.cat((batch["observation"], batch["command"]), dim=-1))
    mean_reward = float(batch["next", "reward"].mean())
    ppo_tick = time.perf_counter()
    losses = run.update(batch)
    ppo = time.perf_counter() - ppo_tick
    row(run, rollout, 0, mean_reward, losses)
    run.progress.rollouts += 1
    return {"wall": time.perf_counter() - tick, "physics": physics[0], "ppo": ppo,
            "steps": batch.numel()}

iteration()  # warm-up: compiles
print(json.dumps({"ready": True}), flush=True)
for line in sys.stdin:
    print(json.dumps(iteration()), flush=True)
'''


class Worker:
    """One checkout's recipe in a process of its own, one iteration per request."""

    def __init__(self, root: Path, threads: int, num_envs: int):
        env = {**os.environ, "PYTHONPATH": str(root)}
        self.root = root
        self.process = subprocess.Popen([sys.executable, "-c", WORKER, str(root), str(threads), str(num_envs)],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=root)
        self._read()  # ready

    def _read(self) -> dict:
        for line in self.process.stdout:  # TorchRL prints INFO lines on stdout: take the JSON ones
            if line.startswith("{"):
                return json.loads(line)
        raise RuntimeError(f"the worker of {self.root} exited (code {self.process.wait()})")

    def iteration(self) -> dict:
        self.process.stdin.write("go\n")
        self.process.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--base", type=Path, required=True, help="the other checkout (e.g. a git worktree)")
    parser.add_argument("--rounds", type=int, default=12)
    parser.add_argument("--threads", type=int, default=1, help="the recipe's --threads (0: all cores)")
    parser.add_argument("--num-envs", type=int, default=50)
    args = parser.parse_args()
    workers = {"this checkout": Worker(ROOT, args.threads, args.num_envs),
               "base": Worker(args.base.resolve(), args.threads, args.num_envs)}
    results = {name: [] for name in workers}
    for round_ in range(args.rounds):
        names = list(workers) if round_ % 2 == 0 else list(reversed(workers))
        for name in names:
            results[name].append(workers[name].iteration())
    for worker in workers.values():
        worker.close()
    summary = {}
    for name, rows in results.items():
        wall = statistics.median(r["wall"] for r in rows)
        other = statistics.median(r["wall"] - r["physics"] - r["ppo"] for r in rows)
        summary[name] = {"steps_s": rows[0]["steps"] / wall, "wall_s": wall, "other_ms_per_step":
                         other / rows[0]["steps"] * args.num_envs * 1e3,
                         "physics_s": statistics.median(r["physics"] for r in rows),
                         "ppo_s": statistics.median(r["ppo"] for r in rows)}
    head, base = summary["this checkout"], summary["base"]
    lines = ["| checkout | training steps/s | s per rollout | in Batch.step (s) | PPO update (s) | "
             "other, ms per batch step |", "|---|---|---|---|---|---|"]
    for name, s in summary.items():
        lines.append(f"| {name} | {s['steps_s']:,.0f} | {s['wall_s']:.3f} | {s['physics_s']:.3f} | {s['ppo_s']:.3f} | "
                     f"{s['other_ms_per_step']:.3f} |")
    other = head["other_ms_per_step"] / base["other_ms_per_step"]
    lines.append(f"\nThis checkout / base: training steps/s **{head['steps_s'] / base['steps_s']:.2f}x**; time per "
                 f"batch step outside `Batch.step` and the PPO update **{other:.2f}x** "
                 f"(medians of {args.rounds} interleaved rollouts each, N = {args.num_envs}, "
                 f"{args.threads or os.cpu_count()} thread(s)).")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
