"""Layer (b) of benchmarks/training_throughput.py alone, for a sampling profiler: the env and its
task transform under the random policy, N = 50, 0.02 s, for ``--seconds`` after two timed
rollouts beside raw ``mujoco.batch``. docs/throughput.md ("Reading the throughput ladder")
quotes the profile of

    py-spy record -r 200 -f raw -o profile.txt -- python benchmarks/profile_env_rollout.py
"""

import argparse
import time

import training_throughput as ladder  # this folder's: the script's own folder is first on sys.path

from mol_torchrl.cli import first_paragraph
from mol_torchrl.run import parse_config

parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
parser.add_argument("--seconds", type=float, default=25.0)
args = parser.parse_args()

env_rollout, raw = ladder.EnvRollout(parse_config([]), 50), ladder.Raw(50, 0.02)
env_rollout.rollout(), raw.rollout()
for name, layer in (("raw", raw), ("(b)", env_rollout)) * 2:
    tick = time.perf_counter()
    layer.rollout()
    seconds = time.perf_counter() - tick
    print(f"{name:4s} {50 * ladder.STEPS / seconds:8,.0f} steps/s  {seconds / ladder.STEPS * 1e3:.2f} ms a batch step")
tick = time.perf_counter()
while time.perf_counter() - tick < args.seconds:
    env_rollout.rollout()
