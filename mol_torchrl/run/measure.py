"""What a run measures: each rollout's record, the evaluation curve's points and the final
metrics on the evaluation draws.

On a terrain scenario the 125-grid is evaluated on flat ground (the first type's difficulty-0
tile: every ``grid_*`` figure is comparable with a flat run's), the final population on its
tasks' tiles, and the terrain test sets (:func:`~mol_torchrl.metrics.terrain_tasks`) beside them:
the training curve's 135 tasks at each evaluation (``terrain_distance``, ``terrain_falls``), the
405 at the end, with each tile's mean distance (``terrain_tiles``)."""

from __future__ import annotations

import torch

from mol_torchrl.collectors import Rollout
from mol_torchrl.diagnostics import generation_diagnostics
from mol_torchrl.metrics import (
    command_grid,
    distance_by_tile,
    evaluate,
    mean_distance,
    quadrant_density,
    terrain_tasks,
    training_terrain_tasks,
)
from mol_torchrl.provenance import provenance
from mol_torchrl.run.build import Run, eval_env_size, make_env
from mol_torchrl.run.records import FinalMetrics, RolloutRecord, Timer, peak_rss_mb
from mol_torchrl.run.run_dir import RunDir
from mol_torchrl.task import REWARD_TERMS, batch_reward_terms


def rollout_record(run: Run, rollout: Rollout, simulations: int, mean_reward: float, losses: dict) -> RolloutRecord:
    """The record of one rollout (see :class:`RolloutRecord`); ``mean_reward`` before any reward scaling."""
    batch, nxt = rollout.batch, rollout.batch["next"]
    terms = batch_reward_terms(batch, run.collector.task.reward_config)
    record = RolloutRecord(rollout=run.progress.rollouts, generation=rollout.generation, simulations=simulations,
                           mean_reward=mean_reward, falls=int(nxt["terminated"].sum()),
                           std=float(batch["scale"].mean()),
                           reward_terms={k: float(terms[k].mean()) for k in REWARD_TERMS}, losses=losses)
    if rollout.fitness is not None:
        fit = rollout.fitness
        record.population_distance = float(mean_distance(fit["command"], fit["velocity"]))
        population = run.curriculum.population()  # Random's and ADR's: a survival over their whole archive
        record.population_density = float(quadrant_density(population["command"], run.space))
        diagnostics = generation_diagnostics(batch, population, command_grid(run.space),
                                             told_generation=rollout.generation)
        record.curriculum = {**diagnostics, **run.curriculum.diagnostics()}
    return record


def evaluation_due(run: Run, rollout: Rollout, finished: bool) -> bool:
    """After every ``eval_every``-th generation, and at the end."""
    every = run.cfg.io.eval_every
    return bool(every) and (finished or rollout.last_of_generation and (rollout.generation + 1) % every == 0)


def flat_tiles(terrain, count: int) -> torch.Tensor | None:
    """``count`` flat tiles (type 0, difficulty 0) on a terrain; None on flat ground (no terrain)."""
    return None if terrain is None else torch.zeros(count, 2)


def evaluate_grid(run: Run, simulations: int, generation: int) -> dict:
    """The deterministic policy on the 125-grid: mean distance and falls (a point of the curve); on a
    terrain, the grid on flat ground and the training curve's terrain set (``terrain_distance``,
    ``terrain_falls``)."""
    commands, terrain = command_grid(run.space), run.cfg.env.terrain(run.cfg.seed)
    grid = evaluate(run.policy, run.eval_env, commands, terrain=flat_tiles(terrain, len(commands)))
    point = {"simulations": simulations, "generation": generation,
             "grid_distance": float(grid["distance"].mean()), "grid_falls": int(grid["fell"].sum())}
    if terrain is not None:
        tasks = training_terrain_tasks(len(terrain.types), run.space)
        on_terrain = evaluate(run.policy, run.eval_env, tasks["command"], terrain=tasks["terrain"])
        point.update(terrain_distance=float(on_terrain["distance"].mean()), terrain_falls=int(on_terrain["fell"].sum()))
    return point


def eval_draw_seed(seed: int, draw: int) -> int:
    """The reset-noise seed of evaluation draw ``draw`` of run seed ``seed``: draw 0 is the one every
    earlier run of the recipe used (10 000 + seed); no two (seed < 1 000, draw) pairs share one,
    nor any with the evaluation curve's env (20 000 + seed) for draws below 10."""
    return 10_000 + 1_000 * draw + seed


