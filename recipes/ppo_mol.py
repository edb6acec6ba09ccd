"""Train a command-following quadruped with PPO and a Multi-Objective Learning curriculum.

    python recipes/ppo_mol.py                                  # the paper's method and settings*
    python recipes/ppo_mol.py --preset quick --curriculum random --scenario limited
    python recipes/ppo_mol.py --scenario rough --curriculum terrain-levels   # on terrain: legged_gym's baseline
    python recipes/ppo_mol.py --preset smoke --out runs/smoke  # about a minute
    python recipes/ppo_mol.py --out runs/x --resume            # continue a killed run (its own config)
    python recipes/ppo_mol.py --out runs/x --resume --total-simulations 60000   # and extend it

*All the paper's settings (45 000 simulations of 400 steps, lr 3e-4 then 1e-4 from 30 000
simulations, gamma 0.99, clip 0.2, R = 6 rollouts and U = 2 updates per generation, 50 commands)
except four: three measured not to learn here, a 0.02 s control period, a learned exploration
std (a probe on a comparable robot) and the RL reward's tracking part, the exponential kernel of
legged_gym instead of eq. (1)'s angle and magnitude terms (the fitness of the curriculum stays
eq. (1)'s), and TorchRL's GAE for the n-step return, which learned as well (benchmarks/README.md,
"learning"). ``--preset paper`` restores all four.

One generation: the curriculum asks n commands; each of the n envs holds one for R rollouts of a
whole simulation; PPO updates U times after each rollout; the last rollout's per-command results
become fitness (Algorithm 1) for the curriculum. The pieces are mol_torchrl.run's; the loop is here.
"""

from __future__ import annotations

import torch
from tqdm import tqdm

from mol_torchrl.cli import refusals
from mol_torchrl.run import (
    PROG,
    RunDir,
    Timer,
    build,
    evaluate_grid,
    evaluation_due,
    final_metrics,
    log_to_viewer,
    parse_config,
    rollout_record,
    write_figures,
)


def main(argv: list[str] | None = None) -> dict:
    cfg = parse_config(argv)  # defaults, preset, flags; with --resume the run's own config.json
    with refusals(PROG):  # a bad --out or an unreadable checkpoint: one line, exit code 2
        run_dir = RunDir.prepare(cfg)
        run = build(cfg)
        progress, n = run.progress, run.population_size
        if cfg.io.resume:
            path = run_dir.restore(run.checkpoint)  # after the collector, whose first reset drew reset noise
            run.collector.resume_from(progress.rollouts)
            print(f"resumed from {path} at rollout {progress.rollouts}/{run.rollouts_total}")
    if cfg.io.logger == "csv":  # rows logged after the last checkpoint (all of them, on a fresh start) go
        run_dir.truncate_logs(last_step=progress.rollouts * n)

    # ---- training: one rollout of every env per iteration, PPO after each, evaluation every k generations
    bar = tqdm(total=run.rollouts_total * n, initial=progress.rollouts * n, unit="sim",
               desc=f"{cfg.curriculum.method}/{cfg.env.scenario}")
    timer = Timer()
    for rollout in run.collector:
        timer.seconds["collect"] -= run.collector.curriculum_seconds  # ask/tell ran inside the iteration
        timer.seconds["curriculum"] += run.collector.curriculum_seconds
        timer.lap("collect")
        batch = rollout.batch
        simulations = progress.rollouts * n + n
        run.set_lr(simulations)
        run.norm.update(torch.cat((batch["observation"], batch["command"]), dim=-1))
        mean_reward = float(batch["next", "reward"].mean())
        if cfg.reward.reward_scale != 1.0:
            batch.set(("next", "reward"), batch["next", "reward"] * cfg.reward.reward_scale)
        losses = run.update(batch)
        timer.lap("ppo")

        record = rollout_record(run, rollout, simulations, mean_reward, losses)
        progress.rollouts += 1
        finished = progress.rollouts == run.rollouts_total
        if evaluation_due(run, rollout, finished):
            point = evaluate_grid(run, simulations, rollout.generation)
            progress.evals.append(point)
            record.evaluation = {k: v for k, v in point.items() if k not in ("simulations", "generation")}
        row = record.row()
        progress.history.append(row)
        for key, value in row.items():
            run.logger.log_scalar(key, value, step=simulations)
        timer.lap("eval")

        log_to_viewer(run, rollout, row, simulations, progress.rollouts * cfg.env.episode_steps)
        timer.lap("viewer")
        bar.update(n)
        bar.set_postfix(gen=rollout.generation, reward=f"{mean_reward:.3f}",
                        steps_s=f"{progress.rollouts * n * cfg.env.episode_steps / max(timer.elapsed(), 1e-9):.0f}")
        if rollout.last_of_generation or finished:  # the final policy too: what the evaluation below saw
            run_dir.save(run.checkpoint, step=progress.rollouts)
            timer.lap("checkpoint")
    bar.close()
    run.close()

    # ---- the final policy on the evaluation draws: metrics.json (its presence means finished), PNGs
    metrics = final_metrics(run, timer)
    run_dir.write("metrics.json", metrics.to_json())
    if cfg.io.figures:
        write_figures(run, metrics)
    print(f"\n{'metric':28s} value")
    for key in ("grid_mean_distance", "standing_still_distance", "population_mean_distance", "quadrant_density",
                "grid_falls", "simulations", "wall_time_s"):
        value = getattr(metrics, key)
        print(f"{key:28s} {value:.4g}" if isinstance(value, float) else f"{key:28s} {value}")
    print(f"{'time share':28s} " + ", ".join(f"{k} {v:.0%}" for k, v in metrics.time_share.items()))
    return metrics.as_dict()


if __name__ == "__main__":
    main()
