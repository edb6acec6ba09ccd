"""Which physics timestep is the largest stable one for our quadruped?

For each candidate timestep (each divides both control periods, 0.02 s and 0.1 s), in one run:
- standing: 64 envs hold the standing pose (action 0) with reset noise for a 400-step episode;
- random actions: 64 envs under Gaussian actions of std 0.5 for 400 control steps of 0.02 s,
  with falls reset: unstable simulations, peak joint speed, peak foot penetration;
- fidelity: a smooth periodic gait-like action for 1 s from the same start, against a reference
  at 0.001 s: base position error after 1 s (median over envs).

    python benchmarks/timestep_stability.py [--no-write]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from mol_torchrl.envs import QuadrupedConfig, QuadrupedEnv

try:
    from benchmarks.report import write_section
except ImportError:  # run as a script from the repository root
    from report import write_section

CANDIDATES = (0.0025, 0.005, 0.01, 0.02)
REFERENCE = 0.001


def standing(dt: float) -> tuple[float, bool]:
    env = QuadrupedEnv(64, seed=0, config=QuadrupedConfig(timestep=dt))
    td = env.reset()
    td["action"] = torch.zeros(64, 12)
    fell = False
    for _ in range(env.episode_steps):
        nxt = env.step(td)["next"]
        fell |= bool(nxt["terminated"].any())
    return float(env.sim.qpos[:, 2].mean()), fell


def random_actions(dt: float) -> tuple[int, float, float]:
    env = QuadrupedEnv(64, seed=0, config=QuadrupedConfig(timestep=dt))
    g = torch.Generator().manual_seed(0)
    td = env.reset()
    peak_speed, penetration = 0.0, 0.0
    foot_radius = env.quadruped.mj.geom_size[env.quadruped.foot_geom_ids[0], 0]
    for _ in range(400):
        td["action"] = (torch.randn(64, 12, generator=g) * 0.5).clamp(-1, 1)
        td, nxt = env.step_and_maybe_reset(td)
        peak_speed = max(peak_speed, float(td["next", "joint_vel"].abs().max()))
        feet_z = env.sim.batch.bind("geom_xpos")[:, env.quadruped.foot_geom_ids, 2]
        penetration = max(penetration, float(foot_radius - feet_z.min()))
        td = nxt
    return env.unstable_total, peak_speed, penetration


def gait_end_positions(dt: float) -> np.ndarray:
    env = QuadrupedEnv(16, seed=0, config=QuadrupedConfig(timestep=dt, reset_noise=0.0))
    env.reset()
    phase = torch.linspace(0, np.pi, 16).unsqueeze(-1)
    legs = torch.tensor([0, 1, 1, 0]).repeat_interleave(3) * np.pi  # trot: diagonal pairs in phase
    td = env.reset()
    for t in range(50):  # 1 s at 0.02 s
        time = t * 0.02
        td["action"] = 0.5 * torch.sin(2 * np.pi * 2.0 * time + phase + legs).float()
        td = env.step(td)["next"]
    return env.sim.qpos[:, :3].copy()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--no-write", action="store_true", help="print only; leave benchmarks/README.md")
    args = parser.parse_args(argv)
    reference = gait_end_positions(REFERENCE)
    rows = []
    for dt in CANDIDATES:
        height, fell = standing(dt)
        unstable, speed, penetration = random_actions(dt)
        error = np.median(np.linalg.norm(gait_end_positions(dt) - reference, axis=1))
        rows.append((dt, height, fell, unstable, speed, penetration, error))
        print(f"dt={dt}: stand height {height:.3f} fell={fell} | random: unstable {unstable}, peak joint speed "
              f"{speed:.1f} rad/s, peak foot penetration {penetration * 1000:.1f} mm | gait error vs 1 ms: "
              f"{error * 100:.2f} cm", flush=True)
    table = [
        "| timestep (s) | substeps at 0.02 s | standing height (m) | fell standing | unstable (random) "
        "| peak joint speed (rad/s) | peak foot penetration (mm) | 1 s gait error vs 0.001 s (cm) |",
        "|---" * 8 + "|",
    ]
    for dt, height, fell, unstable, speed, penetration, error in rows:
        table.append(f"| {dt} | {round(0.02 / dt)} | {height:.3f} | {fell} | {unstable} | {speed:.1f} "
                     f"| {penetration * 1000:.1f} | {error * 100:.2f} |")
    print("\n".join(table))
    if not args.no_write:
        write_section("timestep_stability", "\n".join(table))


if __name__ == "__main__":
    main()