def final_metrics(run: Run, timer: Timer) -> FinalMetrics:
    """The final policy on the grid and on the final population, on ``eval_draws`` reset-noise
    draws (a fresh eval env each; draw 0 gives the single-draw figures earlier runs reported),
    with the curves, the costs and the run's provenance."""
    cfg, space = run.cfg, run.space
    population = run.curriculum.population()
    terrain = cfg.env.terrain(cfg.seed)
    tasks = None if terrain is None else terrain_tasks(len(terrain.types), space)
    commands = command_grid(space)
    draws, eval_physics, eval_unstable, terrain_draws = [], [], [], []
    for draw in range(cfg.io.eval_draws):
        eval_env = make_env(cfg, eval_env_size(cfg, space), seed=eval_draw_seed(cfg.seed, draw))
        grid_k = evaluate(run.policy, eval_env, commands, terrain=flat_tiles(terrain, len(commands)))
        # a population over a task space holds its tiles (``terrain``); over a command space none
        pop_k = evaluate(run.policy, eval_env, population["command"], terrain=population.get("terrain", None))
        draws.append((grid_k, pop_k))
        measured = [grid_k, pop_k]
        if tasks is not None:
            terrain_draws.append(evaluate(run.policy, eval_env, tasks["command"], terrain=tasks["terrain"]))
            measured.append(terrain_draws[-1])
        eval_physics.append(eval_env.base_env.physics_seconds)
        eval_unstable.append(sum(int(d["unstable"].sum()) for d in measured))
    grid, pop_eval = draws[0]
    history = run.progress.history
    grid_draws = [float(g["distance"].mean()) for g, _ in draws]
    population_draws = [float(p["distance"].mean()) for _, p in draws]
    records = RunDir(run.out).records()
    on_terrain = {} if terrain is None else terrain_metrics(terrain_draws, terrain.types)
    return FinalMetrics(
        **on_terrain,
        grid_mean_distance_over_draws=sum(grid_draws) / len(grid_draws),
        population_mean_distance_over_draws=sum(population_draws) / len(population_draws),
        grid_mean_distance_draws=grid_draws,
        population_mean_distance_draws=population_draws,
        grid_falls_draws=[int(g["fell"].sum()) for g, _ in draws],
        eval_draw_seeds=[eval_draw_seed(cfg.seed, k) for k in range(cfg.io.eval_draws)],
        grid_mean_distance=float(grid["distance"].mean()),
        standing_still_distance=float(commands.norm(dim=-1).mean()),
        population_mean_distance=float(pop_eval["distance"].mean()),
        quadrant_density=float(quadrant_density(population["command"], space)),
        grid_falls=int(grid["fell"].sum()),
        grid_distance_per_command=[round(float(d), 4) for d in grid["distance"]],
        grid_fell_per_command=[bool(f) for f in grid["fell"]],
        population_commands=[[round(float(v), 4) for v in c] for c in population["command"]],
        mean_reward_curve=[row["mean_reward"] for row in history],
        eval_curve=run.progress.evals,
        curriculum_curve=[{k: v for k, v in row.items() if k.startswith("curriculum/") or k == "simulations"}
                          for row in history if "population_distance" in row],
        simulations=run.progress.rollouts * run.population_size,
        wall_time_s=timer.elapsed(),
        time_share=timer.shares(),
        physics_s={"training": run.env.base_env.physics_seconds,
                   "evaluation": run.eval_env.base_env.physics_seconds + sum(eval_physics)},
        unstable_resets=run.env.base_env.unstable_total,
        evaluation_unstable_resets={"draws": eval_unstable, "curve_env": run.eval_env.base_env.unstable_total},
        peak_rss_mb=peak_rss_mb(),
        provenance=provenance(),
        provenance_start=records.get("provenance"),
        provenance_resumed=records.get("resumed", []),
    )


def terrain_metrics(draws: list, types: tuple[str, ...]) -> dict:
    """The final metrics of the terrain test set, from its evaluation on each draw: the mean
    distance and the falls per draw, and per tile (type, difficulty) the mean distance over the
    draws, each draw's, and the falls."""
    means = [float(d["distance"].mean()) for d in draws]
    per_draw = [distance_by_tile(d) for d in draws]
    tiles = []
    for k, tile in enumerate(per_draw[0]):
        distances = [rows[k]["mean_distance"] for rows in per_draw]
        tiles.append({"type": types[tile["type_index"]], "difficulty": tile["difficulty"],
                      "mean_distance": sum(distances) / len(distances), "mean_distance_draws": distances,
                      "falls_draws": [rows[k]["falls"] for rows in per_draw], "tasks": tile["tasks"]})
    return {"terrain_mean_distance_over_draws": sum(means) / len(means), "terrain_mean_distance_draws": means,
            "terrain_falls_draws": [int(d["fell"].sum()) for d in draws], "terrain_tiles": tiles}
